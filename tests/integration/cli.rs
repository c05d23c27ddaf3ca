//! The real CLI, run in temp dirs: every subcommand once, determinism, bad inputs.

use std::path::Path;

use crate::util::{edited, ok, skyhaul, write, SMALL};

fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn scenario_show_output_is_a_valid_scenario_file() {
    let t = tempfile::tempdir().unwrap();
    let shown = ok(&skyhaul(&["scenario", "show"], t.path()));
    assert!(shown.contains("isd_m = 750.0"));
    write(t.path(), "paper.toml", &shown);
    let checked = ok(&skyhaul(&["scenario", "check", "paper.toml"], t.path()));
    assert!(checked.contains("18928 placements"), "{checked}");
}

#[test]
fn scenario_export_writes_users_cells_candidates() {
    let t = tempfile::tempdir().unwrap();
    ok(&skyhaul(
        &["scenario", "export", "--phase", "1", "--dir", "out"],
        t.path(),
    ));
    let users = std::fs::read_to_string(t.path().join("out/users.csv")).unwrap();
    assert!(users.starts_with("id,x,y,z,mc,region,team\n"));
    assert_eq!(users.lines().count(), 501);
    let cells = std::fs::read_to_string(t.path().join("out/cells.csv")).unwrap();
    assert!(cells.starts_with("id,kind,site,x,y,z,azimuth_deg,downtilt_deg,power_dbm\n"));
    assert_eq!(cells.lines().count(), 22);
    let cands = std::fs::read_to_string(t.path().join("out/candidates.csv")).unwrap();
    assert_eq!(cands.lines().count(), 1 + 80);
}

#[test]
fn links_evaluates_both_profiles_and_sector_gain() {
    let t = tempfile::tempdir().unwrap();
    write(t.path(), "in.csv", "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h,az_deg,downtilt_deg\n0,0,32,18,0,1.5,30,10\n0,0,32,2000,0,1.5,30,10\n");
    ok(&skyhaul(
        &[
            "links",
            "--profile",
            "paper",
            "--input",
            "in.csv",
            "--out",
            "paper.csv",
        ],
        t.path(),
    ));
    ok(&skyhaul(
        &[
            "links",
            "--profile",
            "38901",
            "--input",
            "in.csv",
            "--out",
            "tr.csv",
        ],
        t.path(),
    ));
    let rows = |f: &str| -> Vec<Vec<f64>> {
        let mut rd = csv::Reader::from_path(t.path().join(f)).unwrap();
        assert_eq!(rd.headers().unwrap().len(), 15);
        rd.records()
            .map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (p, tr) = (rows("paper.csv"), rows("tr.csv"));
    // pl_db by hand (SPEC.md 4): d2D = 18 m is LOS, 28 + 22·log10(35.4154) + 20·log10(3.5).
    assert!((p[0][13] - 72.96358609370319).abs() < 1e-9);
    // At 2000 m the 38901 LOS branch is PL2 beyond the breakpoint, so the average differs.
    assert!((p[1][13] - 153.05028434709197).abs() < 1e-9);
    assert!((tr[1][13] - 153.12173546044758).abs() < 1e-9);
    // 38901 Table 7.3-1 with 10° tilt, 18 m away, 30° off boresight.
    let theta = 90.0 + (30.5f64 / 18.0).atan().to_degrees();
    let want = 8.0
        - (12.0 * ((theta - 100.0) / 65.0f64).powi(2) + 12.0 * (30.0 / 65.0f64).powi(2)).min(30.0);
    assert!((p[0][14] - want).abs() < 1e-9);
}

#[test]
fn table_is_byte_identical_for_a_seed_and_differs_for_another() {
    let t = tempfile::tempdir().unwrap();
    write(t.path(), "small.toml", SMALL);
    write(
        t.path(),
        "other.toml",
        &edited(SMALL, "seed = 11", "seed = 12"),
    );
    let out = ok(&skyhaul(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--all-phases",
            "--backend",
            "cpu",
            "--out",
            "a",
        ],
        t.path(),
    ));
    assert!(out.contains("phase 1: 512 placements"), "{out}");
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            "small.toml",
            "--phase",
            "1",
            "--backend",
            "cpu",
            "--out",
            "b",
        ],
        t.path(),
    ));
    ok(&skyhaul(
        &[
            "table",
            "--scenario",
            "other.toml",
            "--phase",
            "1",
            "--backend",
            "cpu",
            "--out",
            "c",
        ],
        t.path(),
    ));
    let read = |p: &str| std::fs::read(t.path().join(p)).unwrap();
    assert_eq!(read("a/phase1.csv"), read("b/phase1.csv"));
    assert_ne!(read("a/phase1.csv"), read("c/phase1.csv"));
    let meta: serde_json::Value = serde_json::from_slice(&read("a/phase0.json")).unwrap();
    assert_eq!(meta["backend"], "cpu");
    assert_eq!(meta["placements"], 512);
    assert!(
        meta["reference"]["seven_macro"]["mc"]["dl_p50"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // The Opt row is the CSV's row of highest reward.
    let table = skyhaul::table::PhaseTable::read(&t.path().join("a"), 0, None).unwrap();
    let best = table.rows.iter().map(|r| r.reward).fold(f64::MIN, f64::max);
    assert_eq!(table.meta.opt.reward, best);
    assert_eq!(table.rows[table.meta.opt.index], table.meta.opt);
    // A reader refuses a table of another scenario.
    let other = skyhaul::Scenario::from_toml(&edited(SMALL, "seed = 11", "seed = 12")).unwrap();
    let err = skyhaul::table::PhaseTable::read(&t.path().join("a"), 0, Some(&other.model_hash()))
        .unwrap_err();
    assert!(err.to_string().contains("different scenario"), "{err}");
}

#[test]
fn bad_scenarios_name_the_field_exit_non_zero_and_write_nothing() {
    let cases: &[(&str, &str)] = &[
        ("[users]\ncount = \"many\"\n", "count"),
        ("[macro_bs]\nheight_m = -32.0\n", "macro_bs.height_m"),
        ("[users]\ncount = -5\n", "count"),
        ("[candidates]\nz_m = []\n", "candidates.z_m"),
        (
            "[candidates]\nuav1 = { x_m = [], y_m = [0.0] }\n",
            "candidates.uav1.x_m",
        ),
        ("[users]\ncolour = 3\n", "colour"),
        ("[reward]\ndrop = 0.6\n", "reward"),
        (
            "[candidates]\nmin_site_separation_m = 5000.0\n",
            "candidates.min_site_separation_m",
        ),
        ("[tdd]\ndl1 = 0.5\n", "tdd"),
        ("[propagation]\nprofile = \"itu\"\n", "profile"),
        ("[candidates]\nz_m = [10.0, 350.0]\n", "candidates.z_m"),
        ("[agents]\nlearning_rate = 0.0\n", "agents.learning_rate"),
    ];
    for (toml, field) in cases {
        let t = tempfile::tempdir().unwrap();
        write(t.path(), "bad.toml", toml);
        for args in [
            vec![
                "table",
                "--scenario",
                "bad.toml",
                "--backend",
                "cpu",
                "--out",
                "out",
            ],
            vec!["scenario", "check", "bad.toml"],
        ] {
            let out = skyhaul(&args, t.path());
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "{toml} was accepted");
            assert!(
                err.contains(field),
                "{toml}: error does not name `{field}`: {err}"
            );
            assert!(
                err.contains("bad.toml"),
                "{toml}: error does not name the file: {err}"
            );
            assert!(files_in(&t.path().join("out")).is_empty());
        }
    }
}

#[test]
fn a_phase_that_does_not_exist_is_refused_before_any_output() {
    let t = tempfile::tempdir().unwrap();
    let out = skyhaul(
        &["table", "--phase", "6", "--backend", "cpu", "--out", "out"],
        t.path(),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("phase 6 does not exist"));
    assert!(files_in(&t.path().join("out")).is_empty());
    let out = skyhaul(
        &["scenario", "export", "--phase", "7", "--dir", "x"],
        t.path(),
    );
    assert!(!out.status.success());
    assert!(files_in(&t.path().join("x")).is_empty());
}

#[test]
fn bad_links_input_names_the_column() {
    let t = tempfile::tempdir().unwrap();
    write(
        t.path(),
        "in.csv",
        "bs_x,bs_y,bs_h,ut_x,ut_y\n0,0,32,18,0\n",
    );
    let out = skyhaul(&["links", "--input", "in.csv", "--out", "o.csv"], t.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("ut_h"));
    write(
        t.path(),
        "in2.csv",
        "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h\n0,0,32,18,0,abc\n",
    );
    let out = skyhaul(&["links", "--input", "in2.csv", "--out", "o.csv"], t.path());
    assert!(String::from_utf8_lossy(&out.stderr).contains("row 1"));
    assert!(!t.path().join("o.csv").exists());
}

#[test]
fn bad_uav_end_rows_are_refused_with_the_row_column_and_range() {
    // SPEC.md 4.1: a UAV above 300 m, or an access UAV at or below its user, is refused
    // with the range; an unknown `uav_end` with the values it takes. A good row first, so
    // that a refusal after rows were read still writes nothing.
    let head = "bs_x,bs_y,bs_h,ut_x,ut_y,ut_h,uav_end";
    let good = "0,0,32,200,0,150,ut";
    let cases: [(String, &[&str]); 6] = [
        (
            format!("{head}\n{good}\n0,0,32,200,0,1.5,uav\n"),
            &[
                "row 2 (line 3)",
                "`uav_end` = \"uav\"",
                "valid bs, ut or empty",
            ],
        ),
        (
            format!("{head}\n{good}\n0,0,32,200,0,1.5,BS\n"),
            &[
                "row 2 (line 3)",
                "`uav_end` = \"BS\"",
                "valid bs, ut or empty",
            ],
        ),
        (
            format!("{head}\n{good}\n0,0,32,200,0,300.5,ut\n"),
            &[
                "row 2 (line 3)",
                "`ut_h` = 300.5 is above the UAVs' 300 m (uav_end = ut)",
                "valid (0, 300] m",
            ],
        ),
        (
            format!("uav_end,bs_x,bs_y,bs_h,ut_x,ut_y,ut_h\nbs,0,0,301,200,0,1.5\n"),
            &[
                "row 1 (line 2)",
                "`bs_h` = 301 is above the UAVs' 300 m (uav_end = bs)",
                "valid (0, 300] m",
            ],
        ),
        (
            format!("{head}\n{good}\n0,0,1,200,0,1.5,bs\n"),
            &[
                "row 2 (line 3)",
                "`bs_h` = 1 is not above `ut_h` = 1.5",
                "valid (1.5, 300] m",
            ],
        ),
        (
            format!("{head}\n{good}\n0,0,40,200,0,40,bs\n"),
            &["`bs_h` = 40 is not above `ut_h` = 40", "valid (40, 300] m"],
        ),
    ];
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    write(d, "earlier.csv", "kept");
    for (input, needles) in cases {
        write(d, "in.csv", &input);
        for out in ["new.csv", "earlier.csv"] {
            let r = skyhaul(&["links", "--input", "in.csv", "--out", out], d);
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(1), "{input:?}: {err}");
            assert!(r.stdout.is_empty(), "{input:?}: printed to stdout");
            for n in [&["in.csv: links input: "][..], needles].concat() {
                assert!(err.contains(n), "{input:?}: no {n:?} in {err}");
            }
            assert!(!d.join("new.csv").exists(), "{input:?}: wrote new.csv");
            assert_eq!(std::fs::read(d.join("earlier.csv")).unwrap(), b"kept");
        }
    }
    // The edges themselves are accepted: 300 m, and an access UAV a hair above its user.
    write(
        d,
        "in.csv",
        &format!("{head}\n0,0,32,200,0,300,ut\n0,0,300,200,0,1.5,bs\n0,0,1.51,200,0,1.5,bs\n"),
    );
    let printed = ok(&skyhaul(
        &["links", "--input", "in.csv", "--out", "new.csv"],
        d,
    ));
    assert!(printed.contains("(3 links)"), "{printed}");
    let mut files = files_in(d);
    files.sort();
    assert_eq!(files, ["earlier.csv", "in.csv", "new.csv"]);
}

#[test]
fn bench_prints_placements_per_second() {
    let t = tempfile::tempdir().unwrap();
    write(t.path(), "small.toml", SMALL);
    let out = ok(&skyhaul(
        &[
            "bench",
            "--scenario",
            "small.toml",
            "--backend",
            "cpu",
            "--runs",
            "2",
        ],
        t.path(),
    ));
    assert!(out.contains("placements/s"), "{out}");
    ok(&skyhaul(&["info"], t.path()));
}
