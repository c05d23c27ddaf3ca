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
use crate::layout::REGIONS;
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
/// not. Decided afresh from a table's bounds wherever one is made or read (the bounds are
/// checked against the rows on read; the JSON's list is for other readers).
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
    for r in 0..REGIONS {
        if ties(&norm.region[r], w) {
            out.push(Degeneracy::RegionTie(r));
        }
    }
    out
}

/// `degeneracy` as the sentences a table's JSON records.
pub fn notes(norm: &Normalisation, w: &RewardWeights) -> Vec<String> {
    degeneracy(norm, w).iter().map(|d| d.to_string()).collect()
}

/// The warning lines for phase `phase`'s table of bounds `norm`, made with weights `w`:
/// "phase P table is degenerate: <reason>" per reason.
pub fn warnings(phase: usize, norm: &Normalisation, w: &RewardWeights) -> Vec<String> {
    notes(norm, w)
        .iter()
        .map(|d| format!("phase {phase} table is degenerate: {d}"))
        .collect()
}
