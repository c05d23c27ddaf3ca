//! The fuzz targets' corpora (fuzz/corpus/, kept small by `cargo fuzz cmin`, and every input
//! that once crashed) replayed through the real binary, so CI keeps what fuzzing found
//! without the fuzzing toolchain: `scenario check` on each scenario input, `links` on each
//! CSV, `train` on each table input (its first byte picks the file it replaces, as in
//! fuzz/fuzz_targets/table.rs). Each run ends with exit status 0 or 1 — never a panic (101)
//! or a signal — and a refusal is one `error:` message.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Output;

use skyhaul::table::{csv_path, file_sha256, json_path};

use crate::util::{ok, skyhaul};

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} is empty", dir.display());
    files
}

/// Arguments from plain words and paths alike.
fn args(parts: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    parts.iter().map(|p| p.as_ref().to_os_string()).collect()
}

fn assert_clean(input: &Path, out: &Output) {
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {}
        Some(1) => assert!(err.starts_with("error: "), "{}: {err}", input.display()),
        other => panic!("{}: exit {other:?}\n{err}", input.display()),
    }
    assert!(!err.contains("panicked"), "{}: {err}", input.display());
}

#[test]
fn scenario_inputs_are_accepted_or_refused_cleanly() {
    let t = tempfile::tempdir().unwrap();
    for f in corpus("scenario") {
        assert_clean(&f, &skyhaul(&args(&[&"scenario", &"check", &f]), t.path()));
    }
}

#[test]
fn links_inputs_are_accepted_or_refused_cleanly() {
    let t = tempfile::tempdir().unwrap();
    let o = t.path().join("o.csv");
    for f in corpus("links") {
        let out = skyhaul(&args(&[&"links", &"--input", &f, &"--out", &o]), t.path());
        assert_clean(&f, &out);
        assert_eq!(out.status.success(), o.exists(), "{}", f.display());
        let _ = std::fs::remove_file(&o);
    }
}

/// Writes table input `bytes` into `dir` beside the base table: its first byte even, the
/// CSV (the JSON's checksum made to match), odd, the JSON.
fn put_table(bytes: &[u8], base: &Path, json: &serde_json::Value, dir: &Path) {
    std::fs::create_dir(dir).unwrap();
    std::fs::copy(csv_path(base, 0), csv_path(dir, 0)).unwrap();
    std::fs::copy(json_path(base, 0), json_path(dir, 0)).unwrap();
    let Some((&mode, rest)) = bytes.split_first() else {
        return;
    };
    if mode % 2 == 0 {
        std::fs::write(csv_path(dir, 0), rest).unwrap();
        let mut j = json.clone();
        j["data"]["sha256"] = file_sha256(&csv_path(dir, 0)).unwrap().into();
        std::fs::write(json_path(dir, 0), j.to_string()).unwrap();
    } else {
        std::fs::write(json_path(dir, 0), rest).unwrap();
    }
}

#[test]
fn table_inputs_are_accepted_or_refused_cleanly() {
    let t = tempfile::tempdir().unwrap();
    let small = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/small.toml");
    let base = t.path().join("base");
    ok(&skyhaul(
        &args(&[
            &"table",
            &"--scenario",
            &small,
            &"--backend",
            &"cpu",
            &"--out",
            &base,
        ]),
        t.path(),
    ));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json_path(&base, 0)).unwrap()).unwrap();
    for (i, f) in corpus("table").iter().enumerate() {
        let dir = t.path().join(format!("t{i}"));
        put_table(&std::fs::read(f).unwrap(), &base, &json, &dir);
        let train = args(&[
            &"train",
            &"--scenario",
            &small,
            &"--tables",
            &dir,
            &"--method",
            &"hill-climb",
            &"--seeds",
            &"1",
            &"--out",
            &dir.join("runs"),
        ]);
        assert_clean(f, &skyhaul(&train, t.path()));
    }
}
