//! Any bytes as a table file, beside a real table of a small scenario: the first byte picks
//! which file they replace (even: the CSV, with the JSON's checksum updated to match so the
//! rows reach the parser and the checks; odd: the JSON). Reading either refuses with an
//! error or returns rows that hold what every reader relies on: finite rewards, the Opt row
//! the highest reward and the row it names.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::oracle::build_phase;
use skyhaul::table::{csv_path, file_sha256, json_path, PhaseTable};
use skyhaul::Scenario;

/// 8 placements, one phase: reading a table is quick, so the fuzzer runs many inputs.
const SMALL: &str = include_str!("../small.toml");

struct Fixture {
    dir: tempfile::TempDir,
    hash: String,
    csv: Vec<u8>,
    json: serde_json::Value,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let s = Scenario::from_toml(SMALL).unwrap();
        let t = build_phase(&s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
        let dir = tempfile::tempdir_in("/dev/shm")
            .or_else(|_| tempfile::tempdir())
            .unwrap();
        t.write(dir.path(), &s.reward).unwrap();
        let csv = std::fs::read(csv_path(dir.path(), 0)).unwrap();
        let json = std::fs::read_to_string(json_path(dir.path(), 0)).unwrap();
        Fixture {
            hash: s.model_hash(),
            csv,
            json: serde_json::from_str(&json).unwrap(),
            dir,
        }
    })
}

fn put(dir: &Path, csv: &[u8], json: &[u8]) {
    std::fs::write(csv_path(dir, 0), csv).unwrap();
    std::fs::write(json_path(dir, 0), json).unwrap();
}

fuzz_target!(|data: &[u8]| {
    let f = fixture();
    let Some((&mode, bytes)) = data.split_first() else {
        return;
    };
    let dir = f.dir.path();
    if mode % 2 == 0 {
        std::fs::write(csv_path(dir, 0), bytes).unwrap();
        let mut json = f.json.clone();
        json["data"]["sha256"] = file_sha256(&csv_path(dir, 0)).unwrap().into();
        put(dir, bytes, json.to_string().as_bytes());
    } else {
        put(dir, &f.csv, bytes);
    }
    if let Ok(t) = PhaseTable::read(dir, 0, Some(&f.hash)) {
        assert!(t.rows.iter().all(|r| r.reward.is_finite()));
        let best = t.rows.iter().map(|r| r.reward).fold(f64::MIN, f64::max);
        assert_eq!(t.meta.opt.reward, best);
        assert_eq!(t.rows[t.meta.opt.index].reward, best);
    }
});
