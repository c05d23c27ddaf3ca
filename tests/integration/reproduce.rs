//! `skyhaul reproduce` through the real binary on a reduced scenario (`util::REDUCED`, run
//! once per process by `util::reduced_run`, and copied where a test changes the folder):
//! every promised file exists and parses, the report's numbers are the summaries' numbers,
//! and the Opt row of the KPI figure's CSV is the table's best row.

use std::collections::HashMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use serde_json::Value;
use skyhaul::kpi::Kpis;
use skyhaul::reproduce::{fmt_number, number_line, Measured, FIGURES};
use skyhaul::table::PhaseTable;

use crate::util::{
    command, copy_tree, ok, reduced_run, skyhaul, slow_reduced, write, METHODS, REDUCED,
    REDUCED_SEEDS,
};

const SEEDS: usize = REDUCED_SEEDS;

/// `reduced_run`'s folder copied into a fresh one, for a test that changes it; the copy and
/// its `out`.
fn own_copy() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    copy_tree(&reduced_run().path, dir.path());
    let out = dir.path().join("out");
    (dir, out)
}

/// `reproduce --scenario scenario` for `SEEDS` seeds on the CPU into `out`, in `dir`.
fn reproduce_args(scenario: &str) -> Vec<String> {
    let seeds = SEEDS.to_string();
    let args = ["reproduce", "--scenario", scenario, "--seeds", &seeds];
    let rest = ["--backend", "cpu", "--out", "out"];
    args.iter().chain(&rest).map(|a| a.to_string()).collect()
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The files `s` lists, under the run's folder `dir` (the run wrote them relative to it).
fn files(dir: &Path, s: &Value) -> Vec<PathBuf> {
    s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| dir.join(f.as_str().unwrap()))
        .collect()
}

/// JSON number, NaN for null (serde_json writes NaN as null).
fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn check_parses(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.display();
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
            assert_eq!(&bytes[12..16], b"IHDR", "{name}");
            let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
            let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
            assert!(w >= 800 && h >= 600, "{name}: {w}x{h}");
        }
        Some("svg") => {
            let t = String::from_utf8(bytes).unwrap();
            assert!(
                t.trim_start().starts_with("<svg") && t.trim_end().ends_with("</svg>"),
                "{name}"
            );
            assert!(t.contains("<text"), "{name} has no text");
        }
        Some("csv") => {
            let mut rd = csv::Reader::from_reader(bytes.as_slice());
            let cols = rd.headers().unwrap().len();
            assert!(cols >= 2, "{name}");
            let mut n = 0;
            for r in rd.records() {
                assert_eq!(
                    r.unwrap_or_else(|e| panic!("{name}: {e}")).len(),
                    cols,
                    "{name}"
                );
                n += 1;
            }
            assert!(n >= 1, "{name} has no rows");
        }
        Some("json") => {
            serde_json::from_slice::<Value>(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        Some("md") => assert!(
            String::from_utf8(bytes).unwrap().starts_with("# "),
            "{name}"
        ),
        _ => panic!("unexpected file {name}"),
    }
}

/// Every file under `dir`, recursively.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            v.extend(walk(&p));
        } else {
            v.push(p);
        }
    }
    v.sort();
    v
}

#[test]
fn reproduce_writes_every_promised_file_each_parses_and_a_rerun_overwrites() {
    let r = reduced_run();
    let out = r.path.join("out");
    let listed = files(&r.path, &summary(&out));
    for f in &listed {
        let named = f.strip_prefix(&r.path).unwrap().display().to_string();
        assert!(r.stdout.contains(&named), "stdout does not name {named}");
        check_parses(f);
    }
    for job in FIGURES {
        for ext in ["svg", "png", "csv"] {
            let p = out.join("figures").join(format!("{}.{ext}", job.stem));
            assert!(listed.contains(&p), "{} is not in the summary", p.display());
        }
    }
    for p in [
        "report.md",
        "summary.json",
        "final-placements.csv",
        "train/train-report.json",
        "tables/phase2.csv",
    ] {
        assert!(listed.contains(&out.join(p)), "{p} missing");
    }
    // Nothing but the listed files: no temporary file survives.
    let mut sorted = listed.clone();
    sorted.sort();
    assert_eq!(walk(&out), sorted);

    // A second run into a folder holding the first replaces every file and leaves nothing
    // else.
    let (copy, copy_out) = own_copy();
    ok(&skyhaul(&reproduce_args("reduced.toml"), copy.path()));
    let moved = |v: &[PathBuf]| -> Vec<PathBuf> {
        v.iter()
            .map(|f| copy.path().join(f.strip_prefix(&r.path).unwrap()))
            .collect()
    };
    assert_eq!(walk(&copy_out), moved(&sorted));
    assert_eq!(files(copy.path(), &summary(&copy_out)), moved(&listed));
}

/// Rows of a `<method>-summary.csv` as column → value maps, in phase order.
fn train_summary(out: &Path, method: &str) -> Vec<HashMap<String, f64>> {
    let mut rd =
        csv::Reader::from_path(out.join("train").join(format!("{method}-summary.csv"))).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records()
        .map(|r| {
            h.iter()
                .cloned()
                .zip(r.unwrap().iter().map(|v| v.parse().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

fn claim<'a>(s: &'a Value, id: &str) -> &'a Value {
    s["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
}

fn number(c: &Value, name: &str) -> f64 {
    let n = c["numbers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["name"] == name)
        .unwrap_or_else(|| panic!("no number {name:?} in {}", c["id"]));
    num(&n["value"])
}

fn same(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn reproduce_report_numbers_match_the_summaries() {
    let r = reduced_run();
    let out = r.path.join("out");
    let s = summary(&out);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let claims = s["claims"].as_array().unwrap();
    assert_eq!(claims.len(), 6);
    for c in claims {
        for n in c["numbers"].as_array().unwrap() {
            let m = Measured {
                name: n["name"].as_str().unwrap().into(),
                value: num(&n["value"]),
                lo: num(&n["lo"]),
                hi: num(&n["hi"]),
                unit: n["unit"].as_str().unwrap().into(),
            };
            assert!(
                report.contains(&number_line(&m)),
                "report lacks {:?}",
                number_line(&m)
            );
        }
        let verdict = match c["verdict"].as_str().unwrap() {
            "holds" => "yes",
            "partly" => "partly",
            "does_not_hold" => "no",
            _ => "not measured",
        };
        // The overview line: id, headline, verdict; and the claim's own verdict line.
        let overview = format!(
            "| [{0}](#{0}) | {1} | {verdict} |",
            c["id"].as_str().unwrap(),
            c["headline"].as_str().unwrap()
        );
        assert!(report.contains(&overview), "report lacks {overview:?}");
        assert!(report.contains(&format!("**Holds:** {verdict}\n")));
    }
    for st in s["stages"].as_array().unwrap() {
        assert!(report.contains(&format!(
            "| {} | {:.2} |",
            st["stage"].as_str().unwrap(),
            num(&st["seconds"])
        )));
    }
    assert!(report.contains(s["scenario_hash"].as_str().unwrap()));
    assert!(report.contains(&format!(
        "tables on backend `cpu` ({})",
        s["adapter"].as_str().unwrap()
    )));

    // The claims' numbers are the training summaries' numbers.
    let decrl = train_summary(&out, "decrl-ae-vas");
    let conv = claim(&s, "convergence");
    assert!(same(
        number(
            conv,
            "decrl-ae-vas: iterations to 95 % of Opt (seeds that reached it)"
        ),
        decrl[0]["iterations_to_95_mean"]
    ));
    assert!(same(
        number(conv, "decrl-ae-vas: seeds that never reached 95 % of Opt"),
        decrl[0]["never_reached_95"]
    ));
    let gap = claim(&s, "validation-gap");
    for (p, row) in decrl.iter().enumerate().skip(1) {
        let want = 100.0 * (1.0 - row["average_mean"] / row["opt_reward"]);
        assert!(
            same(
                number(gap, &format!("phase {p}: gap of the average reward to Opt")),
                want
            ),
            "phase {p}"
        );
        let want = 100.0 * (1.0 - row["final_mean"] / row["opt_reward"]);
        assert!(
            same(
                number(gap, &format!("phase {p}: gap of the final reward to Opt")),
                want
            ),
            "phase {p}"
        );
    }
    let rank = claim(&s, "ranking");
    for m in METHODS {
        let t = train_summary(&out, m);
        assert!(
            same(
                number(rank, &format!("{m}: average reward, training phase")),
                t[0]["average_mean"]
            ),
            "{m}"
        );
        // Validation phases are equally long, so the pooled mean is the mean of the phase means.
        let v = t[1..].iter().map(|p| p["average_mean"]).sum::<f64>() / (t.len() - 1) as f64;
        assert!(
            same(
                number(rank, &format!("{m}: average reward, validation phases")),
                v
            ),
            "{m}"
        );
    }
    // RL vs Opt: the gaps are those of the KPI figure's rows.
    let fig9 = kpi_rows(&out);
    let (opt, rl) = (
        &fig9["six_macro_3uav_opt"],
        &fig9["six_macro_3uav_decrl_ae_vas"],
    );
    let vs = claim(&s, "rl-vs-opt");
    assert!(same(
        number(vs, "DL 5 % throughput: Opt minus DecRL-AE&VAS"),
        opt["dl_p5"] - rl["dl_p5"]
    ));
    assert!(same(
        number(vs, "UL 50 % throughput: Opt minus DecRL-AE&VAS"),
        opt["ul_p50"] - rl["ul_p50"]
    ));
    assert!(same(
        number(vs, "UL drop rate: DecRL-AE&VAS minus Opt"),
        100.0 * (rl["drop_ul"] - opt["drop_ul"])
    ));
    assert_eq!(fmt_number(f64::NAN), "n/a");
}

/// The rows of fig9-kpis.csv by case, column → value.
fn kpi_rows(out: &Path) -> HashMap<String, HashMap<String, f64>> {
    let mut rd = csv::Reader::from_path(out.join("figures/fig9-kpis.csv")).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records()
        .map(|r| {
            let r = r.unwrap();
            let row = h
                .iter()
                .cloned()
                .zip(r.iter().map(|v| v.parse().unwrap_or(f64::NAN)))
                .collect();
            (r[0].to_string(), row)
        })
        .collect()
}

fn kpis_of(row: &HashMap<String, f64>) -> [f64; 6] {
    Kpis::NAMES.map(|n| row[n])
}

#[test]
fn reproduce_kpi_figure_opt_row_is_the_tables_best_row() {
    let out = reduced_run().path.join("out");
    let t0 = PhaseTable::read(&out.join("tables"), 0, None).unwrap();
    let best = &t0.rows[skyhaul::oracle::argmax_reward(&t0.rows)];
    let rows = kpi_rows(&out);
    let opt = &rows["six_macro_3uav_opt"];
    // Exact equality: both went through f64's shortest round-trip formatting.
    assert_eq!(kpis_of(opt), best.kpi.mc.to_array());
    assert_eq!(opt["placement"], best.index as f64);
    assert_eq!(
        kpis_of(&rows["seven_macro"]),
        t0.meta.reference.seven_macro.mc.to_array()
    );
    assert_eq!(
        kpis_of(&rows["six_macro"]),
        t0.meta.reference.six_macro.mc.to_array()
    );

    // The RL row is the mean over seeds of the KPIs at DecRL-AE&VAS's final phase-0 placements.
    let mut rd = csv::Reader::from_path(out.join("final-placements.csv")).unwrap();
    let finals: Vec<usize> = rd
        .records()
        .map(|x| x.unwrap())
        .filter(|x| &x[0] == "decrl-ae-vas" && &x[2] == "0")
        .map(|x| x[3].parse().unwrap())
        .collect();
    assert_eq!(finals.len(), SEEDS);
    let rl = kpis_of(&rows["six_macro_3uav_decrl_ae_vas"]);
    for (k, got) in rl.iter().enumerate() {
        let want = finals
            .iter()
            .map(|&i| t0.rows[i].kpi.mc.to_array()[k])
            .sum::<f64>()
            / SEEDS as f64;
        assert!(same(*got, want), "{}: {got} vs {want}", Kpis::NAMES[k]);
    }
}

#[test]
fn reproduce_refuses_zero_seeds_and_names_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let o = skyhaul(
        &[
            "reproduce",
            "--seeds",
            "0",
            "--backend",
            "cpu",
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--seeds"));
    // Refused before any work: nothing was written.
    assert!(!dir.path().join("out").exists());
}

#[test]
fn reproduce_killed_mid_run_leaves_every_promised_file_whole() {
    let (copy, out) = own_copy();
    let listed = files(copy.path(), &summary(&out));
    // A longer rerun (more iterations; the tables stay valid), killed while it trains.
    write(copy.path(), "slow.toml", &slow_reduced());
    let mut child = command(&reproduce_args("slow.toml"), copy.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the rerun ended before the kill: the test needs a slower fixture"
    );
    child.kill().unwrap();
    assert_eq!(child.wait().unwrap().signal(), Some(libc::SIGKILL));
    // Every promised name holds a whole file, old or new; a killed process may leave only
    // its temporary files (dot-names), never a truncated file under a promised name.
    for f in &listed {
        check_parses(f);
    }
    for f in walk(&out) {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            listed.contains(&f) || name.starts_with('.'),
            "stray file {}",
            f.display()
        );
    }
}

#[test]
fn reproduce_with_dynamic_traffic_sets_each_claim_beside_its_full_buffer_verdict() {
    // The reduced scenario with full buffer (the shared run), and with dynamic traffic over
    // 0.5 s for the first agent preset only. The dynamic run's comparison must hold the
    // full-buffer run's claims exactly (it redoes them in memory), and its report must count
    // the changed verdicts.
    let full = reduced_run().path.join("out");
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{REDUCED}[traffic]\nmodel = \"dynamic\"\nduration_s = 0.5\n");
    write(dir.path(), "dynamic.toml", &text);
    let mut args = reproduce_args("dynamic.toml");
    args.push("--no-tuned".into());
    ok(&skyhaul(&args, dir.path()));
    let dynamic = dir.path().join("out");
    let (f, d) = (summary(&full), summary(&dynamic));
    assert!(f.get("full_buffer_claims").is_none());
    assert_eq!(d["full_buffer_claims"], f["claims"]);
    assert_ne!(d["scenario_hash"], f["scenario_hash"]);
    let verdicts = |s: &Value, key: &str| -> Vec<String> {
        s[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["verdict"].to_string())
            .collect()
    };
    let (fv, dv) = (verdicts(&d, "full_buffer_claims"), verdicts(&d, "claims"));
    let changed = fv.iter().zip(&dv).filter(|(a, b)| a != b).count();
    let report = std::fs::read_to_string(dynamic.join("report.md")).unwrap();
    assert!(report.contains("## Which claims change with dynamic traffic"));
    let line = format!(
        "{changed} of {} verdicts change with dynamic traffic.",
        dv.len()
    );
    assert!(report.contains(&line), "{line}\n{report}");
    let full_report = std::fs::read_to_string(full.join("report.md")).unwrap();
    assert!(!full_report.contains("Which claims change"));
}

#[test]
fn reproduce_refuses_an_unknown_traffic_model_and_names_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let o = skyhaul(
        &["reproduce", "--traffic", "bursty", "--out", "o"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--traffic") && err.contains("full_buffer or dynamic"),
        "{err}"
    );
    assert!(!dir.path().join("o").exists());
}
