//! Whether a phase's table has anything to optimise (SPEC.md 8). A valid scenario can still
//! make a degenerate table: every placement with the same reward (no MC user, or none the
//! UAVs can change), or every MC user dropped whatever the UAVs do. Such a table still
//! computes; `table`, `train` and `reproduce` warn and the table's JSON records why.
//!
//! Decided from the normalisation bounds alone (per-column minimum and maximum over the
//! table), so a table streamed row by row can be judged without holding its rows.

use std::fmt;

use serde::{Serialize, Serializer};

use crate::kpi::Kpis;
use crate::layout::UAVS;
use crate::reward::{Bounds, Normalisation};
use crate::scenario::RewardWeights;

/// One reason a table has little or nothing to optimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Degeneracy {
    /// Every placement has the same global reward R: every MC KPI column with a non-zero
    /// weight in eq. 9 is constant over the table.
    AllTie,
    /// Every MC user is dropped in DL in every placement.
    AllDroppedDl,
    /// Every MC user is dropped in UL in every placement.
    AllDroppedUl,
    /// Region R(r + 1)'s local metric M is the same for every placement, so that agent
    /// learns nothing from its own reward.
    RegionTie(usize),
}

impl fmt::Display for Degeneracy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Degeneracy::AllTie => write!(
                f,
                "every placement has the same reward R (no MC user, or none the UAVs can \
                 change): Opt is the first placement and there is nothing to learn"
            ),
            Degeneracy::AllDroppedDl => {
                write!(f, "every MC user is dropped in DL in every placement")
            }
            Degeneracy::AllDroppedUl => {
                write!(f, "every MC user is dropped in UL in every placement")
            }
            Degeneracy::RegionTie(r) => write!(
                f,
                "region R{n}: every placement has the same local metric M{n} (no MC user \
                 there, or none the UAVs can change)",
                n = r + 1
            ),
        }
    }
}

/// Recorded as its sentence, so that a JSON reader needs no list of codes.
impl Serialize for Degeneracy {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Whether eq. 9 with weights `w` is the same for every row of columns bounded by `b`: a
/// constant column normalises to 0 (`Bounds::normalise`), so R is constant when every
/// column of non-zero weight is. (Varying columns whose changes cancel exactly are not
/// detected.)
fn ties(b: &Bounds, w: &RewardWeights) -> bool {
    let (lo, hi) = (b.min.to_array(), b.max.to_array());
    let weight = |name: &str| match name {
        "drop_dl" | "drop_ul" => w.drop,
        "dl_p5" | "ul_p5" => w.p5,
        _ => w.p50,
    };
    Kpis::NAMES
        .iter()
        .enumerate()
        .all(|(i, name)| weight(name) == 0.0 || hi[i] <= lo[i])
}

/// Every reason the table of bounds `norm` and weights `w` is degenerate; empty when it is
/// not. Call it where a table's normalisation is final (`oracle::build_phase`) and on every
/// table `train` reads.
pub fn degeneracy(norm: &Normalisation, w: &RewardWeights) -> Vec<Degeneracy> {
    let mut out = Vec::new();
    if ties(&norm.mc, w) {
        out.push(Degeneracy::AllTie);
    }
    if norm.mc.min.drop_dl >= 1.0 {
        out.push(Degeneracy::AllDroppedDl);
    }
    if norm.mc.min.drop_ul >= 1.0 {
        out.push(Degeneracy::AllDroppedUl);
    }
    for r in 0..UAVS {
        if ties(&norm.region[r], w) {
            out.push(Degeneracy::RegionTie(r));
        }
    }
    out
}

/// The warning lines for a table: "phase P table is degenerate: <reason>" per reason its
/// JSON records.
pub fn warnings(meta: &crate::table::TableMeta) -> Vec<String> {
    meta.degenerate
        .iter()
        .map(|d| format!("phase {} table is degenerate: {d}", meta.phase))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::cpu::CpuEvaluator;
    use crate::oracle::build_phase;
    use crate::scenario::Scenario;
    use crate::table::PhaseTable;

    fn table(toml: &str) -> (Scenario, PhaseTable) {
        let s = Scenario::from_toml(toml).unwrap();
        let t = build_phase(&s, 0, &CpuEvaluator, false, &|_| {}).unwrap();
        (s, t)
    }

    /// The definitions on the rows themselves: R the same everywhere, every MC user dropped
    /// in DL everywhere, M_r the same everywhere.
    fn by_rows(t: &PhaseTable) -> (bool, bool, [bool; UAVS]) {
        let same = |f: &dyn Fn(&crate::table::TableRow) -> f64| {
            t.rows.iter().all(|r| f(r) == f(&t.rows[0]))
        };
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
}
