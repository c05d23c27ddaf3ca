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
    let (lo, frac) = rank(sorted.len(), p);
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// Position of percentile `p` [%] among n ascending values: (rank below, fraction to the
/// next rank), the arithmetic of `percentile`.
fn rank(n: usize, p: f64) -> (usize, f64) {
    let pos = p / 100.0 * (n - 1) as f64;
    let lo = pos.floor();
    (lo as usize, pos - lo)
}

/// The 5th and 50th percentiles of `v` (values ≥ 0) as `percentile` gives them for `v`
/// sorted. Reorders `v`.
pub fn p5_p50(v: &mut [f64]) -> (f64, f64) {
    let mut keys: Vec<u64> = v.iter().map(|&x| key(x)).collect();
    p5_p50_keys(&mut keys)
}

/// The sort key of a rate ≥ 0: for non-negative floats the bit patterns order like the
/// values, and integer compares are cheaper than `f64::total_cmp` (+ 0.0 turns -0 into 0).
#[inline(always)]
fn key(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

/// `p5_p50` of rates given as `key`s, without sorting: two selections and two minimum
/// scans, O(n) instead of O(n log n).
fn p5_p50_keys(v: &mut [u64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let next_min = |rest: &[u64], at: u64| rest.iter().copied().fold(at, u64::min);
    let (lo50, f50) = rank(n, 50.0);
    let (lo5, f5) = rank(n, 5.0);
    // After selecting rank lo50, everything before it is ≤ and everything after it ≥.
    let (below, &mut a50, above) = v.select_nth_unstable(lo50);
    let b50 = if above.is_empty() {
        a50
    } else {
        next_min(above, u64::MAX)
    };
    let (a5, b5) = if lo5 == lo50 {
        (a50, b50)
    } else {
        let (_, &mut a5, between) = below.select_nth_unstable(lo5);
        (a5, next_min(between, a50))
    };
    let lerp = |a: u64, b: u64, f: f64| {
        let (a, b) = (f64::from_bits(a), f64::from_bits(b));
        a + f * (b - a)
    };
    (lerp(a5, b5, f5), lerp(a50, b50, f50))
}

/// Rate of a dropped user in the per-user rate rows [Mbps]; rates themselves are ≥ 0.
pub const DROPPED: f64 = -1.0;

/// The MC users grouped by region (SPEC.md 8): R1's, then R2's, then R3's, ascending
/// within each, so that the KPIs read only them and never test a region.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct McGroups {
    pub users: Vec<u32>,
    /// Region r + 1 is `users[start[r]..start[r + 1]]`.
    pub start: [usize; 1 + UAVS],
}

impl McGroups {
    /// From each user's MC region (0 = not MC).
    pub fn new(region: &[u32]) -> Self {
        let mut g = McGroups::default();
        for r in 1..=UAVS as u32 {
            g.users
                .extend((0..region.len() as u32).filter(|&u| region[u as usize] == r));
            g.start[r as usize] = g.users.len();
        }
        g
    }
}

/// Reusable buffers of `mc_kpis`.
#[derive(Debug, Default, Clone)]
pub struct KpiBuffers {
    /// The served rates of one direction as sort keys, region after region.
    served: Vec<u64>,
}

/// The six KPIs of every MC user, then of R1..R3 (SPEC.md 8), from every user's DL and UL
/// rate [Mbps] (`DROPPED` when dropped).
#[inline(always)]
pub fn mc_kpis(mc: &McGroups, dl: &[f64], ul: &[f64], b: &mut KpiBuffers) -> [Kpis; 1 + UAVS] {
    let mut out = [[0.0; 6]; 1 + UAVS];
    for (dir, rates) in [dl, ul].into_iter().enumerate() {
        for (r, [drop, p5, p50]) in group_kpis(mc, rates, b).into_iter().enumerate() {
            out[r][dir] = drop;
            out[r][2 + dir] = p5;
            out[r][4 + dir] = p50;
        }
    }
    out.map(Kpis::from_array)
}

/// (drop rate, p5, p50) of one direction for all MC users and each region.
#[inline(always)]
fn group_kpis(mc: &McGroups, rates: &[f64], b: &mut KpiBuffers) -> [[f64; 3]; 1 + UAVS] {
    b.served.resize(mc.users.len(), 0);
    // Every rate is written to the next slot; only served ones advance it.
    let mut len = 0;
    let mut end = [0usize; 1 + UAVS];
    for r in 0..UAVS {
        for &u in &mc.users[mc.start[r]..mc.start[r + 1]] {
            let x = rates[u as usize];
            b.served[len.min(mc.users.len() - 1)] = key(x);
            len += (x >= 0.0) as usize;
        }
        end[r + 1] = len;
    }
    let users = |r: usize| mc.start[r + 1] - mc.start[r];
    let kpis = |served: &mut [u64], users: usize| {
        let (p5, p50) = p5_p50_keys(served);
        [(users - served.len()) as f64 / users.max(1) as f64, p5, p50]
    };
    // Regions first: selecting inside a region's segment keeps the union's values.
    let mut out = [[0.0; 3]; 1 + UAVS];
    for r in 0..UAVS {
        out[r + 1] = kpis(&mut b.served[end[r]..end[r + 1]], users(r));
    }
    out[0] = kpis(&mut b.served[..len], mc.users.len());
    out
}

/// Σ max(x, 0) in four interleaved partial sums: a fixed order (same result every run) that
/// the compiler can keep in SIMD registers, unlike one running sum.
#[inline(always)]
pub fn served_sum(rates: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let mut chunks = rates.chunks_exact(4);
    for c in &mut chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l += x.max(0.0);
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| x.max(0.0)).sum();
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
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
    fn drops_are_counted_and_left_out_of_the_percentiles() {
        // Users: region 1 ×3, region 2 ×1, not MC ×1 (its rates must not count).
        let mc = McGroups::new(&[1, 1, 0, 2, 1]);
        assert_eq!(mc.users, [0, 1, 4, 3]);
        assert_eq!(mc.start, [0, 3, 4, 4]);
        let dl = [10.0, DROPPED, 99.0, 20.0, 30.0];
        let ul = [DROPPED, 4.0, 99.0, 8.0, 6.0];
        let k = mc_kpis(&mc, &dl, &ul, &mut KpiBuffers::default());
        // All MC: 4 users, DL served 10, 20, 30 (one drop), UL served 4, 6, 8.
        assert_eq!(k[0].drop_dl, 0.25);
        assert_eq!(k[0].drop_ul, 0.25);
        assert!((k[0].dl_p50 - 20.0).abs() < 1e-12);
        assert!((k[0].ul_p5 - (4.0 + 0.1 * 2.0)).abs() < 1e-12);
        // R1: DL 10, 30 of 3 users; UL 4, 6.
        assert!((k[1].drop_dl - 1.0 / 3.0).abs() < 1e-15);
        assert!((k[1].dl_p50 - 20.0).abs() < 1e-12);
        assert!((k[1].ul_p5 - 4.1).abs() < 1e-12);
        // R2: one user served; R3: nobody, so drop rate 0 and throughputs 0.
        assert_eq!((k[2].drop_dl, k[2].dl_p5, k[2].ul_p50), (0.0, 20.0, 8.0));
        assert_eq!(k[3], Kpis::default());
    }

    #[test]
    fn served_sum_counts_drops_as_zero() {
        let x = [1.0, DROPPED, 2.5, 3.0, 0.5, DROPPED, 4.0];
        assert_eq!(served_sum(&x), 11.0);
        assert_eq!(served_sum(&[]), 0.0);
    }

    #[test]
    fn selection_gives_the_sorted_percentiles() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for n in (0..60).chain([199, 500, 1001]) {
            // Repeated values too: ties must not move a rank.
            let mut v: Vec<f64> = (0..n)
                .map(|_| rng.random_range(0..40) as f64 * 0.5)
                .collect();
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let want = (percentile(&sorted, 5.0), percentile(&sorted, 50.0));
            assert_eq!(p5_p50(&mut v), want, "n = {n}");
        }
    }
}
