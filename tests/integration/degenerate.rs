//! Degeneracy (src/degenerate.rs) against its definitions evaluated on the rows of real
//! tables: no MC user, a drop threshold no one reaches, the paper's users on a small grid.
use skyhaul::backend::cpu::CpuEvaluator;
use skyhaul::degenerate::{degeneracy, Degeneracy};
use skyhaul::layout::REGIONS;
use skyhaul::oracle::build_phase;
use skyhaul::scenario::RewardWeights;
use skyhaul::scenario::Scenario;
use skyhaul::table::PhaseTable;

fn table(toml: &str) -> (Scenario, PhaseTable) {
    let s = Scenario::from_toml(toml).unwrap();
    let t = build_phase(&s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
    (s, t)
}

/// The definitions on the rows themselves: R the same everywhere, every MC user dropped
/// in DL everywhere, M_r the same everywhere.
fn by_rows(t: &PhaseTable) -> (bool, bool, [bool; REGIONS]) {
    let same =
        |f: &dyn Fn(&skyhaul::table::TableRow) -> f64| t.rows.iter().all(|r| f(r) == f(&t.rows[0]));
    (
        same(&|r| r.reward),
        t.rows.iter().all(|r| r.kpi.mc.drop_dl == 1.0),
        std::array::from_fn(|m| same(&|r| r.m[m])),
    )
}

const GRID: &str = "[candidates]\nuav1 = { x_m = [257.0, 428.0], y_m = [-342.0] }\n\
    uav2 = { x_m = [-428.0, -257.0], y_m = [-342.0] }\nuav3 = { x_m = [85.0], y_m = [171.0, 342.0] }\n";

#[test]
fn a_table_without_mc_users_ties_everywhere() {
    let (s, t) = table(&format!(
        "[users]\ncount = 40\n[teams]\ncount = 0\n[mc_area]\nradius_m = 1.0\n{GRID}"
    ));
    let d = degeneracy(&t.meta.normalisation, &s.reward);
    let (tie, dropped, regions) = by_rows(&t);
    assert!(tie && !dropped && regions.iter().all(|r| *r));
    assert_eq!(
        d,
        vec![
            Degeneracy::AllTie,
            Degeneracy::RegionTie(0),
            Degeneracy::RegionTie(1),
            Degeneracy::RegionTie(2)
        ]
    );
    assert!(d[0].to_string().contains("same reward R"));
}

#[test]
fn a_drop_threshold_no_one_reaches_drops_every_mc_user() {
    let (s, t) = table(&format!("[link]\ndrop_threshold_db = 30.0\n{GRID}"));
    let (tie, dropped, _) = by_rows(&t);
    assert!(tie && dropped);
    let d = degeneracy(&t.meta.normalisation, &s.reward);
    assert!(d.contains(&Degeneracy::AllTie), "{d:?}");
    assert!(d.contains(&Degeneracy::AllDroppedDl), "{d:?}");
    assert!(d.contains(&Degeneracy::AllDroppedUl), "{d:?}");
}

#[test]
fn the_paper_users_on_a_small_grid_are_not_degenerate() {
    let (s, t) = table(GRID);
    let (tie, dropped, regions) = by_rows(&t);
    assert!(!tie && !dropped && regions.iter().all(|r| !r));
    assert!(degeneracy(&t.meta.normalisation, &s.reward).is_empty());
    // Zero weight on the only varying columns makes R tie.
    let w = RewardWeights {
        drop: 0.0,
        p5: 0.0,
        p50: 1.0,
    };
    let mut n = t.meta.normalisation.clone();
    n.mc.max.dl_p50 = n.mc.min.dl_p50;
    n.mc.max.ul_p50 = n.mc.min.ul_p50;
    assert_eq!(degeneracy(&n, &w)[0], Degeneracy::AllTie);
    assert!(!degeneracy(&n, &s.reward).contains(&Degeneracy::AllTie));
}
