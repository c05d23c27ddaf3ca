//! Association (SPEC.md 6): every user's serving cell — the best macro cell or a UAV
//! sector, whichever has the higher RSRP (UAV cells biased) — with its UL power and the gain
//! to it. Built from the best macro cells one UAV at a time, the first two UAVs' result kept
//! across placements that share them.

use crate::layout::SECTORS;
use crate::phase::gains::PhaseGains;

/// Serving cell of user `u` and its UL power: the highest RSRP among the best macro and the
/// UAV sectors, UAV cells biased; ties stay on the macro (SPEC.md 6).
#[inline]
pub fn associate(g: &PhaseGains, cand: &[usize], u: usize) -> (u32, f64) {
    let n = g.n_users;
    let mut best = g.rsrp_macro_mw[u];
    let mut cell = g.best_macro[u];
    let mut p_ul = g.p_ul_macro_mw[u];
    for (m, &k) in cand.iter().enumerate() {
        let rsrp = g.rsrp_uav_mw[k * n + u];
        if rsrp > best {
            best = rsrp;
            cell = (g.n_macro() + SECTORS * m + g.best_sector[k * n + u] as usize) as u32;
            p_ul = g.p_ul_uav_mw[k * n + u];
        }
    }
    (cell, p_ul)
}

/// Every user's best cell so far in the association.
#[derive(Debug, Default, Clone)]
pub(super) struct Best {
    /// [u] its RSRP, UAV cells biased [mW].
    rsrp: Vec<f64>,
    /// [u] the cell: macro index c < C, or C + 3·m + s for UAV m's sector s.
    pub(super) cell: Vec<u32>,
    /// [u] the UL transmit power towards it [mW].
    pub(super) p_ul: Vec<f64>,
    /// [u] the channel gain to it [linear].
    pub(super) gain: Vec<f64>,
}

/// The association of one placement (`now`) and the partial ones `associate_all` builds it
/// from and keeps for the next placement.
#[derive(Debug, Default, Clone)]
pub(super) struct Association {
    /// The association after the macro cells and the first UAVs (`associate_prefix`),
    /// then after all but the last.
    first: Best,
    pub(super) pair: Best,
    /// [u] the serving cell, the UL power towards it and the gain to it.
    pub(super) now: Best,
    /// The users the last UAV took over from `pair`, ascending (see `Best::take_over`).
    taken: Vec<u32>,
}

/// Rows to associate from: RSRP [mW], cell (or best sector), UL power [mW], gain [linear]
/// of every user — a `Best`, the best macro cells, or one candidate's best sectors.
type BestRows<'a> = (&'a [f64], &'a [u32], &'a [f64], &'a [f64]);

/// The best macro cells of every user, where association starts.
#[inline]
fn macro_rows(g: &PhaseGains) -> BestRows<'_> {
    (
        &g.rsrp_macro_mw,
        &g.best_macro,
        &g.p_ul_macro_mw,
        &g.g_best_macro,
    )
}

impl Best {
    #[inline]
    fn rows(&self) -> BestRows<'_> {
        (&self.rsrp, &self.cell, &self.p_ul, &self.gain)
    }

    /// A copy of `from` in these buffers.
    #[inline(always)]
    fn assign(&mut self, (rsrp, cell, p_ul, gain): BestRows) {
        fn copy<T: Copy>(v: &mut Vec<T>, from: &[T]) {
            v.clear();
            v.extend_from_slice(from);
        }
        copy(&mut self.rsrp, rsrp);
        copy(&mut self.cell, cell);
        copy(&mut self.p_ul, p_ul);
        copy(&mut self.gain, gain);
    }

    /// `pair`, with UAV m at candidate k wherever that UAV's RSRP is higher — `prefer`
    /// from `pair`, as an update: these rows hold `pair` except for the users in `taken`,
    /// whom the last candidate of UAV m took over; they are handed back, the users k takes
    /// over listed in `taken` and moved. Only the users that change hands are touched, not
    /// every user's four rows; the RSRP row is not kept (no UAV comes after).
    #[inline(always)]
    fn take_over(
        &mut self,
        g: &PhaseGains,
        pair: &Best,
        (m, k): (usize, usize),
        taken: &mut Vec<u32>,
    ) {
        for &u in taken.iter() {
            let u = u as usize;
            self.cell[u] = pair.cell[u];
            self.p_ul[u] = pair.p_ul[u];
            self.gain[u] = pair.gain[u];
        }
        let n = g.n_users;
        // Strictly greater: ties stay on the cell found first, as in `associate`.
        users_where(
            &g.rsrp_uav_mw[k * n..][..n],
            &pair.rsrp,
            |r, best| r > best,
            taken,
        );
        let base = (g.n_macro() + SECTORS * m) as u32;
        for &u in taken.iter() {
            let ku = k * n + u as usize;
            let u = u as usize;
            self.cell[u] = base + g.best_sector[ku];
            self.p_ul[u] = g.p_ul_uav_mw[ku];
            self.gain[u] = g.g_best_sector[ku];
        }
    }

    /// `from`, with UAV m at candidate k wherever that UAV's RSRP is higher.
    #[inline(always)]
    fn prefer(&mut self, g: &PhaseGains, from: BestRows, m: usize, k: usize) {
        let n = g.n_users;
        self.cell.resize(n, 0);
        for v in [&mut self.rsrp, &mut self.p_ul, &mut self.gain] {
            v.resize(n, 0.0);
        }
        let rows = k * n..(k + 1) * n;
        let cand = (
            &g.rsrp_uav_mw[rows.clone()],
            &g.best_sector[rows.clone()],
            &g.p_ul_uav_mw[rows.clone()],
            &g.g_best_sector[rows],
        );
        let base = (g.n_macro() + SECTORS * m) as u32;
        let out = (
            &mut self.rsrp,
            &mut self.cell,
            &mut self.p_ul,
            &mut self.gain,
        );
        prefer_rows(from, cand, base, out.0, out.1, out.2, out.3);
    }
}

/// The loop of `Best::prefer`: `cand` holds the candidate's rows (its best sector in place
/// of the cell), `base` its UAV's first cell. The outputs are parameters of their own for
/// the reason `sinr::sinr_rows` gives.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn prefer_rows(
    (best, best_cell, best_p_ul, best_gain): BestRows,
    (r, sector, p_ul_k, gain_k): BestRows,
    base: u32,
    rsrp: &mut [f64],
    cell: &mut [u32],
    p_ul: &mut [f64],
    gain: &mut [f64],
) {
    let n = rsrp.len();
    let (cell, p_ul, gain) = (&mut cell[..n], &mut p_ul[..n], &mut gain[..n]);
    let (best, best_cell, best_p_ul, best_gain) = (
        &best[..n],
        &best_cell[..n],
        &best_p_ul[..n],
        &best_gain[..n],
    );
    let (r, sector, p_ul_k, gain_k) = (&r[..n], &sector[..n], &p_ul_k[..n], &gain_k[..n]);
    for u in 0..n {
        // Strictly greater: ties stay on the cell found first, as in `associate`.
        let better = r[u] > best[u];
        rsrp[u] = if better { r[u] } else { best[u] };
        cell[u] = if better {
            base + sector[u]
        } else {
            best_cell[u]
        };
        p_ul[u] = if better { p_ul_k[u] } else { best_p_ul[u] };
        gain[u] = if better { gain_k[u] } else { best_gain[u] };
    }
}

/// `associate` of every user into `a.now` (SPEC.md 6). The best of the macro cells and all
/// UAVs but the last is kept in `a.pair`: with `reuse` (the same phase and the same
/// candidates of those UAVs as the call before) only the last UAV is compared. The same
/// comparisons in the same order either way.
#[inline(always)]
pub(super) fn associate_all(g: &PhaseGains, cand: &[usize], a: &mut Association, reuse: bool) {
    let Some((&last, prefix)) = cand.split_last() else {
        a.pair.assign(macro_rows(g));
        a.now.assign(a.pair.rows());
        return;
    };
    if !reuse {
        associate_prefix(g, prefix, a);
        a.now.assign(a.pair.rows());
        a.taken.clear();
    }
    a.now
        .take_over(g, &a.pair, (prefix.len(), last), &mut a.taken);
}

/// The best of the macro cells and the UAVs at `prefix` into `a.pair`, one UAV at a time
/// (`a.first` holds the partial result between them).
#[inline(always)]
fn associate_prefix(g: &PhaseGains, prefix: &[usize], a: &mut Association) {
    if prefix.is_empty() {
        a.pair.assign(macro_rows(g));
    }
    for (m, &k) in prefix.iter().enumerate() {
        match m {
            0 => a.pair.prefer(g, macro_rows(g), 0, k),
            _ => a.pair.prefer(g, a.first.rows(), m, k),
        }
        if m + 1 < prefix.len() {
            std::mem::swap(&mut a.first, &mut a.pair);
        }
    }
}

/// The users whose `cell` is a UAV cell, ascending.
#[inline(always)]
pub(super) fn uav_users_of(nc: u32, cell: &[u32], out: &mut Vec<u32>) {
    users_where(cell, cell, |c, _| c >= nc, out);
}

/// The users u for which `pick(a[u], b[u])`, ascending: a mask of 64 users at a time (vector
/// compares, no branch per user), then its set bits.
#[inline(always)]
fn users_where<A: Copy, B: Copy>(
    a: &[A],
    b: &[B],
    pick: impl Fn(A, B) -> bool,
    out: &mut Vec<u32>,
) {
    out.clear();
    for (block, (a, b)) in a.chunks(64).zip(b.chunks(64)).enumerate() {
        let mut mask = a
            .iter()
            .zip(b)
            .enumerate()
            .fold(0u64, |m, (i, (&x, &y))| m | (pick(x, y) as u64) << i);
        while mask != 0 {
            out.push((64 * block) as u32 + mask.trailing_zeros());
            mask &= mask - 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::cpu::global_candidates;
    use crate::mobility::phase_users;
    use crate::phase::Phase;
    use crate::placement::Placements;
    use crate::Scenario;
    #[test]
    fn bulk_association_is_the_per_user_one() {
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
        let g = &ph.gains;
        let (mut a, mut uav_users) = (Association::default(), Vec::new());
        // Runs of the third UAV (the pair kept, its users handed back and taken over), then
        // jumps between pairs.
        let mut last_pair = None;
        let mut updates = 0;
        for i in (0..300).chain((300..p.len()).step_by(997)) {
            let cand = global_candidates(&p, i);
            let reuse = last_pair == Some([cand[0], cand[1]]);
            last_pair = Some([cand[0], cand[1]]);
            updates += (reuse && !a.taken.is_empty()) as usize;
            associate_all(g, &cand, &mut a, reuse);
            uav_users_of(g.n_macro() as u32, &a.now.cell, &mut uav_users);
            let want: Vec<(u32, f64)> = (0..g.n_users).map(|u| associate(g, &cand, u)).collect();
            let got: Vec<(u32, f64)> = a.now.cell.iter().copied().zip(a.now.p_ul.clone()).collect();
            assert_eq!(got, want, "placement {i}");
            let on_uav: Vec<u32> = (0..g.n_users as u32)
                .filter(|&u| want[u as usize].0 as usize >= g.n_macro())
                .collect();
            assert_eq!(uav_users, on_uav, "placement {i}");
        }
        assert!(updates > 0, "no placement handed users back to the pair");
    }
}
