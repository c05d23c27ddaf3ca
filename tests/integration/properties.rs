//! Property tests: no NaN or inf in any table cell for random scenarios, degenerate ones
//! included; same seed → same users.

use proptest::prelude::*;
use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::oracle::build_phase;
use skyhaul::table::{PhaseTable, TableRow};
use skyhaul::Scenario;

fn row_values(r: &TableRow) -> Vec<f64> {
    let k = &r.kpi;
    let mut v: Vec<f64> = k.mc.to_array().to_vec();
    for reg in &k.region {
        v.extend(reg.to_array());
    }
    v.extend(k.bh_dl);
    v.extend(k.bh_ul);
    v.extend([k.mean_dl_all, k.mean_ul_all, r.reward]);
    v.extend(r.m);
    v
}

fn assert_finite(t: &PhaseTable) {
    for r in &t.rows {
        for (i, x) in row_values(r).iter().enumerate() {
            assert!(x.is_finite(), "row {} value {i} = {x}", r.index);
            assert!(*x >= 0.0, "row {} value {i} = {x} is negative", r.index);
        }
        for d in [r.kpi.mc.drop_dl, r.kpi.mc.drop_ul] {
            assert!((0.0..=1.0).contains(&d));
        }
    }
    for x in t
        .meta
        .reference
        .six_macro
        .mc
        .to_array()
        .iter()
        .chain(&t.meta.reference.seven_macro.mc.to_array())
    {
        assert!(x.is_finite());
    }
}

fn axis(values: Vec<i32>) -> String {
    let mut v = values;
    v.sort_unstable();
    v.dedup();
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x}.0"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

prop_compose! {
    fn scenario_toml()(
        seed in 0u64..1000,
        users in 3usize..60,
        teams in 0usize..3,
        team_size in 1usize..4,
        macro_h in 25.0f64..40.0,
        macro_p in 30.0f64..50.0,
        uav_p in 20.0f64..45.0,
        z in proptest::collection::vec(3i32..22, 1..3),
        x1 in proptest::collection::vec(0i32..700, 1..3),
        y1 in proptest::collection::vec(-600i32..0, 1..3),
        x2 in proptest::collection::vec(-700i32..0, 1..3),
        y3 in proptest::collection::vec(1i32..600, 1..3),
        mc_radius in 20.0f64..400.0,
        profile in prop_oneof![Just("paper"), Just("38901")],
        truncated in any::<bool>(),
    ) -> String {
        let users = users.max(teams * team_size);
        let shadow = profile == "38901";
        format!(r#"
seed = {seed}
[users]
count = {users}
[teams]
count = {teams}
size = {team_size}
member_radius_m = {member}
[macro_bs]
height_m = {macro_h}
power_dbm = {macro_p}
[uav]
power_dbm = {uav_p}
[mc_area]
radius_m = {mc_radius}
[phases]
count = 1
[propagation]
profile = "{profile}"
shadow_fading = {shadow}
[link]
rate = "{rate}"
[candidates]
z_m = {z}
min_site_separation_m = 0.0
uav1 = {{ x_m = {x1}, y_m = {y1} }}
uav2 = {{ x_m = {x2}, y_m = {y1} }}
uav3 = {{ x_m = {x1}, y_m = {y3} }}
"#, member = (mc_radius / 4.0).min(50.0), z = axis(z), x1 = axis(x1), y1 = axis(y1), x2 = axis(x2), y3 = axis(y3),
            rate = if truncated { "truncated" } else { "shannon" })
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn every_table_cell_is_finite_for_random_scenarios(toml in scenario_toml()) {
        let s = Scenario::from_toml(&toml).expect("generated scenario is valid");
        let t = build_phase(&s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
        assert_finite(&t);
    }
}

#[test]
fn degenerate_scenarios_stay_finite() {
    // A tiny MC disc holds no MC user at all (every KPI column constant), and with 3 users
    // most cells have none.
    for toml in [
        "[users]\ncount = 3\n[teams]\ncount = 0\n[mc_area]\nradius_m = 1.0\n[phases]\ncount = 1\n",
        "[users]\ncount = 40\n[teams]\ncount = 2\nsize = 20\n[phases]\ncount = 1\n[candidates]\nz_m = [20.0]\nuav1 = { x_m = [600.0], y_m = [-514.0] }\nuav2 = { x_m = [-600.0], y_m = [-514.0] }\nuav3 = { x_m = [-85.0], y_m = [514.0] }\n",
    ] {
        let s = Scenario::from_toml(toml).unwrap();
        let t = build_phase(&s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
        assert_finite(&t);
    }
}

#[test]
fn same_seed_same_users_other_seed_other_users() {
    let a = Scenario::paper();
    let mut b = a.clone();
    b.seed += 1;
    let ua = skyhaul::mobility::phase_users(&a, 2);
    assert_eq!(ua, skyhaul::mobility::phase_users(&a, 2));
    let ub = skyhaul::mobility::phase_users(&b, 2);
    assert_ne!(ua[0].pos, ub[0].pos);
    assert_eq!(ua.len(), 500);
    assert_eq!(ua.iter().filter(|u| u.team.is_some()).count(), 60);
}
