//! The agent presets and knobs through the real CLI: the `paper` preset, and every knob
//! spelled out at its paper value, give the committed reference training (`results/train`,
//! made by `skyhaul reproduce`) bit for bit; a knob off its paper value changes the curves;
//! a bad knob is refused naming it.

use std::path::Path;

use crate::cli::skyhaul;

/// Every knob of the issue at the paper preset's value.
const PAPER_KNOBS: &[&str] = &[
    "reward=eq10",
    "gamma=0.99",
    "learning_rate=5e-5",
    "steps_per_iteration=1",
    "gradient_steps=1",
    "target_sync=100",
    "double_dqn=false",
    "averaging=true",
    "averaging_period=25",
    "hidden=[16, 16]",
    "replay_capacity=1000",
    "batch_size=32",
    "ae_drop_threshold=0.1",
    "ae_upper_margin=0.02",
    "ae_upper_reference=best_ever",
];

fn train(dir: &Path, tables: &Path, out: &str, extra: &[&str]) {
    let mut args = vec!["train", "--tables", tables.to_str().unwrap(), "--out", out];
    args.extend_from_slice(extra);
    let o = skyhaul(&args, dir);
    assert!(
        o.status.success(),
        "train {extra:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_paper_preset_gives_the_committed_training_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tables = d.join("tables");
    let o = skyhaul(
        &[
            "table",
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "tables",
        ],
        d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut explicit = vec!["--preset", "paper"];
    for k in PAPER_KNOBS {
        explicit.extend(["--set", k]);
    }
    train(d, &tables, "explicit", &explicit);
    train(d, &tables, "default", &[]);
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/train");
    for m in [
        "decrl-ae-vas",
        "crl",
        "irl",
        "decrl-retrained",
        "hill-climb",
        "annealing",
    ] {
        let curves = format!("{m}-curves.csv");
        assert!(
            read(&d.join("explicit").join(&curves)) == read(&d.join("default").join(&curves)),
            "{m}: the knobs at their paper values changed the curves"
        );
        let summary = format!("{m}-summary.csv");
        assert!(
            read(&d.join("explicit").join(&summary)) == read(&committed.join(&summary)),
            "{m}: the paper preset no longer gives results/train/{summary}"
        );
    }
}

#[test]
fn a_knob_changes_the_run_and_a_bad_one_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenario = d.join("small.toml");
    std::fs::write(&scenario, crate::reproduce::REDUCED).unwrap();
    let s = scenario.to_str().unwrap();
    let o = skyhaul(
        &[
            "table",
            "--scenario",
            s,
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "t",
        ],
        d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tables = d.join("t");
    let base = ["--scenario", s, "--method", "decrl-ae-vas", "--seeds", "2"];
    train(d, &tables, "a", &base);
    let mut short = base.to_vec();
    short.extend(["--set", "gamma=0.5"]);
    train(d, &tables, "b", &short);
    let curves = "decrl-ae-vas-curves.csv";
    assert!(read(&d.join("a").join(curves)) != read(&d.join("b").join(curves)));
    for (set, key) in [
        ("gamma=1", "agents.gamma"),
        ("reward=best", "agents.reward"),
        ("batch_size=5000", "agents.batch_size"),
        ("gama=0.5", "agents.gama"),
    ] {
        let mut args = vec!["train", "--tables", "t", "--out", "bad"];
        args.extend(base);
        args.extend(["--set", set]);
        let o = skyhaul(&args, d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "--set {set}: {err}");
        assert!(err.contains(key), "--set {set}: {err}");
        assert!(!d.join("bad").exists(), "--set {set} wrote output");
    }
}
