//! KPIs of one placement (SPEC.md 8): drop rates and throughput percentiles over MC users,
//! the same per MC region, backhaul rates per UAV and all-user means.

use serde::{Deserialize, Serialize};

use crate::layout::UAVS;

/// The six reward KPIs over one user group (SPEC.md 8). Drop rates in [0, 1]; throughputs
/// [Mbps] over served users (0 if nobody is served).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Kpis {
    pub drop_dl: f64,
    pub drop_ul: f64,
    pub dl_p5: f64,
    pub ul_p5: f64,
    pub dl_p50: f64,
    pub ul_p50: f64,
}

impl Kpis {
    /// Column names, in table order.
    pub const NAMES: [&'static str; 6] =
        ["drop_dl", "drop_ul", "dl_p5", "ul_p5", "dl_p50", "ul_p50"];

    /// Values in `NAMES` order.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.drop_dl,
            self.drop_ul,
            self.dl_p5,
            self.ul_p5,
            self.dl_p50,
            self.ul_p50,
        ]
    }

    /// From values in `NAMES` order.
    pub fn from_array(a: [f64; 6]) -> Self {
        Kpis {
            drop_dl: a[0],
            drop_ul: a[1],
            dl_p5: a[2],
            ul_p5: a[3],
            dl_p50: a[4],
            ul_p50: a[5],
        }
    }
}

/// Everything the table holds for one placement, before the reward (SPEC.md 8).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlacementKpis {
    /// Over all MC users.
    pub mc: Kpis,
    /// Over the MC users of R1, R2, R3.
    pub region: [Kpis; UAVS],
    /// DL / UL backhaul rate of each UAV [Mbps] (0 for a UAV with no attached user).
    pub bh_dl: [f64; UAVS],
    pub bh_ul: [f64; UAVS],
    /// Donor macro cell id of each UAV (site·3 + sector).
    pub donor: [u32; UAVS],
    /// Mean DL / UL throughput over all users, dropped users counting 0 [Mbps].
    pub mean_dl_all: f64,
    pub mean_ul_all: f64,
}

/// Percentile `p` [%] of ascending `sorted` with linear interpolation between ranks, like
/// numpy's default; 0 for an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let pos = p / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let frac = pos - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// Accumulates per-user results of one placement into `Kpis`, for one group of users.
#[derive(Debug, Default, Clone)]
pub struct KpiAccumulator {
    users: usize,
    dropped_dl: usize,
    dropped_ul: usize,
    served_dl: Vec<f64>,
    served_ul: Vec<f64>,
}

impl KpiAccumulator {
    /// Forgets everything, keeping the buffers.
    pub fn clear(&mut self) {
        self.users = 0;
        self.dropped_dl = 0;
        self.dropped_ul = 0;
        self.served_dl.clear();
        self.served_ul.clear();
    }

    /// Adds one user: its DL and UL throughput [Mbps], or None when dropped.
    pub fn push(&mut self, dl: Option<f64>, ul: Option<f64>) {
        self.users += 1;
        match dl {
            Some(r) => self.served_dl.push(r),
            None => self.dropped_dl += 1,
        }
        match ul {
            Some(r) => self.served_ul.push(r),
            None => self.dropped_ul += 1,
        }
    }

    /// The KPIs of the users pushed so far (drop rates 0 for an empty group).
    pub fn finish(&mut self) -> Kpis {
        let n = self.users.max(1) as f64;
        self.served_dl.sort_unstable_by(f64::total_cmp);
        self.served_ul.sort_unstable_by(f64::total_cmp);
        Kpis {
            drop_dl: self.dropped_dl as f64 / n,
            drop_ul: self.dropped_ul as f64 / n,
            dl_p5: percentile(&self.served_dl, 5.0),
            ul_p5: percentile(&self.served_ul, 5.0),
            dl_p50: percentile(&self.served_dl, 50.0),
            ul_p50: percentile(&self.served_ul, 50.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy_linear() {
        // numpy.percentile([1, 2, 3, 4], 5) = 1 + 0.05·3·(2-1) = 1.15; median = 2.5.
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((percentile(&a, 5.0) - 1.15).abs() < 1e-12);
        assert!((percentile(&a, 50.0) - 2.5).abs() < 1e-12);
        assert_eq!(percentile(&[7.0], 5.0), 7.0);
        assert_eq!(percentile(&[], 50.0), 0.0);
    }

    #[test]
    fn accumulator_counts_drops_and_ignores_them_in_percentiles() {
        let mut acc = KpiAccumulator::default();
        acc.push(Some(10.0), None);
        acc.push(None, Some(4.0));
        acc.push(Some(20.0), Some(8.0));
        acc.push(Some(30.0), Some(6.0));
        let k = acc.finish();
        assert_eq!(k.drop_dl, 0.25);
        assert_eq!(k.drop_ul, 0.25);
        assert!((k.dl_p50 - 20.0).abs() < 1e-12);
        assert!((k.ul_p5 - (4.0 + 0.1 * 2.0)).abs() < 1e-12);
    }
}
