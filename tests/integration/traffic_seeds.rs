//! Several arrival sequences per phase (`traffic.seeds`, `--traffic-seeds N`,
//! docs/TRAFFIC.md §T9): the KPIs are the mean of one-sequence evaluations, the JSON's spread
//! scores the Opt under each sequence alone, shards and merge give the same table and spread,
//! and bad values are refused.

use skyhaul::backend::cpu::global_candidates;
use skyhaul::kpi::PlacementKpis;
use skyhaul::link::Scratch;
use skyhaul::mobility::phase_users;
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::reward::{rewards, Normalisation};
use skyhaul::Scenario;

use crate::util::{ok, skyhaul};

/// 32 placements of the paper's users, dynamic traffic over 0.5 s.
const SMALL: &str = "[candidates]\n\
    uav1 = { x_m = [257.0], y_m = [-342.0, -171.0] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
    uav3 = { x_m = [-85.0, 85.0], y_m = [171.0] }\n\
    [traffic]\nmodel = \"dynamic\"\nduration_s = 0.5\n";

/// `SMALL` with arrival stream `stream` and `seeds` sequences.
fn scenario(stream: u64, seeds: u64) -> Scenario {
    let text = format!("{SMALL}arrival_stream = {stream}\nseeds = {seeds}\n");
    Scenario::from_toml(&text).unwrap()
}

/// Every f64 KPI column of `k`, in a fixed order.
fn columns(k: &PlacementKpis) -> Vec<f64> {
    let mut v = k.mc.to_array().to_vec();
    v.extend(k.region.iter().flat_map(|r| r.to_array()));
    v.extend(k.bh_dl.iter().chain(k.bh_ul.iter()));
    v.extend([k.mean_dl_all, k.mean_ul_all]);
    v
}

#[test]
fn three_sequences_give_the_mean_of_three_one_sequence_evaluations() {
    let (phase, s3) = (1, scenario(5, 3));
    let p = Placements::new(&s3);
    let users = phase_users(&s3, phase);
    let ph3 = Phase::new(&s3, phase, &users, false, Some(&p));
    // The one-sequence phases of streams 5, 6, 7, each built on its own.
    let singles: Vec<Phase> = (5..8)
        .map(|k| Phase::new(&scenario(k, 1), phase, &users, false, Some(&p)))
        .collect();
    // The first sequence is the one-sequence table's; the others are streams 6 and 7.
    let seqs: Vec<_> = ph3.traffic_sequences().map(|t| &t.arrivals).collect();
    assert_eq!(seqs.len(), 3);
    for (a, one) in seqs.iter().zip(&singles) {
        assert_eq!(**a, one.traffic.as_ref().unwrap().arrivals);
    }
    assert_ne!(seqs[0], seqs[1]);
    let mut sc = Scratch::default();
    for i in [0, 13, 31] {
        let cand = global_candidates(&p, i);
        let got = skyhaul::traffic::evaluate(&ph3, &cand, &mut sc);
        let each: Vec<Vec<f64>> = singles
            .iter()
            .map(|ph| columns(&skyhaul::traffic::evaluate(ph, &cand, &mut sc)))
            .collect();
        for (c, g) in columns(&got).into_iter().enumerate() {
            let want = (each[0][c] + each[1][c] + each[2][c]) / 3.0;
            assert!(
                (g - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{i} {c}: {g} {want}"
            );
        }
        // Not a copy of one sequence: the luck differs between the sequences.
        assert!(each[0] != each[1] || each[1] != each[2]);
        let first = skyhaul::traffic::evaluate(&singles[0], &cand, &mut sc);
        assert_eq!(got.donor, first.donor);
    }
}

#[test]
fn the_spread_scores_the_opt_under_each_sequence_and_its_mean_is_the_opt_reward() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.toml"), SMALL).unwrap();
    let args = [
        "table",
        "--scenario",
        "s.toml",
        "--phase",
        "2",
        "--out",
        "o",
    ];
    ok(&skyhaul(
        &[&args[..], &["--traffic-seeds", "3"]].concat(),
        t.path(),
    ));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(t.path().join("o/phase2.json")).unwrap()).unwrap();
    let spread = &json["traffic_spread"];
    assert_eq!(spread["arrival_streams"], serde_json::json!([0, 1, 2]));
    let got: Vec<f64> = serde_json::from_value(spread["opt_reward"].clone()).unwrap();
    let opt = json["opt"]["index"].as_u64().unwrap() as usize;
    let norm: Normalisation = serde_json::from_value(json["normalisation"].clone()).unwrap();
    // Each entry: the Opt placement simulated with that stream alone, eq. 9 under the
    // table's bounds.
    let s = Scenario::from_toml(SMALL).unwrap();
    let p = Placements::new(&s);
    for (k, g) in got.iter().enumerate() {
        let one = scenario(k as u64, 1);
        let ph = Phase::new(&one, 2, &phase_users(&one, 2), false, Some(&p));
        let kpi =
            skyhaul::traffic::evaluate(&ph, &global_candidates(&p, opt), &mut Scratch::default());
        let want = rewards(&kpi, &norm, &s.reward).0;
        assert!((g - want).abs() < 1e-12, "stream {k}: {g} {want}");
    }
    let mean = got.iter().sum::<f64>() / 3.0;
    let reward = json["opt"]["reward"].as_f64().unwrap();
    assert!((mean - reward).abs() < 1e-12, "{mean} {reward}");
    assert!((spread["opt_reward_mean"].as_f64().unwrap() - mean).abs() < 1e-15);
    let sd = (got.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert!((spread["opt_reward_sd"].as_f64().unwrap() - sd).abs() < 1e-12);
    assert!(sd > 0.0);
    // One sequence writes no spread, and `--traffic-seeds 1` is the scenario's own table.
    let base = ["table", "--scenario", "s.toml", "--phase", "2", "--out"];
    ok(&skyhaul(&[&base[..], &["one"]].concat(), t.path()));
    ok(&skyhaul(
        &[&base[..], &["one1", "--traffic-seeds", "1"]].concat(),
        t.path(),
    ));
    let read = |f: &str| std::fs::read(t.path().join(f)).unwrap();
    assert_eq!(read("one/phase2.csv"), read("one1/phase2.csv"));
    let one: serde_json::Value = serde_json::from_slice(&read("one/phase2.json")).unwrap();
    assert!(one.get("traffic_spread").is_none());
}

#[test]
fn shards_of_three_sequences_merge_into_the_single_run_with_its_spread() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.toml"), SMALL).unwrap();
    let seeds = ["--scenario", "s.toml", "--traffic-seeds", "3"];
    ok(&skyhaul(
        &[&["table", "--out", "single"], &seeds[..]].concat(),
        t.path(),
    ));
    for i in ["0/3", "1/3", "2/3"] {
        let args = [&["table", "--out", "sh", "--shard", i], &seeds[..]].concat();
        ok(&skyhaul(&args, t.path()));
    }
    ok(&skyhaul(&["merge", "sh", "--out", "merged"], t.path()));
    let read = |f: &str| std::fs::read(t.path().join(f)).unwrap();
    assert_eq!(read("single/phase0.csv"), read("merged/phase0.csv"));
    let spread = |f: &str| {
        let j: serde_json::Value = serde_json::from_slice(&read(f)).unwrap();
        j["traffic_spread"].clone()
    };
    assert!(spread("single/phase0.json").is_object());
    assert_eq!(spread("single/phase0.json"), spread("merged/phase0.json"));
}

#[test]
fn bad_sequence_counts_are_refused_naming_the_field_and_writing_nothing() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.toml"), SMALL).unwrap();
    // Out of range: exit 1 naming the field and its range; not a number: clap's exit 2.
    for (n, what, code) in [
        ("0", "traffic.seeds", 1),
        ("65", "traffic.seeds", 1),
        ("x", "--traffic-seeds", 2),
    ] {
        let args = [
            "table",
            "--scenario",
            "s.toml",
            "--out",
            "o",
            "--traffic-seeds",
            n,
        ];
        let r = skyhaul(&args, t.path());
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(code), "{n}: {err}");
        assert!(err.contains(what), "{n}: {err}");
        if what == "traffic.seeds" {
            assert!(err.contains("[1, 64]"), "{err}");
        }
        assert!(!t.path().join("o").exists());
    }
    // Full buffer draws no arrivals: nothing to average.
    let r = skyhaul(&["table", "--out", "o", "--traffic-seeds", "2"], t.path());
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("model = \"dynamic\""));
    assert!(!t.path().join("o").exists());
    // In the scenario file: `seeds = 1` is the default and not written (same hash); 2 is.
    let hash = |text: &str| Scenario::from_toml(text).unwrap().model_hash();
    assert_eq!(hash(SMALL), hash(&format!("{SMALL}seeds = 1\n")));
    assert_ne!(hash(SMALL), hash(&format!("{SMALL}seeds = 2\n")));
}
