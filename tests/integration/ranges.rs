//! Scenario values the model cannot take, through the real binary: every class of bad value
//! (out of range, wrong list length, wrong type, broken rule between keys, agent settings
//! that cannot train, team walks of no end in sight) is refused by `scenario check` and by
//! `table` with exit status 1, a message that names the file, the field and the valid range
//! or rule, and nothing written.

use crate::util::{run_within, scenario_refused, LIMIT};

#[test]
fn values_out_of_their_range_are_refused_with_the_range() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "[layout]\ncarrier_ghz = 3000.0\n",
            "layout.carrier_ghz",
            &["3000", "[0.5, 100] GHz", "TR 38.901"],
        ),
        (
            "[layout]\ncarrier_ghz = 0.1\n",
            "layout.carrier_ghz",
            &["[0.5, 100] GHz"],
        ),
        (
            "[macro_bs]\nheight_m = 1000.0\n",
            "macro_bs.height_m",
            &["[10, 50] m"],
        ),
        (
            "[candidates]\nz_m = [10.0, 301.0]\n",
            "candidates.z_m",
            &["item 2 = 301", "(1.5, 300] m"],
        ),
        (
            "[users]\nheight_m = 0.5\n",
            "users.height_m",
            &["[1.5, 22.5] m"],
        ),
        (
            "[layout]\nisd_m = 5000.0\n",
            "layout.isd_m",
            &["[200, 1980] m"],
        ),
        (
            "[macro_bs]\npower_dbm = 100.0\n",
            "macro_bs.power_dbm",
            &["[0, 60] dBm"],
        ),
        (
            "[uav]\ndowntilt_deg = 120.0\n",
            "uav.downtilt_deg",
            &["[-90, 90] deg"],
        ),
        (
            "[layout]\nnoise_figure_db = -3.0\n",
            "layout.noise_figure_db",
            &["[0, 30] dB"],
        ),
        (
            "[power_control]\nalpha = 1.5\n",
            "power_control.alpha",
            &["[0, 1]"],
        ),
        (
            "[link]\ntruncated_max_bps_hz = [0.0, 2.0]\n",
            "link.truncated_max_bps_hz",
            &["item 1 = 0", "(0, 10] bit/s/Hz"],
        ),
        (
            "[mc_area]\nradius_m = 2000.0\n",
            "mc_area.radius_m",
            &["(0, 2·layout.isd_m/√3 = 866.0254] m"],
        ),
        (
            "[users]\nmin_site_distance_m = 400.0\n",
            "users.min_site_distance_m",
            &["[0, layout.isd_m/2 = 375) m"],
        ),
        (
            "[propagation]\nsigma_nlos_db = -1.0\n",
            "propagation.sigma_nlos_db",
            &["[0, 20] dB"],
        ),
        (
            "[phases]\ncount = 0\n",
            "phases.count",
            &["integer [1, 1000]"],
        ),
        (
            "[layout]\nbandwidth_hz = inf\n",
            "layout.bandwidth_hz",
            &["inf is not a finite number", "[1.8e5, 2e9] Hz"],
        ),
        (
            "[reward]\ndrop = nan\n",
            "reward.drop",
            &["NaN is not a finite number", "[0, 1]"],
        ),
    ];
    for (toml, field, expected) in cases {
        scenario_refused(toml, field, expected);
    }
}

#[test]
fn lists_of_fixed_length_hold_exactly_that_many_values() {
    let ten = (0..10).map(|i| format!("{}.0", 30 * i)).collect::<Vec<_>>();
    scenario_refused(
        &format!("[layout]\nsector_azimuths_deg = [{}]\n", ten.join(", ")),
        "layout.sector_azimuths_deg",
        &["invalid length 10", "exactly 3 values"],
    );
    scenario_refused(
        "[link]\ntruncated_attenuation = [0.6, 0.4, 0.5]\n",
        "link.truncated_attenuation",
        &["invalid length 3", "exactly 2 values"],
    );
    scenario_refused(
        "[link]\ntruncated_sinr_min_db = [-10.0]\n",
        "link.truncated_sinr_min_db",
        &["invalid length 1", "exactly 2 values"],
    );
    scenario_refused(
        "[candidates]\nz_m = [20.0, 10.0]\n",
        "candidates.z_m",
        &["not above the one before", "ascending"],
    );
    scenario_refused(
        "[candidates.uav2]\ny_m = []\n",
        "candidates.uav2.y_m",
        &["empty list", "≥ 1 values"],
    );
}

#[test]
fn values_of_the_wrong_type_name_the_key_by_its_path() {
    scenario_refused(
        "[users]\ncount = \"many\"\n",
        "users.count",
        &["invalid type", "integer ≥ 1"],
    );
    scenario_refused(
        "teams = { count = -3 }\n",
        "teams.count",
        &["invalid value", "integer ≥ 0"],
    );
    scenario_refused(
        "[layout]\ncarrier_ghz = [3.5]\n",
        "layout.carrier_ghz",
        &["invalid type", "[0.5, 100] GHz"],
    );
    scenario_refused(
        "[candidates]\nz_m = [10.0, \"high\"]\n",
        "candidates.z_m[1]",
        &["invalid type", "(1.5, 300] m"],
    );
    scenario_refused(
        "[propagation]\nshadow_fading = 1\n",
        "propagation.shadow_fading",
        &["invalid type", "true or false"],
    );
    scenario_refused(
        "[link]\nrate = \"fast\"\n",
        "link.rate",
        &["unknown variant", "\"shannon\" or \"truncated\""],
    );
}

#[test]
fn rules_between_keys_are_refused_with_the_rule() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "[users]\nheight_m = 12.0\n",
            "candidates.z_m",
            &["10 m is not above", "users.height_m"],
        ),
        (
            "[candidates.uav3]\nx_m = [-428.0, 2000.0]\n",
            "candidates.uav3",
            &[
                "(2000, 171) m lies outside the layout",
                "inradius layout.isd_m/2",
            ],
        ),
        (
            // The paper grid is in metres: (85, -514) lies 202.6 m along the outward normal
            // at 240° from the site at 400·(cos 300°, sin 300°), beyond its inradius of 200 m.
            "[layout]\nisd_m = 400.0\n",
            "candidates.uav1",
            &["(85, -514) m lies outside the layout"],
        ),
        (
            "[teams]\ncount = 40\n",
            "teams.count",
            &["40 × 15 exceeds users.count = 500"],
        ),
        (
            "[teams]\nmember_radius_m = 400.0\n",
            "teams.member_radius_m",
            &["not below mc_area.radius_m = 350 m"],
        ),
        (
            "[tdd]\ndl1 = 0.5\n",
            "tdd",
            &[
                "sum to 1.125000",
                "tdd.dl1 + tdd.dl2 + tdd.ul1 + tdd.ul2 = 1",
            ],
        ),
        (
            "[propagation]\nshadow_fading = true\n",
            "propagation.shadow_fading",
            &["profile \"38901\""],
        ),
    ];
    for (toml, field, expected) in cases {
        scenario_refused(toml, field, expected);
    }
}

#[test]
fn agent_settings_that_cannot_train_are_refused() {
    scenario_refused(
        "[agents]\nvalidation_iterations = 0\n",
        "agents.validation_iterations",
        &["integer ≥ 1"],
    );
    scenario_refused(
        "[agents]\ngradient_steps = 0\n",
        "agents.gradient_steps",
        &["integer ≥ 1"],
    );
    scenario_refused(
        "[agents]\nreplay_capacity = 100\nbatch_size = 200\n",
        "agents.batch_size",
        &["200 is out of range", "[1, agents.replay_capacity = 100]"],
    );
}

#[test]
fn walks_that_would_never_end_are_refused_at_once() {
    // Unchecked, each would make the users of phase 1 a walk of some 10¹¹ waypoint legs or
    // more. Each number alone is out of range; in-range numbers whose walk is too long
    // break the rule.
    scenario_refused(
        "[teams]\nspeed_kmh = 1e12\n",
        "teams.speed_kmh",
        &["[0, 200] km/h"],
    );
    scenario_refused(
        "[phases]\ninterval_s = 1e15\n",
        "phases.interval_s",
        &["[0, 86400] s"],
    );
    scenario_refused(
        "[teams]\nspeed_kmh = 200.0\n[phases]\ninterval_s = 86400.0\ncount = 1000\n",
        "teams.speed_kmh",
        &["roaming radii", "at most 1000 roaming radii"],
    );
    scenario_refused(
        "[teams]\nmember_radius_m = 349.999999\n",
        "teams.speed_kmh",
        &["roaming radii"],
    );
}

#[test]
fn the_longest_walk_allowed_computes_its_last_phase() {
    // 1000 roaming radii of 300 m by phase 5, just inside the rule: the users of phase 5
    // are drawn (the export is the phase's users and cells, no table needed).
    let t = tempfile::tempdir().unwrap();
    let interval = 0.999 * 1000.0 * 300.0 / (3.0 / 3.6 * 5.0);
    std::fs::write(
        t.path().join("far.toml"),
        format!("[phases]\ninterval_s = {interval}\n"),
    )
    .unwrap();
    let out = run_within(
        &[
            "scenario",
            "export",
            "--scenario",
            "far.toml",
            "--phase",
            "5",
            "--dir",
            "x",
        ],
        t.path(),
        LIMIT,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let users = std::fs::read_to_string(t.path().join("x/users.csv")).unwrap();
    assert_eq!(users.lines().count(), 501);
}

#[test]
fn scenario_show_prints_each_range_for_the_scenario_at_hand() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("wide.toml"), "[layout]\nisd_m = 1000.0\n").unwrap();
    let out = run_within(
        &["scenario", "show", "--scenario", "wide.toml"],
        t.path(),
        LIMIT,
    );
    let shown = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success());
    // Derived ends are evaluated on this scenario: 2·1000/√3 and 1000/2.
    assert!(
        shown.contains("radius_m = 350.0  # (0, 2·layout.isd_m/√3 = 1154.7005] m"),
        "{shown}"
    );
    assert!(shown.contains("min_site_distance_m = 30.0  # [0, layout.isd_m/2 = 500) m"));
    assert!(shown.contains("carrier_ghz = 3.5  # [0.5, 100] GHz (TR 38.901 validity)"));
    // The shown text is a scenario file of the same model.
    std::fs::write(t.path().join("shown.toml"), &shown).unwrap();
    let check = |f: &str| {
        let o = run_within(&["scenario", "check", f], t.path(), LIMIT);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = String::from_utf8(o.stdout).unwrap();
        s.split("hash ").nth(1).unwrap().to_string()
    };
    assert_eq!(check("shown.toml"), check("wide.toml"));
}

/// A valid scenario whose table has nothing to optimise (a drop threshold no user reaches:
/// every MC user dropped, every placement the same reward) still computes; `table` and
/// `train` say why on stderr, the JSON records it, and so do `reproduce`'s output,
/// summary.json and report.md.
#[test]
fn a_degenerate_table_computes_with_a_warning() {
    let t = tempfile::tempdir().unwrap();
    let toml = "[link]\ndrop_threshold_db = 30.0\n[phases]\ncount = 1\n\
        [candidates]\nz_m = [10.0]\n\
        uav1 = { x_m = [257.0, 428.0], y_m = [-342.0] }\n\
        uav2 = { x_m = [-428.0, -257.0], y_m = [-342.0] }\n\
        uav3 = { x_m = [85.0], y_m = [171.0, 342.0] }\n\
        [agents]\ntrain_iterations = 20\nvalidation_iterations = 10\nreplay_capacity = 100\n";
    std::fs::write(t.path().join("flat.toml"), toml).unwrap();
    let table = run_within(
        &[
            "table",
            "--scenario",
            "flat.toml",
            "--backend",
            "cpu",
            "--out",
            "tables",
        ],
        t.path(),
        LIMIT,
    );
    let err = String::from_utf8_lossy(&table.stderr);
    assert_eq!(table.status.code(), Some(0), "{err}");
    for reason in ["same reward R", "dropped in DL", "dropped in UL"] {
        assert!(
            err.contains("warning: phase 0 table is degenerate: every") && err.contains(reason),
            "{err}"
        );
    }
    let json = std::fs::read_to_string(t.path().join("tables/phase0.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let recorded = v["degenerate"].as_array().expect("a degenerate list");
    assert!(recorded.len() >= 3, "{recorded:?}");
    let train = run_within(
        &[
            "train",
            "--scenario",
            "flat.toml",
            "--tables",
            "tables",
            "--method",
            "hill-climb",
            "--seeds",
            "1",
            "--out",
            "runs",
        ],
        t.path(),
        LIMIT,
    );
    let err = String::from_utf8_lossy(&train.stderr);
    assert_eq!(train.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: phase 0 table is degenerate"),
        "{err}"
    );
    let rep = run_within(
        &[
            "reproduce",
            "--scenario",
            "flat.toml",
            "--seeds",
            "2",
            "--backend",
            "cpu",
            "--out",
            "rep",
        ],
        t.path(),
        LIMIT,
    );
    let out = String::from_utf8_lossy(&rep.stdout);
    assert_eq!(
        rep.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&rep.stderr)
    );
    assert!(
        out.contains("warning: phase 0 table is degenerate: every"),
        "{out}"
    );
    let summary = std::fs::read_to_string(t.path().join("rep/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert!(
        v["degenerate"].as_array().is_some_and(|d| d.len() >= 3),
        "{summary}"
    );
    let report = std::fs::read_to_string(t.path().join("rep/report.md")).unwrap();
    assert!(report.contains("- warning: phase 0 table is degenerate"));
}
