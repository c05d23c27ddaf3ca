//! KPIs of one placement (SPEC.md 8): drop rates and throughput percentiles over MC users,
//! the same per MC region, backhaul rates per UAV and all-user means.

use serde::{Deserialize, Serialize};

use crate::layout::{PerUav, REGIONS};
use crate::mobility::McGroups;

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
    pub region: [Kpis; REGIONS],
    /// DL / UL backhaul rate of each UAV [Mbps] (0 for a UAV with no attached user).
    pub bh_dl: PerUav<f64>,
    pub bh_ul: PerUav<f64>,
    /// Donor macro cell id of each UAV (site·3 + sector).
    pub donor: PerUav<u32>,
    /// Mean DL / UL throughput over all users, dropped users counting 0 [Mbps].
    pub mean_dl_all: f64,
    pub mean_ul_all: f64,
}

impl PlacementKpis {
    /// The mean of `runs` (one placement's KPIs under several arrival sequences,
    /// docs/TRAFFIC.md §T9), column by column in run order; the donors are the first run's
    /// (they come from the full-load association, the same in every run). One run is
    /// returned as it is.
    pub fn mean(runs: &[PlacementKpis]) -> PlacementKpis {
        let [first, rest @ ..] = runs else {
            return PlacementKpis::default();
        };
        if rest.is_empty() {
            return *first;
        }
        let n = runs.len() as f64;
        let avg = |f: &dyn Fn(&PlacementKpis) -> f64| runs.iter().map(f).sum::<f64>() / n;
        let kpis = |g: &dyn Fn(&PlacementKpis) -> &Kpis| {
            Kpis::from_array(std::array::from_fn(|i| avg(&|k| g(k).to_array()[i])))
        };
        PlacementKpis {
            mc: kpis(&|k| &k.mc),
            region: std::array::from_fn(|r| kpis(&|k| &k.region[r])),
            bh_dl: PerUav::from_fn(first.bh_dl.len(), |m| avg(&|k| k.bh_dl[m])),
            bh_ul: PerUav::from_fn(first.bh_ul.len(), |m| avg(&|k| k.bh_ul[m])),
            donor: first.donor,
            mean_dl_all: avg(&|k| k.mean_dl_all),
            mean_ul_all: avg(&|k| k.mean_ul_all),
        }
    }
}

/// Percentile `p` [%] of ascending `sorted` with linear interpolation between ranks, like
/// numpy's default; 0 for an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    interpolate(sorted.len(), p, |i| sorted[i])
}

/// Percentile `p` [%] of n ascending values, `at(i)` the value of rank i; 0 when n = 0.
#[inline(always)]
fn interpolate(n: usize, p: f64, at: impl Fn(usize) -> f64) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let (lo, frac) = rank(n, p);
    let (a, b) = (at(lo), at((lo + 1).min(n - 1)));
    a + frac * (b - a)
}

/// Position of percentile `p` [%] among n ascending values: (rank below, fraction to the
/// next rank), the arithmetic of `percentile`.
fn rank(n: usize, p: f64) -> (usize, f64) {
    let pos = p / 100.0 * (n - 1) as f64;
    let lo = pos.floor();
    (lo as usize, pos - lo)
}

/// The sort key of a rate: for non-negative floats the bit patterns order like the values,
/// and integer compares are cheaper than `f64::total_cmp` (+ 0.0 turns -0 into 0). Dropped
/// users (and anything not ≥ 0) get `UNSERVED`, which sorts after every served rate.
#[inline(always)]
fn key(x: f64) -> u64 {
    if x >= 0.0 {
        (x + 0.0).to_bits()
    } else {
        UNSERVED
    }
}

const UNSERVED: u64 = u64::MAX;

/// Percentile `p` [%] of the rates whose n ascending keys are `at(0..n)`, as `percentile`
/// gives it for the rates.
#[inline(always)]
fn percentile_of_keys(n: usize, p: f64, at: impl Fn(usize) -> u64) -> f64 {
    interpolate(n, p, |i| f64::from_bits(at(i)))
}

/// Sorts `keys` ascending and `order` along with them. Insertion sort: the keys come in
/// the order the last placement sorted them into, which is nearly sorted again, and then
/// this is about one comparison per key.
#[inline(always)]
fn sort_along(keys: &mut [u64], order: &mut [u32]) {
    for i in 1..keys.len() {
        let (k, o) = (keys[i], order[i]);
        let mut j = i;
        while j > 0 && keys[j - 1] > k {
            keys[j] = keys[j - 1];
            order[j] = order[j - 1];
            j -= 1;
        }
        keys[j] = k;
        order[j] = o;
    }
}

/// The keys at ascending ranks `want` of the union of the sorted `parts`, by merging.
/// Which part holds the next key is as good as random, so the step picks it with selects
/// rather than branches (an exhausted part shows `UNSERVED`, which every served key beats).
#[inline(always)]
fn merged_ranks<const K: usize>(parts: [&[u64]; REGIONS], want: [usize; K]) -> [u64; K] {
    let [p0, p1, p2] = parts;
    let at = |p: &[u64], i: usize| p.get(i).copied().unwrap_or(UNSERVED);
    // The heads in locals, not an array indexed by the part taken: that index would make
    // every step wait for a store and a load.
    let (mut i0, mut i1, mut i2) = (0, 0, 0);
    let (mut h0, mut h1, mut h2) = (at(p0, 0), at(p1, 0), at(p2, 0));
    let mut out = [0u64; K];
    let mut w = 0;
    for t in 0..=want[K - 1] {
        // Ties go to the lower part, as a merge from the left takes them.
        let take2 = h2 < h0.min(h1);
        let take1 = !take2 & (h1 < h0);
        let take0 = !take2 & !take1;
        let next = if take2 { h2 } else { h0.min(h1) };
        while w < K && want[w] == t {
            out[w] = next;
            w += 1;
        }
        (i0, i1, i2) = (
            i0 + take0 as usize,
            i1 + take1 as usize,
            i2 + take2 as usize,
        );
        (h0, h1, h2) = (at(p0, i0), at(p1, i1), at(p2, i2));
    }
    out
}

/// Rate of a dropped user in the per-user rate rows [Mbps]; rates themselves are ≥ 0.
pub const DROPPED: f64 = -1.0;

/// Reusable buffers of `mc_kpis`, with each region's sort order from the last call.
#[derive(Debug, Default, Clone)]
pub struct KpiBuffers {
    /// The MC users `order` holds (`McGroups::users` of the last call).
    users: Vec<u32>,
    /// [dir] the MC users region after region, each region sorted by its rates in the last
    /// call (the next placement's rates differ little, see `sort_along`).
    order: [Vec<u32>; 2],
    keys: Vec<u64>,
}

/// The six KPIs of every MC user, then of R1..R3 (SPEC.md 8), from every user's DL and UL
/// rate [Mbps] (`DROPPED` when dropped).
#[inline(always)]
pub fn mc_kpis(mc: &McGroups, dl: &[f64], ul: &[f64], b: &mut KpiBuffers) -> [Kpis; 1 + REGIONS] {
    if b.users != mc.users {
        b.users.clone_from(&mc.users);
        b.order = [mc.users.clone(), mc.users.clone()];
    }
    let mut out = [[0.0; 6]; 1 + REGIONS];
    for (dir, rates) in [dl, ul].into_iter().enumerate() {
        let k = group_kpis(mc, rates, &mut b.order[dir], &mut b.keys);
        for (r, [drop, p5, p50]) in k.into_iter().enumerate() {
            out[r][dir] = drop;
            out[r][2 + dir] = p5;
            out[r][4 + dir] = p50;
        }
    }
    out.map(Kpis::from_array)
}

/// (drop rate, p5, p50) of one direction for all MC users and each region: each region's
/// rates sorted, and the union's ranks merged from them.
#[inline(always)]
fn group_kpis(
    mc: &McGroups,
    rates: &[f64],
    order: &mut [u32],
    keys: &mut Vec<u64>,
) -> [[f64; 3]; 1 + REGIONS] {
    keys.clear();
    keys.extend(order.iter().map(|&u| key(rates[u as usize])));
    let drop = |users: usize, served: usize| (users - served) as f64 / users.max(1) as f64;
    let mut out = [[0.0; 3]; 1 + REGIONS];
    let mut parts: [&[u64]; REGIONS] = [&[]; REGIONS];
    let mut rest: &mut [u64] = keys;
    let mut rest_order: &mut [u32] = order;
    for r in 0..REGIONS {
        let users = mc.start[r + 1] - mc.start[r];
        let (seg, tail) = std::mem::take(&mut rest).split_at_mut(users);
        let (seg_order, tail_order) = std::mem::take(&mut rest_order).split_at_mut(users);
        (rest, rest_order) = (tail, tail_order);
        sort_along(seg, seg_order);
        let served = seg.partition_point(|&k| k != UNSERVED);
        let at = |i: usize| seg[i];
        out[r + 1] = [
            drop(users, served),
            percentile_of_keys(served, 5.0, at),
            percentile_of_keys(served, 50.0, at),
        ];
        parts[r] = &seg[..served];
    }
    let served: usize = parts.iter().map(|p| p.len()).sum();
    out[0][0] = drop(mc.users.len(), served);
    if served > 0 {
        let ((lo5, _), (lo50, _)) = (rank(served, 5.0), rank(served, 50.0));
        let top = served - 1;
        let want = [lo5, (lo5 + 1).min(top), lo50, (lo50 + 1).min(top)];
        let k = merged_ranks(parts, want);
        let at = |i: usize| k[want.iter().position(|&w| w == i).unwrap()];
        out[0][1] = percentile_of_keys(served, 5.0, at);
        out[0][2] = percentile_of_keys(served, 50.0, at);
    }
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
    fn group_percentiles_are_the_sorted_ones_whatever_the_last_order() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // One buffer for every case: the orders it carries from case to case (other groups,
        // other sizes) must never change a result.
        let mut b = KpiBuffers::default();
        for case in 0..400 {
            let n = rng.random_range(0..(if case % 50 == 0 { 700 } else { 60 }));
            let region: Vec<u32> = (0..n).map(|_| rng.random_range(0..4)).collect();
            let mc = McGroups::new(&region);
            // Several rounds per group, so that later rounds start from the order the
            // earlier ones left. Repeated values and drops too: ties must not move a rank.
            for _round in 0..3 {
                let mut rates = || -> Vec<f64> {
                    (0..n)
                        .map(|_| match rng.random_range(0..8) {
                            0 => DROPPED,
                            _ => rng.random_range(0..40) as f64 * 0.5,
                        })
                        .collect()
                };
                let (dl, ul) = (rates(), rates());
                let got = mc_kpis(&mc, &dl, &ul, &mut b);
                for (r, k) in got.iter().enumerate() {
                    let members: Vec<usize> = (0..n)
                        .filter(|&u| region[u] != 0 && (r == 0 || region[u] == r as u32))
                        .collect();
                    for (dir, v) in [&dl, &ul].into_iter().enumerate() {
                        let mut served: Vec<f64> = members
                            .iter()
                            .map(|&u| v[u])
                            .filter(|x| *x >= 0.0)
                            .collect();
                        served.sort_by(f64::total_cmp);
                        let drop =
                            (members.len() - served.len()) as f64 / members.len().max(1) as f64;
                        let a = k.to_array();
                        let want = [drop, percentile(&served, 5.0), percentile(&served, 50.0)];
                        assert_eq!(
                            [a[dir], a[2 + dir], a[4 + dir]],
                            want,
                            "case {case}, group {r}"
                        );
                    }
                }
            }
        }
    }
}
