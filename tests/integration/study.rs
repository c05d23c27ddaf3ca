//! `skyhaul study heights` through the real binary on a small scenario at three heights, one
//! of them above 22.5 m: every row against what `skyhaul table` gives for the same scenario
//! and access model (each common height's best row is the argmax of R over the table's rows
//! at that height, the mixed Opt is the table's Opt, the downtilt rows are the best of a
//! sub-grid table scored with the mixed table's bounds), the claim's verdict against the
//! tables' Opts, `reproduce`'s claim on the same heights, the example scenario's placement
//! count, and bad input refused with exit status 1 and nothing written.

use std::path::Path;

use skyhaul::placement::Placements;
use skyhaul::Scenario;

use crate::util::{edited, listing, ok, skyhaul, stderr, write, SMALL};

/// `SMALL` (120 users, a 2 × 2 ground grid per UAV, two phases) at 10, 20 and 50 m: 12
/// candidates per UAV, 1728 placements; 50 m takes TR 36.777 UMa-AV.
fn small_heights() -> String {
    edited(
        SMALL,
        "[candidates]\n",
        "[candidates]\nz_m = [10.0, 20.0, 50.0]\n",
    )
}

/// The paper's highest height [m], which the claim's "low" is measured against.
const LOW: f64 = 20.0;

/// The downtilts the study tries by default [deg] (its `--tilt-deg`).
const TILTS: [f64; 4] = [5.0, 15.0, 30.0, 60.0];

/// A CSV file as its header and rows of fields.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let mut r =
            csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let header = r.headers().unwrap().iter().map(String::from).collect();
        let rows = r
            .records()
            .map(|x| x.unwrap().iter().map(String::from).collect())
            .collect();
        Csv { header, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    fn get<'a>(&self, row: &'a [String], name: &str) -> &'a str {
        &row[self.col(name)]
    }

    fn num(&self, row: &[String], name: &str) -> f64 {
        self.get(row, name)
            .parse()
            .unwrap_or_else(|_| panic!("{name}: {:?}", self.get(row, name)))
    }

    /// The UAVs' heights of a table row [m].
    fn heights(&self, row: &[String]) -> Vec<f64> {
        (1..=3)
            .map(|m| self.num(row, &format!("uav{m}_z")))
            .collect()
    }

    /// The first row of highest reward among those `keep` keeps.
    fn argmax(&self, keep: impl Fn(&[String]) -> bool) -> Option<&Vec<String>> {
        let mut best: Option<&Vec<String>> = None;
        for r in self.rows.iter().filter(|r| keep(r)) {
            if best.is_none_or(|b| self.num(r, "reward") > self.num(b, "reward")) {
                best = Some(r);
            }
        }
        best
    }
}

/// The study's row of `set` for `access`, `phase` (and `height`, for the common rows).
fn study_row<'a>(
    h: &'a Csv,
    access: &str,
    phase: usize,
    set: &str,
    height: Option<f64>,
) -> &'a Vec<String> {
    h.rows
        .iter()
        .find(|r| {
            h.get(r, "access") == access
                && h.get(r, "phase") == phase.to_string()
                && h.get(r, "set") == set
                && height.is_none_or(|z| h.num(r, "height_m") == z)
        })
        .unwrap_or_else(|| panic!("no {set} row for {access} phase {phase} {height:?}"))
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&crate::util::read(path)).unwrap()
}

/// The study of `small.toml` into `out`, and `skyhaul table --all-phases` of the same
/// scenario with each access model into `t-<access>`, in a fresh folder.
fn study_and_tables() -> tempfile::TempDir {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let small = small_heights();
    write(d, "small.toml", &small);
    let a2g = format!("{small}[propagation]\nuav_access = \"a2g\"\n");
    write(d, "small-a2g.toml", &a2g);
    ok(&skyhaul(
        &[
            "study",
            "heights",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--out",
            "out",
        ],
        d,
    ));
    for (file, dir) in [("small.toml", "t-36777"), ("small-a2g.toml", "t-a2g-urban")] {
        let args = [
            "table",
            "--scenario",
            file,
            "--all-phases",
            "--backend",
            "cpu",
            "--format",
            "csv",
            "--out",
            dir,
        ];
        ok(&skyhaul(&args, d));
    }
    t
}

/// The KPI columns both files carry, compared as text: both write `{}` of the same f64.
const SHARED: [&str; 12] = [
    "drop_dl",
    "drop_ul",
    "dl_p5",
    "ul_p5",
    "dl_p50",
    "ul_p50",
    "bh_dl_1",
    "bh_dl_3",
    "bh_ul_2",
    "donor_1",
    "donor_2",
    "mean_dl_all",
];

#[test]
fn every_row_is_the_tables_best_of_its_set() {
    let t = study_and_tables();
    let d = t.path();
    let h = Csv::read(&d.join("out/heights.csv"));
    let mut low_opts = 0;
    for access in ["36777", "a2g-urban"] {
        for phase in 0..2 {
            let table = Csv::read(&d.join(format!("t-{access}/phase{phase}.csv")));
            let meta = json(&d.join(format!("t-{access}/phase{phase}.json")));
            // The study's own table has the same bounds as `skyhaul table`'s.
            let own = json(&d.join(format!("out/tables/{access}/phase{phase}.json")));
            assert_eq!(
                own["normalisation"], meta["normalisation"],
                "{access} {phase}"
            );
            let same = |s: &Vec<String>, r: &Vec<String>, what: &str| {
                assert_eq!(h.get(s, "index"), table.get(r, "index"), "{what}");
                assert_eq!(h.get(s, "reward"), table.get(r, "reward"), "{what}");
                for c in SHARED {
                    assert_eq!(h.get(s, c), table.get(r, c), "{what}: {c}");
                }
            };
            for z in [10.0, 20.0, 50.0] {
                let best = table
                    .argmax(|r| table.heights(r).iter().all(|x| *x == z))
                    .unwrap();
                same(
                    study_row(&h, access, phase, "common", Some(z)),
                    best,
                    &format!("{access} {phase} {z} m"),
                );
            }
            let best = table.argmax(|_| true).unwrap();
            assert_eq!(
                table.num(best, "index"),
                meta["opt"]["index"].as_f64().unwrap()
            );
            same(
                study_row(&h, access, phase, "mixed_opt", None),
                best,
                "mixed Opt",
            );
            let low = |r: &[String]| table.heights(r).iter().all(|x| *x <= LOW);
            same(
                study_row(&h, access, phase, "best_low", None),
                table.argmax(low).unwrap(),
                "low",
            );
            same(
                study_row(&h, access, phase, "best_high", None),
                table.argmax(|r| !low(r)).unwrap(),
                "high",
            );
            let opt_z: Vec<f64> = meta["opt"]["pos"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p[2].as_f64().unwrap())
                .collect();
            low_opts += opt_z.iter().all(|z| *z <= LOW) as usize;
        }
    }
    // The claim's verdict follows from the four tables' Opts alone.
    let want = match low_opts {
        4 => "holds",
        0 => "does_not_hold",
        _ => "partly",
    };
    let summary = json(&d.join("out/heights.json"));
    assert_eq!(summary["claim"]["id"], "low-heights");
    assert_eq!(summary["claim"]["verdict"], want);
    assert!(crate::util::read(&d.join("out/heights.md")).starts_with(b"# Heights study"));
    assert_eq!(
        &crate::util::read(&d.join("out/heights.png"))[..4],
        b"\x89PNG"
    );
}

/// Eq. 9 of MC KPIs `k` (`Kpis::NAMES` order) under the MC bounds `b` of a table's JSON.
fn reward(k: [f64; 6], b: &serde_json::Value) -> f64 {
    let names = ["drop_dl", "drop_ul", "dl_p5", "ul_p5", "dl_p50", "ul_p50"];
    let n: Vec<f64> = names
        .iter()
        .zip(k)
        .map(|(c, v)| {
            let (lo, hi) = (b["min"][c].as_f64().unwrap(), b["max"][c].as_f64().unwrap());
            if hi > lo {
                (v - lo) / (hi - lo)
            } else {
                0.0
            }
        })
        .collect();
    // The paper's weights ω = (0.5, 0.3, 0.2), SPEC.md 8.
    0.5 * ((1.0 - n[0]) + (1.0 - n[1])) / 2.0
        + 0.3 * (n[3] + n[2]) / 2.0
        + 0.2 * (n[5] + n[4]) / 2.0
}

#[test]
fn the_downtilt_rows_are_the_best_of_their_subgrid_under_the_tables_bounds() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "small.toml", &small_heights());
    ok(&skyhaul(
        &[
            "study",
            "heights",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--access",
            "36777",
            "--out",
            "out",
        ],
        d,
    ));
    let h = Csv::read(&d.join("out/heights.csv"));
    let bounds = json(&d.join("out/tables/36777/phase0.json"))["normalisation"]["mc"].clone();
    // Only the first phase has the downtilt axis by default.
    assert!(!h
        .rows
        .iter()
        .any(|r| h.get(r, "set") == "common_tilt_axis" && h.get(r, "phase") == "1"));
    let tilts = "downtilt_deg = [5.0, 15.0, 30.0, 60.0] }";
    for z in [10.0, 20.0, 50.0] {
        // The sub-grid as a scenario of its own: one height, every UAV with the axis.
        let mut sub = edited(
            SMALL,
            "[candidates]\n",
            &format!("[candidates]\nz_m = [{z:.1}]\n"),
        );
        for m in 1..=3 {
            let line = sub
                .lines()
                .find(|l| l.starts_with(&format!("uav{m} =")))
                .unwrap()
                .to_string();
            sub = edited(&sub, &line, &line.replace(" }", &format!(", {tilts}")));
        }
        write(d, "sub.toml", &sub);
        let dir = format!("sub{z}");
        ok(&skyhaul(
            &[
                "table",
                "--scenario",
                "sub.toml",
                "--phase",
                "0",
                "--backend",
                "cpu",
                "--out",
                &dir,
            ],
            d,
        ));
        let table = Csv::read(&d.join(format!("{dir}/phase0.csv")));
        let names = ["drop_dl", "drop_ul", "dl_p5", "ul_p5", "dl_p50", "ul_p50"];
        let r_of = |r: &[String]| reward(names.map(|c| table.num(r, c)), &bounds);
        let best = table
            .rows
            .iter()
            .fold(None, |b: Option<&Vec<String>>, r| match b {
                Some(b) if r_of(r) <= r_of(b) => Some(b),
                _ => Some(r),
            });
        let best = best.unwrap();
        let row = study_row(&h, "36777", 0, "common_tilt_axis", Some(z));
        assert!((h.num(row, "reward") - r_of(best)).abs() < 1e-12, "{z} m");
        // Each UAV has 4 ground points × 4 downtilts, the downtilt fastest (SPEC.md 3).
        let index = table.num(best, "index") as usize;
        for m in 1..=3usize {
            let c = index / 16usize.pow(3 - m as u32) % 16;
            assert_eq!(
                h.num(row, &format!("uav{m}_tilt_deg")),
                TILTS[c % 4],
                "{z} m UAV{m}"
            );
            for a in ["x", "y", "z"] {
                let col = format!("uav{m}_{a}");
                assert_eq!(h.get(row, &col), table.get(best, &col), "{z} m {col}");
            }
        }
        // The scenario's own downtilt (5°) is among the four: the axis can only do better.
        let common = study_row(&h, "36777", 0, "common", Some(z));
        assert!(h.num(row, "reward") >= h.num(common, "reward"), "{z} m");
    }
}

#[test]
fn reproduce_on_heights_above_the_papers_checks_the_claim() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = format!(
        "{}[agents]\ntrain_iterations = 40\nvalidation_iterations = 20\nreplay_capacity = 100\n",
        small_heights()
    );
    write(d, "small.toml", &s);
    ok(&skyhaul(
        &[
            "reproduce",
            "--scenario",
            "small.toml",
            "--seeds",
            "2",
            "--backend",
            "cpu",
            "--no-tuned",
            "--out",
            "out",
        ],
        d,
    ));
    let summary = json(&d.join("out/summary.json"));
    let claims = summary["claims"].as_array().unwrap();
    let c = claims
        .iter()
        .find(|c| c["id"] == "low-heights")
        .expect("the heights claim");
    let low = (0..2)
        .filter(|p| {
            let m = json(&d.join(format!("out/tables/phase{p}.json")));
            m["opt"]["pos"]
                .as_array()
                .unwrap()
                .iter()
                .all(|q| q[2].as_f64().unwrap() <= LOW)
        })
        .count();
    let want = ["does_not_hold", "partly", "holds"][low];
    assert_eq!(c["verdict"], want);
    let report = String::from_utf8(crate::util::read(&d.join("out/report.md"))).unwrap();
    assert!(report.contains("### low-heights"));
}

#[test]
fn the_heights_example_states_its_placements() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenarios/heights.toml"
    );
    let text = String::from_utf8(crate::util::read(Path::new(file))).unwrap();
    let s = Scenario::from_toml(&text).unwrap();
    // The paper's ground points (its candidates over its two heights), at each height.
    let paper = Placements::new(&Scenario::paper());
    let n: usize = paper
        .counts()
        .iter()
        .map(|c| c / 2 * s.candidates.z_m.len())
        .product();
    assert_eq!(s.candidates.z_m.len(), 9);
    let t = tempfile::tempdir().unwrap();
    let out = ok(&skyhaul(&["scenario", "check", file], t.path()));
    assert!(out.contains(&format!("ok ({n} placements")), "{out}");
    // Its comment gives the same count, in groups of three digits.
    let grouped = n
        .to_string()
        .as_bytes()
        .rchunks(3)
        .rev()
        .map(|c| std::str::from_utf8(c).unwrap())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        text.contains(&format!("{grouped} placements")),
        "the comment does not say {grouped}"
    );
}

#[test]
fn bad_input_is_refused_with_exit_1_and_nothing_written() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "small.toml", &small_heights());
    write(d, "file", "mine");
    // An output folder whose figure path is a folder of someone else's.
    std::fs::create_dir_all(d.join("taken/heights.png")).unwrap();
    write(&d.join("taken"), "keep.txt", "ours");
    let before = listing(d);
    let small = ["--scenario", "small.toml"];
    let cpu = ["--backend", "cpu"];
    let with =
        |rest: &[&'static str]| -> Vec<&'static str> { [&small[..], &cpu[..], rest].concat() };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            with(&["--access", "36777,foo", "--out", "out"]),
            "--access \"foo\": expected 36777 or a2g",
        ),
        (
            with(&["--a2g-environment", "rural", "--out", "out"]),
            "--a2g-environment \"rural\"",
        ),
        (
            with(&["--tilt-deg", "5,100", "--out", "out"]),
            "--tilt-deg \"5,100\": 100 is outside [-90, 90]",
        ),
        (
            with(&["--phase", "2", "--out", "out"]),
            "phase 2 does not exist",
        ),
        (
            with(&["--memory-limit", "1M", "--out", "out"]),
            "study heights would hold about",
        ),
        (
            with(&["--out", "file"]),
            "--out file: is a regular file, not a folder",
        ),
        (
            with(&["--out", "taken"]),
            "--out taken/heights.png: is a folder, not a regular file",
        ),
        (
            [&small[..], &["--backend", "tpu", "--out", "out"]].concat(),
            "unknown backend \"tpu\"",
        ),
        (
            [
                &["--scenario", "missing.toml"][..],
                &cpu[..],
                &["--out", "out"],
            ]
            .concat(),
            "missing.toml",
        ),
    ];
    for (extra, needle) in cases {
        let args: Vec<&str> = ["study", "heights"].iter().chain(&extra).copied().collect();
        let out = skyhaul(&args, d);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: no {needle:?} in {err}");
        assert!(out.stdout.is_empty(), "{extra:?} printed to stdout");
        assert_eq!(listing(d), before, "{extra:?} changed the folder");
    }
}

/// Whether a `.skyhaul-staging-*` folder under `dir` holds `rel` (the study is under way).
fn staged(dir: &Path, rel: &str) -> bool {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(".skyhaul-staging-")
                && e.path().join(rel).is_file()
        })
}

#[test]
fn an_interrupted_study_leaves_the_folder_as_it_was() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // The paper's grid at three heights, one phase: a few seconds of tables, long enough to
    // be interrupted after its first table is staged.
    write(
        d,
        "grid.toml",
        "[phases]\ncount = 1\n[candidates]\nz_m = [10.0, 20.0, 50.0]\n",
    );
    std::fs::create_dir(d.join("out")).unwrap();
    write(d, "out/keep.txt", "ours");
    let before = listing(d);
    let args = [
        "study",
        "heights",
        "--scenario",
        "grid.toml",
        "--backend",
        "cpu",
        "--out",
        "out",
    ];
    let mut child = crate::util::command(&args, d)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !staged(d, "tables/36777/phase0.json") {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the study ended before its first table was staged"
        );
        assert!(t0.elapsed().as_secs() < 120, "no table staged after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: signalling our own child process by its id.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(stderr(&out).contains("interrupted by SIGINT"));
    assert_eq!(
        listing(d),
        before,
        "the interrupted study changed the folder"
    );
}
