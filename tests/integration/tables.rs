//! Tables at scale: the streamed build against the in-memory one, shards and merge against
//! the single run, Parquet and top-K against the full CSV, the checks every reader makes, and
//! the memory estimates' refusals, through the library and the real binary.

use std::path::Path;

use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::oracle::build_phase;
use skyhaul::oracle::stream::{shard_phase, stream_phase, StreamOptions};
use skyhaul::table::sink::BINS;
use skyhaul::table::{self, Format, Output, PhaseTable, TableJson, TableRow};
use skyhaul::Scenario;

use crate::util::{edited, ok, read, skyhaul, SMALL};

fn json(path: &Path) -> TableJson {
    serde_json::from_slice(&read(path)).unwrap()
}

/// The in-memory table of `s`'s phase 0 written as `table` writes it.
fn in_memory(s: &Scenario, dir: &Path) -> PhaseTable {
    let t = build_phase(s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
    t.write(dir, &s.reward).unwrap();
    t
}

fn streamed(s: &Scenario, dir: &Path, output: Output, keep_bytes: u64, chunk: usize) -> TableJson {
    let opts = StreamOptions {
        output,
        keep_bytes,
        chunk,
    };
    stream_phase(s, 0, &CpuEvaluator, false, &opts, dir, &|_| {}).unwrap()
}

const CSV: Output = Output::Full(Format::Csv);

#[test]
fn streamed_tables_are_byte_identical_to_the_in_memory_ones() {
    let t = tempfile::tempdir().unwrap();
    for (name, s) in [
        ("paper", Scenario::paper()),
        ("small", Scenario::from_toml(SMALL).unwrap()),
    ] {
        let mem = t.path().join(format!("{name}-memory"));
        let table = in_memory(&s, &mem);
        // Kept in memory, one chunk; and spilled (budget 0) in chunks of 1000 placements,
        // which end inside runs of the third UAV.
        for (how, keep, chunk) in [("kept", u64::MAX, 1 << 18), ("spilled", 0, 1000)] {
            let dir = t.path().join(format!("{name}-{how}"));
            let j = streamed(&s, &dir, CSV, keep, chunk);
            assert_eq!(
                read(&dir.join("phase0.csv")),
                read(&mem.join("phase0.csv")),
                "{name} {how}"
            );
            let want = if keep == 0 { "spill" } else { "memory" };
            assert_eq!(j.file.kpi_store, want);
            assert_eq!(j.meta.opt, table.meta.opt);
            assert_eq!(j.meta.normalisation, table.meta.normalisation);
            assert_eq!(j.meta.reference, table.meta.reference);
            // Nothing but the table is left: the spill file is gone.
            let mut names: Vec<String> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            assert_eq!(names, ["phase0.csv", "phase0.json"], "{name} {how}");
            let back = PhaseTable::read(&dir, 0, Some(&s.model_hash())).unwrap();
            assert_eq!(back.rows, table.rows);
        }
    }
}

/// Shards of `s`'s phase 0 into `dir`, N of them.
fn shards(s: &Scenario, n: usize, dir: &Path) {
    for i in 0..n {
        shard_phase(s, 0, (i, n), &CpuEvaluator, false, 100, dir, &|_| {}).unwrap();
    }
}

#[test]
fn shards_merge_into_exactly_the_single_run() {
    let s = Scenario::from_toml(SMALL).unwrap();
    let t = tempfile::tempdir().unwrap();
    let outputs = [
        CSV,
        Output::Full(Format::Parquet),
        Output::Top(17, Format::Csv),
    ];
    for out in outputs {
        let single = t.path().join(format!("single-{out:?}"));
        let one = streamed(&s, &single, out, u64::MAX, 1 << 18);
        let name = table::data_name(0, out);
        for n in [1, 3, 7] {
            let sh = t.path().join(format!("shards-{n}-{out:?}"));
            shards(&s, n, &sh);
            let merged = t.path().join(format!("merged-{n}-{out:?}"));
            let spread = &skyhaul::oracle::stream::merged_spread;
            let m = table::shard::merge(std::slice::from_ref(&sh), &merged, |_| Ok(out), spread)
                .unwrap();
            assert_eq!(m.len(), 1);
            assert_eq!(
                read(&merged.join(&name)),
                read(&single.join(&name)),
                "N = {n}, {out:?}"
            );
            let (a, b) = (&m[0], &one);
            assert_eq!(a.meta.opt, b.meta.opt);
            assert_eq!(a.meta.normalisation, b.meta.normalisation);
            assert_eq!(a.meta.reference, b.meta.reference);
            assert_eq!(a.file.data, b.file.data);
            assert_eq!(a.file.histograms, b.file.histograms);
            assert_eq!(a.file.shards, Some(n));
        }
    }
}

/// Exit status 1, `expected` in stderr, and `out` not created.
fn refused(out: &std::process::Output, expected: &[&str], dir: &Path) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    for e in expected {
        assert!(err.contains(e), "expected {e:?} in: {err}");
    }
    assert!(!dir.exists(), "{} was created", dir.display());
    err
}

#[test]
fn the_cli_shards_and_merges_and_refuses_bad_shard_sets() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    let other = edited(SMALL, "seed = 11", "seed = 12");
    std::fs::write(d.join("other.toml"), other).unwrap();
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--out",
            "single",
        ],
        d,
    ));
    for i in 0..3 {
        let spec = format!("{i}/3");
        let args = [
            "table",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--shard",
            &spec,
            "--out",
            "sh",
        ];
        let printed = ok(&skyhaul(&args, d));
        assert!(printed.contains(&format!("shard {i}/3")), "{printed}");
    }
    let printed = ok(&skyhaul(&["merge", "sh", "--out", "merged"], d));
    assert!(
        printed.contains("wrote merged/phase0.csv and merged/phase0.json"),
        "{printed}"
    );
    assert_eq!(
        read(&d.join("merged/phase0.csv")),
        read(&d.join("single/phase0.csv"))
    );
    // A shard of another scenario among them.
    let args = [
        "table",
        "--scenario",
        "other.toml",
        "--backend",
        "cpu",
        "--shard",
        "1/3",
        "--out",
        "foreign",
    ];
    ok(&skyhaul(&args, d));
    let foreign = [
        "sh/phase0-shard0-of-3.json",
        "foreign/phase0-shard1-of-3.json",
        "sh/phase0-shard2-of-3.json",
    ];
    let args: Vec<&str> = ["merge", "--out", "m1"]
        .into_iter()
        .chain(foreign)
        .collect();
    refused(
        &skyhaul(&args, d),
        &["phase0-shard1-of-3.json", "another scenario"],
        &d.join("m1"),
    );
    // A missing shard.
    let args = [
        "merge",
        "sh/phase0-shard0-of-3.json",
        "sh/phase0-shard2-of-3.json",
        "--out",
        "m2",
    ];
    refused(
        &skyhaul(&args, d),
        &["shard 1/3 of phase 0 is missing"],
        &d.join("m2"),
    );
    // A shard given twice.
    std::fs::create_dir(d.join("copy")).unwrap();
    for f in ["phase0-shard1-of-3.json", "phase0-shard1-of-3.kpis"] {
        std::fs::copy(d.join("sh").join(f), d.join("copy").join(f)).unwrap();
    }
    let args = ["merge", "sh", "copy", "--out", "m3"];
    refused(
        &skyhaul(&args, d),
        &["shard 1/3 of phase 0 given twice"],
        &d.join("m3"),
    );
    // A shard whose rows were changed.
    let rows = d.join("copy/phase0-shard1-of-3.kpis");
    let mut b = read(&rows);
    b[9] ^= 1;
    std::fs::write(&rows, b).unwrap();
    let args = [
        "merge",
        "sh/phase0-shard0-of-3.json",
        "copy/phase0-shard1-of-3.json",
        "sh/phase0-shard2-of-3.json",
        "--out",
        "m4",
    ];
    refused(
        &skyhaul(&args, d),
        &["phase0-shard1-of-3.kpis", "SHA-256"],
        &d.join("m4"),
    );
    // A bad --shard.
    let args = [
        "table",
        "--scenario",
        "small.toml",
        "--shard",
        "3/3",
        "--out",
        "m5",
    ];
    refused(
        &skyhaul(&args, d),
        &["--shard \"3/3\"", "0 ≤ i < N"],
        &d.join("m5"),
    );
}

#[test]
fn parquet_holds_the_csv_values_in_typed_columns() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let s = Scenario::from_toml(SMALL).unwrap();
    let t = tempfile::tempdir().unwrap();
    let csv = t.path().join("csv");
    let pq = t.path().join("pq");
    streamed(&s, &csv, CSV, u64::MAX, 1 << 18);
    let j = streamed(&s, &pq, Output::Full(Format::Parquet), 0, 100);
    assert_eq!(j.file.data.as_ref().unwrap().file, "phase0.parquet");
    let a = PhaseTable::read(&csv, 0, None).unwrap();
    let b = PhaseTable::read(&pq, 0, None).unwrap();
    assert_eq!(a.rows, b.rows);
    assert_eq!(a.meta.opt, b.meta.opt);
    assert_eq!(a.meta.normalisation, b.meta.normalisation);
    // Column names in the CSV's order, with their types.
    let f = std::fs::File::open(pq.join("phase0.parquet")).unwrap();
    let schema = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .schema()
        .clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    assert_eq!(names, table::header_for(3));
    for f in schema.fields() {
        let want = match f.name().as_str() {
            "index" => "UInt64",
            n if n.starts_with("donor_") => "UInt32",
            _ => "Float64",
        };
        assert_eq!(f.data_type().to_string(), want, "{}", f.name());
        assert!(!f.is_nullable());
    }
}

#[test]
fn top_k_is_the_k_best_rows_and_its_histograms_count_every_row() {
    let s = Scenario::from_toml(SMALL).unwrap();
    let t = tempfile::tempdir().unwrap();
    let full = in_memory(&s, &t.path().join("full"));
    let dir = t.path().join("top");
    let j = streamed(&s, &dir, Output::Top(25, Format::Csv), 0, 64);
    let mut best: Vec<TableRow> = full.rows.clone();
    // Descending reward, ties by index: a stable sort of the index-ordered rows.
    best.sort_by(|a, b| b.reward.total_cmp(&a.reward));
    best.truncate(25);
    let (top, file) = PhaseTable::read_any(&dir, 0, None).unwrap();
    assert_eq!(top.rows, best);
    assert_eq!(top.rows[0], full.meta.opt);
    assert_eq!(file.data.unwrap().top_k, Some(25));
    // A top-K table is not a table to train on.
    let err = PhaseTable::read(&dir, 0, None).unwrap_err().to_string();
    assert!(
        err.contains("holds the 25 best of 512 placements only"),
        "{err}"
    );
    // Each histogram, binned again by hand from the full table.
    let h = j.file.histograms.unwrap();
    let header = table::header_for(3);
    let col = |r: &TableRow, name: &str| -> f64 {
        let rec = table::columns::record(r);
        rec[header.iter().position(|h| h == name).unwrap()]
            .parse()
            .unwrap()
    };
    assert_eq!(h.len(), 32 + 1 + 3);
    for hist in &h {
        assert_eq!(hist.counts.len(), BINS);
        let mut counts = vec![0u64; BINS];
        for r in &full.rows {
            let v = col(r, &hist.column);
            let b = if hist.hi > hist.lo {
                ((v - hist.lo) / (hist.hi - hist.lo) * BINS as f64) as usize
            } else {
                0
            };
            counts[b.min(BINS - 1)] += 1;
        }
        assert_eq!(hist.counts, counts, "{}", hist.column);
    }
}

/// A copy of the SMALL tables in `dir` for `train` (both phases), through the binary.
fn small_tables(d: &Path, scenario: &str, out: &str) {
    let args = [
        "table",
        "--all-phases",
        "--scenario",
        scenario,
        "--backend",
        "cpu",
        "--out",
        out,
    ];
    ok(&skyhaul(&args, d));
}

/// Sets the SHA-256 `phase{p}.json` in `dir` records to its data file's.
fn reseal(dir: &Path, p: usize) {
    let jp = dir.join(format!("phase{p}.json"));
    let mut j: serde_json::Value = serde_json::from_slice(&read(&jp)).unwrap();
    let file = j["data"]["file"].as_str().unwrap().to_string();
    j["data"]["sha256"] = table::file_sha256(&dir.join(file)).unwrap().into();
    std::fs::write(&jp, serde_json::to_string_pretty(&j).unwrap()).unwrap();
}

/// `tables/phase0.csv` with the reward of the row of placement 5 replaced by `v`.
fn with_reward(d: &Path, v: &str) {
    let p = d.join("tables/phase0.csv");
    let text = String::from_utf8(read(&p)).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let at = table::header_for(3)
        .iter()
        .position(|h| h == "reward")
        .unwrap();
    let mut f: Vec<String> = lines[6].split(',').map(String::from).collect();
    f[at] = v.into();
    lines[6] = f.join(",");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
}

#[test]
fn train_refuses_tables_that_are_not_what_their_json_says() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    std::fs::write(d.join("small.toml"), SMALL).unwrap();
    std::fs::write(
        d.join("other.toml"),
        edited(SMALL, "seed = 11", "seed = 12"),
    )
    .unwrap();
    small_tables(d, "small.toml", "good");
    small_tables(d, "other.toml", "foreign");
    let train = [
        "train",
        "--scenario",
        "small.toml",
        "--tables",
        "tables",
        "--seeds",
        "1",
        "--method",
        "hill-climb",
        "--out",
        "train",
    ];
    let fresh = |d: &Path| {
        let _ = std::fs::remove_dir_all(d.join("tables"));
        std::fs::create_dir(d.join("tables")).unwrap();
        for f in ["phase0.csv", "phase0.json", "phase1.csv", "phase1.json"] {
            std::fs::copy(d.join("good").join(f), d.join("tables").join(f)).unwrap();
        }
    };
    fresh(d);
    ok(&skyhaul(&train, d));
    std::fs::remove_dir_all(d.join("train")).unwrap();
    // Another scenario's CSV next to this scenario's JSON.
    fresh(d);
    std::fs::copy(d.join("foreign/phase0.csv"), d.join("tables/phase0.csv")).unwrap();
    refused(
        &skyhaul(&train, d),
        &[
            "tables/phase0.csv",
            "SHA-256",
            "does not match",
            "phase0.json",
        ],
        &d.join("train"),
    );
    // The CSV altered (a NaN, a 1e300 reward), with and without a matching checksum.
    for v in ["NaN", "1e300"] {
        fresh(d);
        with_reward(d, v);
        refused(
            &skyhaul(&train, d),
            &["tables/phase0.csv", "SHA-256"],
            &d.join("train"),
        );
        reseal(&d.join("tables"), 0);
        let err = refused(
            &skyhaul(&train, d),
            &[
                "tables/phase0.csv",
                "row 6 (placement 5)",
                "`reward` holds",
                "expected",
            ],
            &d.join("train"),
        );
        assert!(
            err.contains(if v == "NaN" { "NaN" } else { "1e300" }),
            "{err}"
        );
    }
    // An Opt index outside the table, and an Opt that is not the table's best row.
    for (index, problem) in [
        (
            999_999,
            "opt.index is 999999, expected a placement index in 0..512",
        ),
        (3, "opt (placement 3"),
    ] {
        fresh(d);
        let jp = d.join("tables/phase0.json");
        let mut j: serde_json::Value = serde_json::from_slice(&read(&jp)).unwrap();
        j["opt"]["index"] = index.into();
        std::fs::write(&jp, serde_json::to_string_pretty(&j).unwrap()).unwrap();
        refused(
            &skyhaul(&train, d),
            &["tables/phase0.csv", problem],
            &d.join("train"),
        );
    }
    // Bounds that are not the rows' (the rewards then differ from eq. 9 as well).
    fresh(d);
    let jp = d.join("tables/phase0.json");
    let mut j: serde_json::Value = serde_json::from_slice(&read(&jp)).unwrap();
    j["normalisation"]["mc"]["max"]["dl_p50"] = 1e6.into();
    std::fs::write(&jp, serde_json::to_string_pretty(&j).unwrap()).unwrap();
    refused(
        &skyhaul(&train, d),
        &["tables/phase0.csv", "expected", "bounds"],
        &d.join("train"),
    );
}

#[test]
fn oversized_commands_are_refused_with_the_field_and_the_estimate() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // 200 × 200 grids over UAV1's and UAV2's parts of the paper grid: the pair sums of
    // their candidates (some 80 000 each) are what cannot fit.
    let axis = |lo: f64, hi: f64| -> String {
        (0..200)
            .map(|i| format!("{:.3}", lo + (hi - lo) * i as f64 / 199.0))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let big_grid = format!(
        "[candidates]\nuav1 = {{ x_m = [{}], y_m = [{}] }}\nuav2 = {{ x_m = [{}], y_m = [{}] }}\n",
        axis(85.0, 600.0),
        axis(-514.0, 0.0),
        axis(-600.0, -85.0),
        axis(-514.0, 0.0)
    );
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        (
            "users",
            "[users]\ncount = 1000000000\n".into(),
            vec!["table", "--scenario", "s.toml", "--out", "out"],
            "users.count",
        ),
        (
            "hidden",
            "[agents]\nhidden = [100000, 100000]\n".into(),
            vec![
                "train",
                "--scenario",
                "s.toml",
                "--tables",
                "none",
                "--out",
                "out",
            ],
            "agents.hidden",
        ),
        (
            "iterations",
            "[agents]\ntrain_iterations = 1000000000000\n".into(),
            vec![
                "train",
                "--scenario",
                "s.toml",
                "--tables",
                "none",
                "--out",
                "out",
            ],
            "agents.train_iterations",
        ),
        (
            "seeds",
            "".into(),
            vec![
                "train",
                "--scenario",
                "s.toml",
                "--tables",
                "none",
                "--seeds",
                "1000000000",
                "--out",
                "out",
            ],
            "--seeds",
        ),
        (
            "grid",
            big_grid.clone(),
            vec!["table", "--scenario", "s.toml", "--out", "out"],
            "[candidates]",
        ),
        (
            "grid-reproduce",
            big_grid,
            vec!["reproduce", "--scenario", "s.toml", "--out", "out"],
            "[candidates]",
        ),
    ];
    for (name, toml, args, field) in cases {
        std::fs::write(d.join("s.toml"), toml).unwrap();
        let err = refused(
            &skyhaul(&args, d),
            &[field, "would hold about", "more than the memory limit"],
            &d.join("out"),
        );
        assert!(err.starts_with(&format!("error: {field}")), "{name}: {err}");
    }
    // --memory-limit moves the line: the paper table fits 1G, not 1M.
    let err = refused(
        &skyhaul(&["--memory-limit", "1M", "table", "--out", "out"], d),
        &["more than the memory limit of 1 MiB (--memory-limit 1M)"],
        &d.join("out"),
    );
    assert!(err.contains("GiB") || err.contains("MiB"), "{err}");
    let bad = skyhaul(&["table", "--memory-limit", "lots", "--out", "out"], d);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn a_spilled_table_stays_in_bounded_memory() {
    // 60 users and 96 · 96 · 96 = 884 736 placements: kept in memory, the table's KPI rows
    // alone would be 884 736 × 272 B = 241 MB, its rows as `build_phase` holds them 340 MB
    // more; spilled (a 64 MB limit leaves no room to keep them), the process peaks at the
    // gains, one chunk and the writer.
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let axis = |lo: f64, hi: f64, n: usize| -> String {
        (0..n)
            .map(|i| format!("{:.1}", lo + (hi - lo) * i as f64 / (n - 1) as f64))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let toml = format!(
        "[users]\ncount = 60\n[teams]\ncount = 1\nsize = 10\n[phases]\ncount = 1\n[candidates]\nmin_site_separation_m = 0.0\nz_m = [10.0, 15.0, 20.0]\n\
         uav1 = {{ x_m = [{}], y_m = [{}] }}\nuav2 = {{ x_m = [{}], y_m = [{}] }}\nuav3 = {{ x_m = [{}], y_m = [{}] }}\n",
        axis(100.0, 500.0, 4), axis(-500.0, -100.0, 8),
        axis(-500.0, -100.0, 4), axis(-500.0, -100.0, 8),
        axis(-400.0, 400.0, 8), axis(150.0, 500.0, 4),
    );
    std::fs::write(d.join("s.toml"), toml).unwrap();
    let args = [
        "--memory-limit",
        "160M",
        "table",
        "--scenario",
        "s.toml",
        "--backend",
        "cpu",
        "--top",
        "5",
        "--out",
        "out",
    ];
    ok(&skyhaul(&args, d));
    let j = json(&d.join("out/phase0.json"));
    assert_eq!(j.meta.placements, 96 * 96 * 96);
    assert_eq!(j.file.kpi_store, "spill");
    let peak = j.file.peak_rss_bytes.expect("VmHWM on Linux");
    let in_memory = (j.meta.placements * (272 + 384)) as u64;
    assert!(
        peak < in_memory / 3,
        "peak {peak} B, in memory {in_memory} B"
    );
}
