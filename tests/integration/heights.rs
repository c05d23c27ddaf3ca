//! Many candidate heights, on both sides of 22.5 m (SPEC.md 4.1), through everything that
//! reads them: the in-memory, streamed, CLI and sharded-then-merged tables against each
//! other, `train`'s curves against the tables and the one-level move rule, and `reproduce`
//! end to end.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::oracle::build_phase;
use skyhaul::oracle::stream::{stream_phase, StreamOptions};
use skyhaul::table::{Format, Output};
use skyhaul::Scenario;

use crate::util::{edited, ok, read, skyhaul, write, METHODS, REDUCED};

/// The candidate heights: two of the paper's, one between the macro's 32 m and 100 m, one
/// above 100 m (where UMa-AV's P_LOS is 1).
const HEIGHTS: [f64; 4] = [10.0, 20.0, 50.0, 150.0];

/// `REDUCED` at `HEIGHTS`, UAV3's grid a row longer (y = 514 m), where the separation rule
/// takes (±257, 514), 180 m from the sites at (±375, 649.5): 4 · 4 · 7 ground points, 16 · 16
/// · 28 = 7168 placements, 3 phases, 80 + 40 + 40 iterations of one step.
fn heights_scenario(extra: &str) -> String {
    let z = edited(
        REDUCED,
        "z_m = [10.0, 20.0]",
        "z_m = [10.0, 20.0, 50.0, 150.0]",
    );
    let y = edited(&z, "y_m = [171.0, 342.0]", "y_m = [171.0, 342.0, 514.0]");
    format!("{y}{extra}")
}

const PLACEMENTS: usize = 16 * 16 * 28;
/// `REDUCED` at three heights: 12 × 12 × 18.
const PLACEMENTS_3: usize = 12 * 12 * 18;
const A2G: &str = "[propagation]\nuav_access = \"a2g\"\n";

/// A table CSV as its header and rows of cells.
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let hdr = rd.headers().unwrap().iter().map(String::from).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (hdr, rows)
}

/// The column `name` of a CSV read by `csv_rows`.
fn column<'a>(t: &'a (Vec<String>, Vec<Vec<String>>), name: &str) -> Vec<&'a str> {
    let i = t.0.iter().position(|h| h == name).expect(name);
    t.1.iter().map(|r| r[i].as_str()).collect()
}

#[test]
fn tables_over_four_heights_are_one_table_however_they_are_built() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    for (name, extra) in [("uma-av", ""), ("a2g", A2G)] {
        let text = heights_scenario(extra);
        let s = Scenario::from_toml(&text).unwrap();
        let toml = format!("{name}.toml");
        write(d, &toml, &text);
        let cli = format!("{name}-cli");
        let args = [
            "table",
            "--scenario",
            &toml,
            "--all-phases",
            "--backend",
            "cpu",
        ];
        ok(&skyhaul(&[&args[..], &["--out", &cli]].concat(), d));
        let sharded = format!("{name}-shards");
        for i in 0..3 {
            let spec = format!("{i}/3");
            let shard = ["--shard", spec.as_str(), "--out", sharded.as_str()];
            ok(&skyhaul(&[&args[..], &shard].concat(), d));
        }
        let merged = format!("{name}-merged");
        ok(&skyhaul(&["merge", &sharded, "--out", &merged], d));
        for p in 0..s.phases.count {
            let csv = format!("phase{p}.csv");
            let want = read(&d.join(&cli).join(&csv));
            let mem = d.join(format!("{name}-memory-{p}"));
            let table = build_phase(&s, p, &CpuEvaluator, false, &|_| {}).unwrap();
            table.write(&mem, &s.reward).unwrap();
            assert!(read(&mem.join(&csv)) == want, "{name} phase {p}: in memory");
            // Kept in memory, and spilled in chunks that end inside runs of UAV3's heights.
            for (how, keep, chunk) in [("kept", u64::MAX, 1 << 18), ("spilled", 0, 1001)] {
                let dir = d.join(format!("{name}-{how}-{p}"));
                let opts = StreamOptions {
                    output: Output::Full(Format::Csv),
                    keep_bytes: keep,
                    chunk,
                };
                let j = stream_phase(&s, p, &CpuEvaluator, false, &opts, &dir, &|_| {}).unwrap();
                assert!(read(&dir.join(&csv)) == want, "{name} phase {p}: {how}");
                assert_eq!(j.meta.opt, table.meta.opt, "{name} phase {p}: {how}");
            }
            assert!(
                read(&d.join(&merged).join(&csv)) == want,
                "{name} phase {p}: shards merged"
            );
        }
        // Every placement once, none with UAV3 at the excluded points, every UAV at each of
        // the four heights.
        let t0 = csv_rows(&d.join(&cli).join("phase0.csv"));
        assert_eq!(t0.1.len(), PLACEMENTS, "{name}");
        let distinct: BTreeSet<&[String]> = t0.1.iter().map(|r| &r[1..10]).collect();
        assert_eq!(distinct.len(), PLACEMENTS, "{name}: a placement twice");
        let xy = column(&t0, "uav3_x").into_iter().zip(column(&t0, "uav3_y"));
        assert_eq!(xy.filter(|(x, y)| *y == "514" && *x != "85").count(), 0);
        for k in 1..=3 {
            let z: BTreeSet<String> = column(&t0, &format!("uav{k}_z"))
                .into_iter()
                .map(String::from)
                .collect();
            let want: BTreeSet<String> = HEIGHTS.iter().map(|h| h.to_string()).collect();
            assert_eq!(z, want, "{name} uav{k}_z");
        }
    }
    // The two access models give different tables: the a2g scenario is not UMa-AV's again.
    assert!(read(&d.join("a2g-cli/phase0.csv")) != read(&d.join("uma-av-cli/phase0.csv")));
}

/// Per phase: placement index → (its nine coordinates, its reward), from the table CSVs.
type Lookup = Vec<HashMap<usize, ([f64; 9], f64)>>;

fn lookup(dir: &Path, phases: usize) -> Lookup {
    (0..phases)
        .map(|p| {
            let t = csv_rows(&dir.join(format!("phase{p}.csv")));
            let names: Vec<String> = (1..=3)
                .flat_map(|k| ["x", "y", "z"].map(|a| format!("uav{k}_{a}")))
                .collect();
            let cols: Vec<Vec<&str>> = names.iter().map(|n| column(&t, n)).collect();
            let (index, reward) = (column(&t, "index"), column(&t, "reward"));
            (0..t.1.len())
                .map(|r| {
                    let pos = std::array::from_fn(|c| cols[c][r].parse().unwrap());
                    (index[r].parse().unwrap(), (pos, reward[r].parse().unwrap()))
                })
                .collect()
        })
        .collect()
}

/// Every coordinate's values in the tables, ascending: a coordinate's level is its rank here.
fn axes(tables: &Lookup) -> [Vec<f64>; 9] {
    std::array::from_fn(|c| {
        let mut v: Vec<f64> = tables[0].values().map(|(p, _)| p[c]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    })
}

fn levels(axes: &[Vec<f64>; 9], pos: &[f64; 9]) -> [usize; 9] {
    std::array::from_fn(|c| axes[c].iter().position(|x| *x == pos[c]).unwrap())
}

#[test]
fn train_over_four_heights_visits_only_candidates_one_level_at_a_time() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let agents = "train_iterations = 80";
    let text = edited(&heights_scenario(""), agents, "train_iterations = 60");
    write(d, "h.toml", &text);
    let scenario = ["--scenario", "h.toml"];
    let table = [
        "table",
        "--all-phases",
        "--backend",
        "cpu",
        "--out",
        "tables",
    ];
    ok(&skyhaul(&[&table[..], &scenario].concat(), d));
    let train = [
        "train", "--tables", "tables", "--seeds", "2", "--out", "train",
    ];
    ok(&skyhaul(&[&train[..], &scenario].concat(), d));
    let tables = lookup(&d.join("tables"), 3);
    let axes = axes(&tables);
    assert_eq!(axes[2], HEIGHTS);
    let mut z_levels = [BTreeSet::new(), BTreeSet::new(), BTreeSet::new()];
    let mut crossings = 0;
    for method in METHODS {
        let curves = csv_rows(&d.join(format!("train/{method}-curves.csv")));
        let cols = |n: &str| column(&curves, n);
        let (seed, phase, reward) = (cols("seed"), cols("phase"), cols("reward"));
        let (placement, best, best_r) = (
            cols("placement"),
            cols("best_placement"),
            cols("best_reward"),
        );
        assert_eq!(curves.1.len(), 2 * (60 + 40 + 40), "{method}");
        let learner = !method.contains("climb") && method != "annealing";
        let mut before: Option<(&str, &str, [usize; 9])> = None;
        for r in 0..curves.1.len() {
            let p: usize = phase[r].parse().unwrap();
            // The placement held and the best one are placements of the table, with its R.
            let at = |i: &str, rew: &str| {
                let i: usize = i.parse().unwrap();
                let (pos, want) = tables[p].get(&i).unwrap_or_else(|| panic!("{method}: {i}"));
                assert_eq!(rew.parse::<f64>().unwrap(), *want, "{method} row {r}");
                levels(&axes, pos)
            };
            at(best[r], best_r[r]);
            let lv = at(placement[r], reward[r]);
            for m in 0..3 {
                z_levels[m].insert(lv[3 * m + 2]);
            }
            // The learners move every UAV one grid step per step (SPEC.md 10); the searches
            // report their last probe, which may be a neighbour's neighbour.
            match before {
                Some((s0, p0, lv0)) if learner && (s0, p0) == (seed[r], phase[r]) => {
                    for c in 0..9 {
                        assert!(
                            lv[c].abs_diff(lv0[c]) <= 1,
                            "{method} row {r}: {lv0:?} → {lv:?}"
                        );
                    }
                    // A step between 20 and 50 m crosses UMa-AV's 22.5 m.
                    crossings += (0..3)
                        .filter(|m| {
                            let (a, b) = (lv0[3 * m + 2], lv[3 * m + 2]);
                            a.min(b) == 1 && a.max(b) == 2
                        })
                        .count();
                }
                _ => {}
            }
            before = Some((seed[r], phase[r], lv));
        }
    }
    // Every UAV stood at every height at some point, and many steps crossed 22.5 m.
    for (m, z) in z_levels.iter().enumerate() {
        assert_eq!(z.len(), HEIGHTS.len(), "UAV{}: heights {z:?}", m + 1);
    }
    assert!(crossings > 10, "{crossings} steps between 20 and 50 m");
}

#[test]
fn reproduce_over_three_heights_runs_end_to_end() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // Three heights, one above 22.5 m, the `a2g` access model; 20 + 10 + 10 iterations.
    let text = edited(
        &edited(
            &edited(REDUCED, "z_m = [10.0, 20.0]", "z_m = [10.0, 20.0, 120.0]"),
            "train_iterations = 80",
            "train_iterations = 20",
        ),
        "validation_iterations = 40",
        "validation_iterations = 10",
    );
    write(d, "tiny.toml", &format!("{text}{A2G}"));
    let args = [
        "reproduce",
        "--scenario",
        "tiny.toml",
        "--seeds",
        "1",
        "--no-tuned",
        "--backend",
        "cpu",
        "--out",
        "out",
    ];
    ok(&skyhaul(&args, d));
    let out = d.join("out");
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&out.join("summary.json"))).expect("summary.json parses");
    assert!(summary["claims"].as_array().is_some_and(|c| !c.is_empty()));
    // Every final placement is a row of its phase's table, with its R, at the heights.
    let tables = lookup(&out.join("tables"), 3);
    let axes = axes(&tables);
    assert_eq!(axes[2], [10.0, 20.0, 120.0]);
    let finals = csv_rows(&out.join("final-placements.csv"));
    let (phase, placement, reward) = (
        column(&finals, "phase"),
        column(&finals, "placement"),
        column(&finals, "reward"),
    );
    assert_eq!(finals.1.len(), METHODS.len() * 3);
    for r in 0..finals.1.len() {
        let p: usize = phase[r].parse().unwrap();
        let (_, want) = tables[p][&placement[r].parse::<usize>().unwrap()];
        assert_eq!(reward[r].parse::<f64>().unwrap(), want, "final row {r}");
    }
    // The map puts the UAVs at phase 0's Opt, the first row of the highest reward.
    let opt = (0..PLACEMENTS_3)
        .max_by(|a, b| tables[0][a].1.total_cmp(&tables[0][b].1).then(b.cmp(a)))
        .unwrap();
    let map = csv_rows(&out.join("figures/map.csv"));
    let uavs: Vec<[f64; 3]> = map
        .1
        .iter()
        .filter(|r| r[0] == "opt_uav")
        .map(|r| std::array::from_fn(|i| r[2 + i].parse().unwrap()))
        .collect();
    let pos = tables[0][&opt].0;
    assert_eq!(
        uavs,
        [0, 1, 2].map(|m| [pos[3 * m], pos[3 * m + 1], pos[3 * m + 2]])
    );
    for f in ["report.md", "figures/map.png", "train/train-report.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}
