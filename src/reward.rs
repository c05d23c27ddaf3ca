//! Min-max normalisation over a phase's table and the rewards of eq. 9 and eq. 10
//! (SPEC.md 8).

use serde::{Deserialize, Serialize};

use crate::kpi::{Kpis, PlacementKpis};
use crate::layout::REGIONS;
use crate::scenario::RewardWeights;

/// Per-column minimum and maximum over every placement of a table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub min: Kpis,
    pub max: Kpis,
}

/// The normalisation bounds of a table: MC columns and each region's columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalisation {
    pub mc: Bounds,
    pub region: [Bounds; REGIONS],
}

impl Bounds {
    /// Bounds of a KPI column set over `rows`.
    pub fn over<'a>(rows: impl Iterator<Item = &'a Kpis>) -> Self {
        let mut min = [f64::INFINITY; 6];
        let mut max = [f64::NEG_INFINITY; 6];
        for k in rows {
            for (i, v) in k.to_array().into_iter().enumerate() {
                min[i] = min[i].min(v);
                max[i] = max[i].max(v);
            }
        }
        Bounds {
            min: Kpis::from_array(min),
            max: Kpis::from_array(max),
        }
    }

    /// `k` min-max normalised; a constant column normalises to 0.
    pub fn normalise(&self, k: &Kpis) -> Kpis {
        let (lo, hi, v) = (self.min.to_array(), self.max.to_array(), k.to_array());
        Kpis::from_array(std::array::from_fn(|i| {
            let span = hi[i] - lo[i];
            if span > 0.0 {
                (v[i] - lo[i]) / span
            } else {
                0.0
            }
        }))
    }
}

impl Normalisation {
    /// The bounds of a whole table.
    pub fn over(rows: &[PlacementKpis]) -> Self {
        Normalisation {
            mc: Bounds::over(rows.iter().map(|r| &r.mc)),
            region: std::array::from_fn(|m| Bounds::over(rows.iter().map(|r| &r.region[m]))),
        }
    }
}

/// Eq. 9 on already normalised KPIs.
pub fn weighted(n: &Kpis, w: &RewardWeights) -> f64 {
    w.drop * ((1.0 - n.drop_dl) + (1.0 - n.drop_ul)) / 2.0
        + w.p5 * (n.ul_p5 + n.dl_p5) / 2.0
        + w.p50 * (n.ul_p50 + n.dl_p50) / 2.0
}

/// Global reward R and local metrics M1..M3 of one placement.
pub fn rewards(
    k: &PlacementKpis,
    norm: &Normalisation,
    w: &RewardWeights,
) -> (f64, [f64; REGIONS]) {
    let r = weighted(&norm.mc.normalise(&k.mc), w);
    let m = std::array::from_fn(|i| weighted(&norm.region[i].normalise(&k.region[i]), w));
    (r, m)
}

/// Eq. 10: the mean of an agent's own local metric and its registered neighbours'.
pub fn agent_reward(local: &[f64; REGIONS], agent: usize, neighbours: &[usize]) -> f64 {
    let sum: f64 = local[agent] + neighbours.iter().map(|c| local[*c]).sum::<f64>();
    sum / (neighbours.len() + 1) as f64
}
