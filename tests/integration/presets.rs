//! The agent presets and knobs through the real CLI: the `paper` preset gives the committed
//! reference training (`results/train`, made by `skyhaul reproduce`) bit for bit, and every
//! knob spelled out at its paper value gives the same curves; a knob off its paper value
//! changes the curves; a bad knob is refused naming it.

use std::path::Path;

use crate::util::{ok, read, skyhaul, write, METHODS, REDUCED};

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
    ok(&skyhaul(&args, dir));
}

/// The header and the rows of the seeds below `seeds` of a `<method>-curves.csv`.
fn first_seeds(curves: &Path, seeds: usize) -> Vec<String> {
    let text = String::from_utf8(read(curves)).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("seed,"),
        "{}: {header}",
        curves.display()
    );
    let seed = |l: &str| l.split(',').next().unwrap().parse::<usize>().unwrap();
    let rows = lines.filter(|l| seed(l) < seeds);
    std::iter::once(header)
        .chain(rows)
        .map(String::from)
        .collect()
}

/// The committed training has 10 seeds, so the default run does too. The knobs spelled out
/// run 2 seeds: each seed draws from streams of its own index (`rng::stream`), so its curves
/// do not depend on how many seeds run, and a setting that differed would change every
/// seed's curves.
#[test]
fn the_paper_preset_gives_the_committed_training_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tables = d.join("tables");
    ok(&skyhaul(
        &[
            "table",
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "tables",
        ],
        d,
    ));
    train(d, &tables, "default", &[]);
    let mut explicit = vec!["--preset", "paper", "--seeds", "2"];
    for k in PAPER_KNOBS {
        explicit.extend(["--set", k]);
    }
    train(d, &tables, "explicit", &explicit);
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/train");
    for m in METHODS {
        let summary = format!("{m}-summary.csv");
        assert!(
            read(&d.join("default").join(&summary)) == read(&committed.join(&summary)),
            "{m}: the paper preset no longer gives results/train/{summary}"
        );
        let curves = format!("{m}-curves.csv");
        // All of the explicit run's rows: its two seeds.
        let spelled = first_seeds(&d.join("explicit").join(&curves), usize::MAX);
        assert!(spelled.len() > 1, "{m}: no curves");
        assert!(
            spelled == first_seeds(&d.join("default").join(&curves), 2),
            "{m}: the knobs at their paper values changed the curves"
        );
    }
}

#[test]
fn a_knob_changes_the_run_and_a_bad_one_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenario = d.join("small.toml");
    write(d, "small.toml", REDUCED);
    let s = scenario.to_str().unwrap();
    ok(&skyhaul(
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
    ));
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
