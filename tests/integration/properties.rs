//! Property tests: no NaN or inf in any table cell for random scenarios, degenerate ones
//! included; same seed → same users; every key of a scenario pushed out of its range (or
//! given a list of the wrong length, or a value of the wrong type) is an error naming that
//! key, never a panic, and no text at all makes the parser panic.

use proptest::prelude::*;
use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::oracle::build_phase;
use skyhaul::scenario::all_keys;
use skyhaul::scenario::keys::{Bound, Key, Kind, Range};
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

/// A TOML number: Rust's shortest round-trip form is TOML's float syntax, but for the
/// non-finite ones.
fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{x:?}")
    }
}

/// The number of an end on the `paper` scenario (the other keys keep their paper values).
fn end(b: &Bound) -> f64 {
    let paper = toml::Value::try_from(Scenario::paper()).unwrap();
    b.end.value(&paper).unwrap()
}

/// A number outside `r`, `pick` choosing the side (the other one when `r` has no end
/// there) and `step` (> 0) how far; None when `r` has no end at all. An open end is itself
/// outside for half the picks; integers step by whole numbers.
fn outside(r: &Range, pick: u8, step: f64, integer: bool) -> Option<f64> {
    let sides = [
        r.lo.map(|b| (end(&b), b.closed, true)),
        r.hi.map(|b| (end(&b), b.closed, false)),
    ];
    let side = usize::from(pick % 2);
    let (v, closed, below) = sides[side].or(sides[1 - side])?;
    let d = if integer {
        1.0 + step.floor()
    } else if !closed && pick % 4 < 2 {
        0.0
    } else {
        step * v.abs().max(1.0)
    };
    Some(if below { v - d } else { v + d })
}

/// An invalid value for key `k`: out of its range, a list of the wrong length or order, or
/// a value of the wrong type; `how` picks which, `step` how far out.
fn invalid_value(k: &Key, how: u8, step: f64) -> String {
    let wrong_type = ["\"text\"", "true", "[1.0, 2.0]", "{ a = 1 }", "1979-05-27"];
    let typed = |x: f64, int: bool| {
        if int {
            format!("{}", x as i64)
        } else {
            toml_float(x)
        }
    };
    let number = |r: &Range, int: bool| -> String {
        match how % 8 {
            6 => wrong_type[(step as usize) % wrong_type.len()].to_string(),
            7 if !int => ["nan", "inf", "-inf"][(step as usize) % 3].to_string(),
            7 => "1.5".to_string(),
            _ => outside(r, how, step, int)
                .map(|x| typed(x, int))
                .unwrap_or_else(|| wrong_type[0].to_string()),
        }
    };
    match k.kind {
        Kind::Real(r) => number(&r, false),
        Kind::Int(r) => number(&r, true),
        Kind::Fixed(n, r) => {
            let inside = inside_value(&r);
            match how % 4 {
                0 => {
                    // Any length but n.
                    let len = (n + 1 + step as usize) % (2 * n + 4);
                    let len = if len == n { n + 1 } else { len };
                    format!("[{}]", vec![toml_float(inside); len].join(", "))
                }
                1 => {
                    let mut v = vec![toml_float(inside); n];
                    v[(step as usize) % n] = number(&r, false);
                    format!("[{}]", v.join(", "))
                }
                _ => wrong_type[(step as usize) % 2].to_string(),
            }
        }
        Kind::Ascending(r) | Kind::Ints(r) => {
            let int = matches!(k.kind, Kind::Ints(_));
            let inside = typed(inside_value(&r), int);
            match how % 4 {
                0 => "[]".to_string(),
                1 if !int => format!("[{inside}, {inside}]"),
                1 | 2 if outside(&r, how, step, int).is_some() => {
                    format!("[{inside}, {}]", number(&r, int))
                }
                _ => wrong_type[(step as usize) % 2].to_string(),
            }
        }
        Kind::Points(r) => {
            let inside = toml_float(inside_value(&r));
            match how % 4 {
                0 => "[]".to_string(),
                1 => format!("[[{inside}, {inside}], [{inside}, {inside}]]"),
                2 => format!("[[{inside}, {inside}, {inside}]]"),
                _ => wrong_type[(step as usize) % 2].to_string(),
            }
        }
        Kind::Bool => ["1", "\"yes\"", "[true]"][(step as usize) % 3].to_string(),
        Kind::Choice(_) => ["\"other\"", "3", "[\"paper\"]"][(step as usize) % 3].to_string(),
        Kind::Text => ["3", "true", "[\"a\"]"][(step as usize) % 3].to_string(),
    }
}

/// A value inside `r` (its paper-side middle, or next to its one end).
fn inside_value(r: &Range) -> f64 {
    match (r.lo.map(|b| end(&b)), r.hi.map(|b| end(&b))) {
        (Some(a), Some(b)) => (a + b) / 2.0,
        (Some(a), None) => a + 1.0,
        (None, Some(b)) => b - 1.0,
        (None, None) => 0.0,
    }
}

/// The path a file writes for key `path`: the grid keys of every UAV (`candidates.uavN.*`)
/// as UAV2's.
fn concrete(path: &str) -> String {
    path.replace("candidates.uavN.", "candidates.uav2.")
}

/// `value` under `path` as a TOML document: `[section]` then `key = value`.
fn document(path: &str, value: &str) -> String {
    match path.rsplit_once('.') {
        Some((table, key)) => format!("[{table}]\n{key} = {value}\n"),
        None => format!("{path} = {value}\n"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]
    #[test]
    fn every_key_out_of_its_range_is_an_error_naming_it(
        key in 0..all_keys().len(),
        how in any::<u8>(),
        step in prop_oneof![1e-9f64..1e-3, 1e-3f64..10.0, 10.0f64..1e12],
    ) {
        let k = all_keys()[key];
        let path = concrete(k.path);
        let toml = document(&path, &invalid_value(&k, how, step));
        match Scenario::from_toml(&toml) {
            Ok(_) => panic!("accepted: {toml}"),
            Err(e) => {
                let e = e.to_string();
                prop_assert!(e.contains(&path), "{toml}: error does not name {path}: {e}");
            }
        }
    }

    #[test]
    fn no_text_makes_the_parser_panic(text in "\\PC{0,200}") {
        let _ = Scenario::from_toml(&text);
    }

    #[test]
    fn no_edit_of_the_shown_paper_makes_the_parser_panic(
        at in 0usize..10_000,
        cut in 0usize..40,
        insert in "[=\\[\\]\"#.,0-9a-z_ \n-]{0,8}",
    ) {
        let shown = Scenario::paper().to_toml();
        let at = at % shown.len();
        let end = (at + cut).min(shown.len());
        if shown.is_char_boundary(at) && shown.is_char_boundary(end) {
            let text = format!("{}{insert}{}", &shown[..at], &shown[end..]);
            let _ = Scenario::from_toml(&text);
        }
    }
}

#[test]
fn every_key_has_an_invalid_value_the_generator_can_make() {
    // The property above covers every key only if every key has values to refuse: each
    // kind of key, pushed out in each way, is refused here once.
    for k in all_keys() {
        let path = concrete(k.path);
        for how in 0..8u8 {
            let toml = document(&path, &invalid_value(&k, how, 2.5));
            let e = Scenario::from_toml(&toml).expect_err(&toml).to_string();
            assert!(e.contains(&path), "{toml}: {e}");
        }
    }
}
