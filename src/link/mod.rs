//! One placement, end to end (SPEC.md 6-8): association, donors and activity, cell loads and
//! shares, SINR in the four IAB interference cases DL1/DL2/UL1/UL2, power control, drops,
//! rates with the backhaul bottleneck, and the KPIs.
//!
//! Twin: `shaders/link.wgsl` — same steps, same order, same function names. The CPU path is
//! the reference (f64).

use crate::kpi::{mc_kpis, served_sum, KpiBuffers, PlacementKpis, DROPPED};
use crate::layout::{MAX_MACRO, SECTORS, UAVS, UAV_CELLS};
use crate::log2::{log2_1p, log2_1p_into};
use crate::phase::gains::{LinkConsts, PhaseGains, MACRO_ROW, UAV_ROW};
use crate::phase::{CandidateSums, Phase};
use crate::simd::Simd;

/// Per-thread buffers, reused across placements. Rows are [u]-indexed so that the passes
/// over the users are straight loops the compiler vectorises.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    /// The association after the macro cells and the first UAV, then the first two (see
    /// `associate_all`).
    first: Best,
    pair: Best,
    /// [u] the serving cell, the UL power towards it and the gain to it.
    now: Best,
    /// The first two candidates `pair` holds, if it holds any.
    pair_of: Option<[usize; 2]>,
    /// The users attached to a UAV, ascending, listed only where a step needs them
    /// (`uav_users_of`): `ul_interference` does not.
    uav_users: Vec<u32>,
    /// The users the third UAV took over from `pair`, ascending (see `Best::take_over`).
    taken: Vec<u32>,
    /// [u] `uav_dl_power` [linear].
    uav_dl: Vec<f64>,
    /// [u] its partial sum over the first two UAVs' sectors, for users on `pair`'s cell and
    /// for users on the third UAV, kept while `pair` and those sectors' activity stay
    /// (`pair_dl_of`; see `uav_dl_power_all`).
    pair_dl: [Vec<f64>; 2],
    pair_dl_of: Option<[bool; 2 * SECTORS]>,
    /// [u] 0.0, the gain row of a sector off air; 0, a cell row that puts everyone on a
    /// macro cell.
    zeros: Vec<f64>,
    zero_cells: Vec<u32>,
    /// [slot][u] DL power of the other macro cells on air in DL2, then DL1 when needed [mW].
    i_dl: Vec<f64>,
    /// [slot][u] SINR in the slots DL1, DL2, UL1, UL2 [linear] (see `user_sinrs`; the DL1
    /// row is left stale when the phase's DL1 applies).
    sinr: Vec<f64>,
    /// [slot][u] log2(1 + SINR) of `sinr` [bit/s/Hz].
    shannon: Vec<f64>,
    /// [dir][u] DL and UL rate [Mbps], `kpi::DROPPED` when dropped.
    rate: Vec<f64>,
    kpi: KpiBuffers,
}

/// Users per cell (SPEC.md 6-7), counted at attachment (before drops).
#[derive(Debug, Clone, Copy)]
pub struct Load {
    /// n(c) of each macro cell.
    pub n_macro: [u32; MAX_MACRO],
    /// n(m, s) of each UAV sector.
    pub n_uav: [u32; UAV_CELLS],
    /// Users attached to each UAV, all sectors (b_m).
    pub b: [u32; UAVS],
    /// b(d): users attached to the UAVs whose donor is macro d.
    pub b_donor: [u32; MAX_MACRO],
    /// A macro user's share of the band in the backhaul slots, 1/(n(c) + b(c)), and in the
    /// access slots, 1/n(c); a UAV user's, 1/n(m, s) (SPEC.md 7). Once per cell, not per user.
    pub share_bh: [f64; MAX_MACRO],
    pub share_acc: [f64; MAX_MACRO],
    pub share_uav: [f64; UAV_CELLS],
}

impl Load {
    /// A macro cell transmits in the access slots iff it has users (SPEC.md 6).
    #[inline]
    pub fn active_access(&self, c: usize) -> bool {
        self.n_macro[c] > 0
    }

    /// In the backhaul slots a donor of a UAV with users is on air too (SPEC.md 6).
    #[inline]
    pub fn active_backhaul(&self, c: usize) -> bool {
        self.n_macro[c] > 0 || self.b_donor[c] > 0
    }
}

/// UL interference at every receiver [mW] (SPEC.md 7).
#[derive(Debug, Clone, Copy)]
pub struct UlInterference {
    /// UL1 at macro c: users of other macro cells and UAVs of other donors.
    pub i1: [f64; MAX_MACRO],
    /// UL2 at macro c: every user outside c.
    pub i2: [f64; MAX_MACRO],
    /// UL2 at UAV sector (m, s): every user outside it.
    pub i2_uav: [f64; UAV_CELLS],
}

/// Backhaul of one UAV (SPEC.md 6-7).
#[derive(Debug, Clone, Copy, Default)]
pub struct Backhaul {
    /// DL1 / UL1 SINR [linear] (0 for a UAV without users).
    pub sinr_dl: f64,
    pub sinr_ul: f64,
    /// Backhaul rate [bit/s] (0 for a UAV without users).
    pub rate_dl: f64,
    pub rate_ul: f64,
}

/// Spectral efficiency [bit/s/Hz] (eq. 7, or TR 36.942 A.2 truncated); `dir` 0 = DL, 1 = UL.
#[inline]
pub fn spectral_efficiency(k: &LinkConsts, sinr: f64, dir: usize) -> f64 {
    truncate(k, sinr, log2_1p(sinr), dir)
}

/// The rate model applied to `shannon` = log2(1 + sinr) [bit/s/Hz].
#[inline]
fn truncate(k: &LinkConsts, sinr: f64, shannon: f64, dir: usize) -> f64 {
    if !k.truncated {
        return shannon;
    }
    if sinr < k.trunc_min_sinr[dir] {
        0.0
    } else {
        (k.trunc_att[dir] * shannon).min(k.trunc_max[dir])
    }
}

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
struct Best {
    /// [u] its RSRP, UAV cells biased [mW].
    rsrp: Vec<f64>,
    /// [u] the cell: macro index c < C, or C + 3·m + s for UAV m's sector s.
    cell: Vec<u32>,
    /// [u] the UL transmit power towards it [mW].
    p_ul: Vec<f64>,
    /// [u] the channel gain to it [linear].
    gain: Vec<f64>,
}

/// Rows to associate from: RSRP [mW], cell (or best sector), UL power [mW], gain [linear]
/// of every user — a `Best`, the best macro cells, or one candidate's best sectors.
type BestRows<'a> = (&'a [f64], &'a [u32], &'a [f64], &'a [f64]);

/// The best macro cells of every user, where association starts.
fn macro_rows(g: &PhaseGains) -> BestRows<'_> {
    (
        &g.rsrp_macro_mw,
        &g.best_macro,
        &g.p_ul_macro_mw,
        &g.g_best_macro,
    )
}

impl Best {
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
    /// over listed in `taken` and moved. A few dozen users per placement instead of every
    /// user's four rows; the RSRP row is not kept (no UAV comes after).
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
/// the reason `sinr_rows` gives.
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

/// `associate` of every user into `sc.now`. The best of the
/// macro cells and the first two UAVs is kept in `sc.pair`: with `reuse` (the same phase
/// and first two candidates as the call before) only the third UAV is compared. The same
/// comparisons in the same order either way.
#[inline(always)]
fn associate_all(g: &PhaseGains, cand: &[usize], sc: &mut Scratch, reuse: bool) {
    if !reuse {
        sc.pair_dl_of = None;
        match *cand {
            [] => sc.pair.assign(macro_rows(g)),
            [k0] => sc.pair.prefer(g, macro_rows(g), 0, k0),
            [k0, k1, ..] => {
                sc.first.prefer(g, macro_rows(g), 0, k0);
                sc.pair.prefer(g, sc.first.rows(), 1, k1);
            }
        }
    }
    match cand.get(2) {
        Some(&k) => {
            if !reuse {
                sc.now.assign(sc.pair.rows());
                sc.taken.clear();
            }
            sc.now.take_over(g, &sc.pair, (2, k), &mut sc.taken);
        }
        None => sc.now.assign(sc.pair.rows()),
    }
}

/// The users whose `cell` is a UAV cell, ascending.
#[inline(always)]
fn uav_users_of(nc: u32, cell: &[u32], out: &mut Vec<u32>) {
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

/// Cell loads from the association (`cell`, and `uav_users` its users on UAV cells), with
/// each UAV's users booked on its donor: the phase's macro loads, less the UAV users.
#[inline(always)]
pub fn cell_load(g: &PhaseGains, cand: &[usize], cell: &[u32], uav_users: &[u32]) -> Load {
    let nc = g.n_macro();
    let mut l = empty_load();
    l.n_macro[..nc].copy_from_slice(&g.n_best_macro);
    for &u in uav_users {
        let u = u as usize;
        l.n_macro[(g.best_macro[u] as usize).min(MAX_MACRO - 1)] -= 1;
        l.n_uav[(cell[u] as usize - nc).min(UAV_CELLS - 1)] += 1;
    }
    book_on_donors(g, cand, &mut l);
    l
}

/// `Load` from its cell counts: each UAV's users booked on its donor, and the shares.
#[inline(always)]
fn book_on_donors(g: &PhaseGains, cand: &[usize], l: &mut Load) {
    for (m, &k) in cand.iter().enumerate() {
        l.b[m] = l.n_uav[SECTORS * m..SECTORS * (m + 1)].iter().sum();
        l.b_donor[g.donor[k] as usize] += l.b[m];
    }
    let inv = |n: u32| if n > 0 { 1.0 / n as f64 } else { 0.0 };
    for c in 0..g.n_macro() {
        l.share_bh[c] = inv(l.n_macro[c] + l.b_donor[c]);
        l.share_acc[c] = inv(l.n_macro[c]);
    }
    for j in 0..UAV_CELLS {
        l.share_uav[j] = inv(l.n_uav[j]);
    }
}

/// A `Load` with no user counted anywhere.
fn empty_load() -> Load {
    Load {
        n_macro: [0; MAX_MACRO],
        n_uav: [0; UAV_CELLS],
        b: [0; UAVS],
        b_donor: [0; MAX_MACRO],
        share_bh: [0.0; MAX_MACRO],
        share_acc: [0.0; MAX_MACRO],
        share_uav: [0.0; UAV_CELLS],
    }
}

/// UL interference at every receiver, user by user: the reference `ul_interference` is
/// checked against, and the path for placements that repeat a candidate. Starts from all
/// users at their macro power (the phase's totals), then moves the UAV users — they leave
/// UL1, change power in UL2, and at their own UAV sector are no interference at all — and
/// adds the UAVs' UL1 backhaul. The totals are f64 sums, so taking a sector's own (strong)
/// users back out of them loses nothing that matters.
#[inline(always)]
pub fn ul_interference_per_user(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load,
    q: &Silent,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> UlInterference {
    let nc = g.n_macro();
    let [mut i1, mut i2] = [[0.0; MACRO_ROW]; 2];
    i1[..nc].copy_from_slice(&g.ul_macro_users_mw);
    i2[..nc].copy_from_slice(&g.ul_macro_users_mw);
    for &u in uav_users {
        let u = u as usize;
        // u leaves UL1 and changes from its macro to its UAV power in UL2, except at its
        // own best macro cell, whose totals never held it: there it only appears in UL2.
        // A fixed-width row with the exception as a lane mask, so the loop vectorises.
        let (pm, pu, b) = (g.p_ul_macro_mw[u], p_ul[u], g.best_macro[u] as usize);
        let gains: &[f64; MACRO_ROW] = g.g_um[u * MACRO_ROW..][..MACRO_ROW].try_into().unwrap();
        for c in 0..MACRO_ROW {
            let (w1, w2) = if c == b { (0.0, pu) } else { (pm, pu - pm) };
            i1[c] -= w1 * gains[c];
            i2[c] += w2 * gains[c];
        }
    }
    let mut ui = UlInterference {
        i1: i1[..MAX_MACRO].try_into().unwrap(),
        i2: i2[..MAX_MACRO].try_into().unwrap(),
        i2_uav: [0.0; UAV_CELLS],
    };
    if !cand.is_empty() {
        ui.i2_uav = ul_uav_sectors(g, cand, q, uav_users, cell, p_ul);
    }
    add_backhaul_ul1(g, cand, load, &mut ui.i1);
    ui
}

/// The UAVs' UL1 backhaul at the macro cells other than their donor [mW], for the UAVs
/// with users.
#[inline(always)]
fn add_backhaul_ul1(g: &PhaseGains, cand: &[usize], load: &Load, i1: &mut [f64; MAX_MACRO]) {
    for (m, &k) in cand.iter().enumerate() {
        if load.b[m] == 0 {
            continue;
        }
        let d = g.donor[k] as usize;
        for v in (0..g.n_macro()).filter(|v| *v != d) {
            i1[v] += g.p_bh_ul_mw[k] * g.g_bh(k, v);
        }
    }
}

/// Cell loads and UL interference of a placement (SPEC.md 6-7) from the candidates' sums
/// (`CandidateSums`): each candidate's counts and UL moves as if it were the only UAV on air,
/// what its users change at the other candidates' sectors, and then the users two or three
/// of them can take, handed back by the candidates that lost them (`undo_losers`). It visits
/// about 37 users per placement for `paper` where `cell_load` and `ul_interference_per_user`
/// visit every UAV user (about 130), and gives their numbers to rounding. Twin of
/// `ul_interference` in shaders/link.wgsl. The candidates must differ (`distinct`).
#[inline(always)]
pub fn ul_interference(
    g: &PhaseGains,
    cs: &CandidateSums,
    cand: &[usize],
    cell: &[u32],
) -> (Load, UlInterference) {
    let mut acc = candidates_alone(g, cs, cand);
    let slots = uav_slots(cand);
    for a in 0..cand.len() {
        for b in a + 1..cand.len() {
            // A user all three can take is in all three lists; the first one undoes it.
            let third = (a, b) != (0, 1) && cand.len() == UAVS;
            let third = third.then(|| UAVS - a - b);
            for &u in cs.overlap(cand[a], cand[b]) {
                undo_losers(g, (cand, &slots), cell, (u as usize, third), &mut acc);
            }
        }
    }
    let mut load = acc.load;
    book_on_donors(g, cand, &mut load);
    let mut ui = UlInterference {
        i1: acc.i1[..MAX_MACRO].try_into().unwrap(),
        i2: acc.i2[..MAX_MACRO].try_into().unwrap(),
        i2_uav: std::array::from_fn(|j| acc.i2_uav[UAV_ROW * (j / SECTORS) + j % SECTORS]),
    };
    for (i2, n) in ui.i2_uav.iter_mut().zip(&load.n_uav) {
        if *n == 0 {
            *i2 = 0.0;
        }
    }
    add_backhaul_ul1(g, cand, &load, &mut ui.i1);
    (load, ui)
}

/// The phase's totals plus each candidate's sums as if it were the only UAV, and what each
/// one's users change at the others' sectors: `ul_interference` before the overlap users.
#[inline(always)]
fn candidates_alone(g: &PhaseGains, cs: &CandidateSums, cand: &[usize]) -> UlSums {
    let nc = g.n_macro();
    let mut acc = UlSums {
        load: empty_load(),
        i1: [0.0; MACRO_ROW],
        i2: [0.0; MACRO_ROW],
        i2_uav: [0.0; UAV_LANES],
    };
    acc.load.n_macro[..nc].copy_from_slice(&g.n_best_macro);
    acc.i1[..nc].copy_from_slice(&g.ul_macro_users_mw);
    acc.i2[..nc].copy_from_slice(&g.ul_macro_users_mw);
    for (m, &k) in cand.iter().enumerate() {
        let rows = k * MACRO_ROW..(k + 1) * MACRO_ROW;
        let (ul1, ul2) = (
            &cs.ul1_moves_mw[rows.clone()],
            &cs.ul2_moves_mw[rows.clone()],
        );
        for c in 0..MACRO_ROW {
            acc.i1[c] += ul1[c];
            acc.i2[c] += ul2[c];
        }
        // A user two candidates can take is counted off its macro cell twice here and
        // given back once by `undo_losers`: wrapping arithmetic, exact in the end.
        let taken = &cs.n_alone_macro[rows][..MAX_MACRO];
        for (n, t) in acc.load.n_macro.iter_mut().zip(taken) {
            *n = n.wrapping_sub(*t);
        }
        for s in 0..SECTORS {
            acc.load.n_uav[SECTORS * m + s] = cs.n_alone[k * SECTORS + s];
            acc.i2_uav[UAV_ROW * m + s] = cs.ul_alone_mw[k * SECTORS + s];
        }
    }
    for (m, &k) in cand.iter().enumerate() {
        for (_, &o) in cand.iter().enumerate().filter(|(o, _)| *o != m) {
            for (s, d) in cs.moves_at(o, k).iter().enumerate() {
                acc.i2_uav[UAV_ROW * m + s] += d;
            }
        }
    }
    acc
}

/// What `ul_interference` adds up: the cell counts and the UL sums at the macro cells and
/// at the UAV sectors, in padded rows (`MACRO_ROW`; `UAV_ROW` per UAV) [mW].
struct UlSums {
    load: Load,
    i1: [f64; MACRO_ROW],
    i2: [f64; MACRO_ROW],
    i2_uav: [f64; UAV_LANES],
}

/// The UAV sectors in `UAV_ROW`-padded rows, UAV after UAV.
const UAV_LANES: usize = UAVS * UAV_ROW;

/// User u of the overlap list of two of the candidates: every candidate that can take it
/// booked it in its sums, but it is on the one `associate` picked (its `cell`). Takes it back
/// out of the others' (the losers'): their sector counts, the count of its best macro cell,
/// the UL moves at the macro cells and the UL2 changes at every UAV sector. `slots`: the
/// placement's `uav_slots`; `skip_if`: the third UAV, whose taking the user means another
/// list undoes it.
#[inline(always)]
fn undo_losers(
    g: &PhaseGains,
    (cand, slots): (&[usize], &[usize; UAVS]),
    cell: &[u32],
    (u, skip_if): (usize, Option<usize>),
    acc: &mut UlSums,
) {
    let n = g.n_users;
    let takes = |m: usize| g.rsrp_uav_mw[cand[m] * n + u] > g.rsrp_macro_mw[u];
    if skip_if.is_some_and(takes) {
        return;
    }
    let won = (cell[u] as usize - g.n_macro()) / SECTORS;
    let (b, pm) = (g.best_macro[u] as usize, g.p_ul_macro_mw[u]);
    // The nine sector gains as twelve lanes, the padding's gains 0, so that the loop over
    // them vectorises.
    let sector_gains: [f64; UAV_LANES] =
        std::array::from_fn(|l| g.g_ua_row(u, slots[l / UAV_ROW])[l % UAV_ROW]);
    let (mut n_lost, mut p_lost) = (0.0, 0.0);
    for m in (0..cand.len()).filter(|&m| m != won && takes(m)) {
        let ku = cand[m] * n + u;
        let p = g.p_ul_uav_mw[ku];
        let sector = g.best_sector[ku] as usize;
        acc.load.n_uav[SECTORS * m + sector] -= 1;
        acc.load.n_macro[b] = acc.load.n_macro[b].wrapping_add(1);
        n_lost += 1.0;
        p_lost += p;
        let own = UAV_ROW * m + sector;
        for (l, gain) in sector_gains.iter().enumerate() {
            let w = if l == own { -pm } else { p - pm };
            acc.i2_uav[l] -= w * gain;
        }
    }
    let gains: &[f64; MACRO_ROW] = g.g_um[u * MACRO_ROW..][..MACRO_ROW].try_into().unwrap();
    for (c, gain) in gains.iter().enumerate() {
        let t = if c == b { 0.0 } else { pm } * gain;
        acc.i1[c] += n_lost * t;
        acc.i2[c] -= p_lost * gain - n_lost * t;
    }
}

/// Whether no candidate appears twice (what `ul_interference` needs).
#[inline(always)]
fn distinct(cand: &[usize]) -> bool {
    (0..cand.len()).all(|a| (a + 1..cand.len()).all(|b| cand[a] != cand[b]))
}

/// The candidate of each UAV slot; fewer than three UAVs (hand-made cases) borrow a real
/// candidate for the missing ones, whose sectors are never on air.
#[inline(always)]
fn uav_slots(cand: &[usize]) -> [usize; UAVS] {
    std::array::from_fn(|m| cand.get(m).copied().unwrap_or(0))
}

/// UL2 interference at the nine UAV sectors, 0 at those without users: the phase's total
/// at macro power, with each UAV user moved to its UAV power and taken out of its own
/// sector. All nine sums in one pass over the UAV users, over each UAV's padded row of
/// sector gains (the sectors without users are computed too and dropped at the end).
#[inline(always)]
fn ul_uav_sectors(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> [f64; UAV_CELLS] {
    const LANES: usize = UAVS * UAV_ROW;
    let nc = g.n_macro() as u32;
    let k = uav_slots(cand);
    // Lane l is UAV l / 4's sector l % 4: its UAV cell index, and none for the padding.
    let cell_of: [u32; LANES] = std::array::from_fn(|l| match l % UAV_ROW < SECTORS {
        true => (SECTORS * (l / UAV_ROW) + l % UAV_ROW) as u32,
        false => u32::MAX,
    });
    let mut i2: [f64; LANES] = std::array::from_fn(|l| match cell_of[l] {
        u32::MAX => 0.0,
        _ => g.ul_sector_macro_mw[k[l / UAV_ROW] * SECTORS + l % UAV_ROW],
    });
    for &u in uav_users {
        let u = u as usize;
        let (pm, pu, own) = (g.p_ul_macro_mw[u], p_ul[u], cell[u].wrapping_sub(nc));
        let row = g.g_ua_user(u);
        let gains: [f64; LANES] =
            std::array::from_fn(|l| row[k[l / UAV_ROW] * UAV_ROW + l % UAV_ROW]);
        for l in 0..LANES {
            // The padding lanes' gains are 0, whatever weight they get.
            let w = if cell_of[l] == own { -pm } else { pu - pm };
            i2[l] += w * gains[l];
        }
    }
    let mut out = [0.0; UAV_CELLS];
    for &(_, j) in &q.uav_on[..q.n_uav_on] {
        out[j] = i2[UAV_ROW * (j / SECTORS) + j % SECTORS];
    }
    out
}

/// DL1 and UL1 backhaul of UAV `m` at candidate `k` (SPEC.md 7).
#[inline(always)]
pub fn backhaul(g: &PhaseGains, load: &Load, ui: &UlInterference, m: usize, k: usize) -> Backhaul {
    if load.b[m] == 0 {
        return Backhaul::default();
    }
    let kc = &g.consts;
    let d = g.donor[k] as usize;
    let s = kc.p_macro_mw * g.g_bh(k, d);
    let i: f64 = (0..g.n_macro())
        .filter(|j| *j != d && load.active_backhaul(*j))
        .map(|j| kc.p_macro_mw * g.g_bh(k, j))
        .sum();
    let sinr_dl = s / (i + kc.noise_mw);
    let share = load.b[m] as f64 / (load.n_macro[d] + load.b_donor[d]) as f64;
    let sinr_ul = g.p_bh_ul_mw[k] * g.g_bh(k, d) / (share * (ui.i1[d] + kc.noise_mw));
    let w = kc.bandwidth_hz;
    Backhaul {
        sinr_dl,
        sinr_ul,
        rate_dl: kc.tdd[0] * w * share * spectral_efficiency(kc, sinr_dl, 0),
        rate_ul: kc.tdd[2] * w * share * spectral_efficiency(kc, sinr_ul, 1),
    }
}

/// Cells that are silent in a slot of one placement, listed once so that the per-user sums
/// touch only them (usually none).
#[derive(Debug, Clone, Copy)]
pub struct Silent {
    /// Macro cells without users and without backhaul load (silent in DL1).
    pub backhaul: [u32; MAX_MACRO],
    pub n_backhaul: usize,
    /// Macro cells without users (silent in DL2).
    pub access: [u32; MAX_MACRO],
    pub n_access: usize,
    /// UAV sectors with users, as (offset of the sector's row in `g_au`, UAV cell j).
    pub uav_on: [(usize, usize); UAV_CELLS],
    pub n_uav_on: usize,
    /// [j] whether UAV cell j has users.
    pub on: [bool; UAV_CELLS],
}

/// The silent macro cells and the UAV sectors on air of a placement.
#[inline(always)]
pub fn silent_cells(g: &PhaseGains, cand: &[usize], load: &Load) -> Silent {
    let mut q = Silent {
        backhaul: [0; MAX_MACRO],
        n_backhaul: 0,
        access: [0; MAX_MACRO],
        n_access: 0,
        uav_on: [(0, 0); UAV_CELLS],
        n_uav_on: 0,
        on: [false; UAV_CELLS],
    };
    for c in 0..g.n_macro() {
        if !load.active_backhaul(c) {
            q.backhaul[q.n_backhaul] = c as u32;
            q.n_backhaul += 1;
        }
        if !load.active_access(c) {
            q.access[q.n_access] = c as u32;
            q.n_access += 1;
        }
    }
    for (m, &k) in cand.iter().enumerate() {
        for s in 0..SECTORS {
            let j = SECTORS * m + s;
            if load.n_uav[j] > 0 {
                q.uav_on[q.n_uav_on] = ((k * SECTORS + s) * g.n_users, j);
                q.n_uav_on += 1;
                q.on[j] = true;
            }
        }
    }
    q
}

/// DL power at user `u` from the macro cells on air in a slot: all of them (the best one
/// only with `include_best`), less the `silent` ones [mW].
#[inline]
pub fn macro_dl_power(g: &PhaseGains, u: usize, include_best: bool, silent: &[u32]) -> f64 {
    let pm = g.consts.p_macro_mw;
    let best = g.best_macro[u];
    let mut p = g.dl_other_macro_mw[u]
        + if include_best {
            g.rsrp_macro_mw[u]
        } else {
            0.0
        };
    for &c in silent {
        if include_best || c != best {
            p -= pm * g.g_mu(c as usize, u);
        }
    }
    p
}

/// DL2 gain sum at user `u` of the UAV sectors on air, less UAV cell `own` [linear]: the
/// sectors in ascending order, from each UAV's row of `g_ua`.
#[inline(always)]
pub fn uav_dl_power(g: &PhaseGains, cand: &[usize], q: &Silent, u: usize, own: usize) -> f64 {
    let mut on = q.on;
    on[own] = false;
    let mut p = 0.0;
    for (m, &k) in cand.iter().enumerate() {
        let gains = g.g_ua_row(u, k);
        for s in 0..SECTORS {
            // Adding 0.0 leaves the sum's bits as they are, so skipping is a select.
            p += if on[SECTORS * m + s] { gains[s] } else { 0.0 };
        }
    }
    p
}

/// `uav_dl_power` of every user into `sc.uav_dl`: the nine sector rows (the sectors off
/// air read a row of zeros, and adding 0.0 changes no sum), in the order `uav_dl_power`
/// adds them. A macro user has no UAV cell to leave out and gets every sector on air.
/// With three UAVs the sums over the first two are kept across placements (`pair_dl`): a
/// user's partial sum depends only on which of their sectors are on air and on its own
/// cell, which is `pair`'s unless the third UAV took the user — then it is none of theirs.
#[inline(always)]
fn uav_dl_power_all(g: &PhaseGains, cand: &[usize], q: &Silent, sc: &mut Scratch) {
    let (n, nc) = (g.n_users, g.n_macro() as u32);
    sc.zeros.resize(n, 0.0);
    let mut rows: [&[f64]; UAV_CELLS] = [&sc.zeros; UAV_CELLS];
    for &(row, j) in &q.uav_on[..q.n_uav_on] {
        rows[j] = &g.g_au[row..row + n];
    }
    sc.uav_dl.resize(n, 0.0);
    if cand.len() < UAVS {
        sc.uav_dl.fill(0.0);
        uav_dl_rows(nc, &rows, 0..UAVS, &sc.now.cell, &mut sc.uav_dl);
        return;
    }
    let on: [bool; 2 * SECTORS] = q.on[..2 * SECTORS].try_into().unwrap();
    if sc.pair_dl_of != Some(on) {
        sc.zero_cells.resize(n, 0);
        let own = [&sc.pair.cell, &sc.zero_cells];
        for (sum, cell) in sc.pair_dl.iter_mut().zip(own) {
            sum.clear();
            sum.resize(n, 0.0);
            uav_dl_rows(nc, &rows, 0..UAVS - 1, cell, sum);
        }
        sc.pair_dl_of = Some(on);
    }
    let third: [&[f64]; SECTORS] = rows[2 * SECTORS..].try_into().unwrap();
    let [kept, taken] = &sc.pair_dl;
    let from = (&sc.pair.cell[..], &kept[..], &taken[..]);
    third_uav_dl_rows(nc, third, from, &sc.now.cell, &mut sc.uav_dl);
}

/// The loop of `uav_dl_power_all`: UAVs `ms`' three sector rows per pass, added to `out` in
/// ascending sector order. `out` is a parameter of its own for the reason `sinr_rows` gives;
/// a single pass over all nine rows (and a blocked one) compiled to scalar code.
#[inline(always)]
fn uav_dl_rows(
    nc: u32,
    rows: &[&[f64]; UAV_CELLS],
    ms: std::ops::Range<usize>,
    cell: &[u32],
    out: &mut [f64],
) {
    let n = out.len();
    let cell = &cell[..n];
    for m in ms {
        let j = nc + (SECTORS * m) as u32;
        let [a, b, c] = [0, 1, 2].map(|s| &rows[SECTORS * m + s][..n]);
        let sectors = a.iter().zip(b).zip(c);
        for ((p, &own), ((&ga, &gb), &gc)) in out.iter_mut().zip(cell).zip(sectors) {
            *p = add_sectors(*p, own, j, [ga, gb, gc]);
        }
    }
}

/// `x` plus a UAV's three sector gains `g` (its cells j, j + 1, j + 2) in ascending order,
/// leaving out the user's own cell `own` (adding 0.0 instead keeps the loop branch-free).
#[inline(always)]
fn add_sectors(mut x: f64, own: u32, j: u32, g: [f64; SECTORS]) -> f64 {
    for (s, g) in (0u32..).zip(g) {
        x += if own != j + s { g } else { 0.0 };
    }
    x
}

/// The third UAV's pass of `uav_dl_rows`, starting each user from its kept partial sum: the
/// one with `pair`'s own cell (`kept`) if the user is still on it, else `taken`.
#[inline(always)]
fn third_uav_dl_rows(
    nc: u32,
    [a, b, c]: [&[f64]; SECTORS],
    (pair_cell, kept, taken): (&[u32], &[f64], &[f64]),
    cell: &[u32],
    out: &mut [f64],
) {
    let n = out.len();
    let j = nc + (2 * SECTORS) as u32;
    let (a, b, c) = (&a[..n], &b[..n], &c[..n]);
    let (pair_cell, kept, taken, cell) = (&pair_cell[..n], &kept[..n], &taken[..n], &cell[..n]);
    for u in 0..n {
        let start = if cell[u] == pair_cell[u] {
            kept[u]
        } else {
            taken[u]
        };
        out[u] = add_sectors(start, cell[u], j, [a[u], b[u], c[u]]);
    }
}

/// The DL power every user gets from the other macro cells on air [mW] (`macro_dl_power`
/// without the best cell) into `sc.i_dl`: the phase's total less the silent cells, one row
/// at a time; in DL2 always, in DL1 only when `with_dl1` (else the phase's DL1 applies).
/// Left empty where that is the phase's total itself, which `user_sinrs` then reads: no cell
/// silent in the access slots and no DL1 wanted, as in most placements.
#[inline(always)]
fn macro_dl_power_all(g: &PhaseGains, q: &Silent, with_dl1: bool, sc: &mut Scratch) {
    let (n, pm) = (g.n_users, g.consts.p_macro_mw);
    sc.i_dl.clear();
    if q.n_access == 0 && !with_dl1 {
        return;
    }
    for _ in 0..1 + with_dl1 as usize {
        sc.i_dl.extend_from_slice(&g.dl_other_macro_mw);
    }
    let silent = [&q.access[..q.n_access], &q.backhaul[..q.n_backhaul]];
    for (row, silent) in sc.i_dl.chunks_exact_mut(n).zip(silent) {
        for &c in silent {
            let gains = &g.g_mu[c as usize * n..(c as usize + 1) * n];
            for ((p, gv), &b) in row.iter_mut().zip(gains).zip(&g.best_macro) {
                *p -= if b != c { pm * gv } else { 0.0 };
            }
        }
    }
}

/// DL SINR [linear] (SPEC.md 7) of a user receiving `signal` [mW], with `i_macro` [mW] from
/// the macro cells on air and `uav_dl` (its `uav_dl_power`) from the UAV sectors.
#[inline(always)]
pub fn dl_sinr(kc: &LinkConsts, signal: f64, i_macro: f64, uav_dl: f64) -> f64 {
    signal / (i_macro + kc.p_uav_mw * uav_dl + kc.noise_mw)
}

/// 1 / (share · (I + N)) of a cell [1/mW], what a user's received UL power is multiplied
/// by for its UL SINR (SPEC.md 7): one division per cell, not per user. A cell without
/// users has share 0 and gets 1, a finite value nobody reads.
#[inline(always)]
fn ul_inverse(kc: &LinkConsts, share: f64, i: f64) -> f64 {
    if share > 0.0 {
        1.0 / (share * (i + kc.noise_mw))
    } else {
        1.0
    }
}

/// Every user's SINRs into `sc.sinr`, slot-major (DL1, DL2, UL1, UL2), and their log2(1 +
/// SINR) into `sc.shannon` in one bulk pass. One branch-free pass serves macro and UAV
/// users alike (so it vectorises): a UAV user's access DL goes in the DL2 row and its
/// access UL in the UL2 row (the slots it is served in); its DL1 and UL1 entries are finite
/// values nobody reads.
#[inline(always)]
fn user_sinrs(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    load: &Load,
    ui: &UlInterference,
    sc: &mut Scratch,
) {
    let (n, nc, kc) = (g.n_users, g.n_macro(), &g.consts);
    let cached = dl1_cached(g, q);
    uav_dl_power_all(g, cand, q, sc);
    macro_dl_power_all(g, q, !cached, sc);
    let inv1: [f64; MAX_MACRO] =
        std::array::from_fn(|c| ul_inverse(kc, load.share_bh[c], ui.i1[c]));
    // By serving cell: the macro cells' UL2, then the UAV cells'.
    let mut inv2 = [1.0; MAX_MACRO + UAV_CELLS];
    for (c, inv) in inv2[..nc].iter_mut().enumerate() {
        *inv = ul_inverse(kc, load.share_acc[c], ui.i2[c]);
    }
    for j in 0..UAV_CELLS {
        inv2[nc + j] = ul_inverse(kc, load.share_uav[j], ui.i2_uav[j]);
    }
    sc.sinr.resize(4 * n, 0.0);
    let (dl1, rest) = sc.sinr.split_at_mut(n);
    let (dl2, rest) = rest.split_at_mut(n);
    let (ul1, ul2) = rest.split_at_mut(n);
    let (i_dl2, i_dl1) = match sc.i_dl.is_empty() {
        true => (&g.dl_other_macro_mw[..], &[][..]),
        false => sc.i_dl.split_at(n),
    };
    // With the phase's DL1 (`cached`) the DL1 rows stay unwritten: `user_rates` reads the
    // phase's.
    if !cached {
        for ((x, &s), &i) in dl1.iter_mut().zip(&g.rsrp_macro_mw).zip(i_dl1) {
            *x = s / (i + kc.noise_mw);
        }
    }
    let now = &sc.now;
    sinr_rows(
        kc,
        nc as u32,
        (&inv1, &inv2),
        (&g.rsrp_macro_mw, &g.dl_other_macro_mw, &g.best_macro, i_dl2),
        (&now.cell, &now.gain, &now.p_ul, &sc.uav_dl),
        dl2,
        ul1,
        ul2,
    );
    if q.n_access > 0 {
        fix_uav_dl(g, cand, q, sc);
    }
    sc.shannon.resize(4 * n, 0.0);
    let from = if cached { n } else { 0 };
    log2_1p_into(&sc.sinr[from..], &mut sc.shannon[from..]);
}

/// The DL2, UL1 and UL2 rows of `user_sinrs` from each user's macro rows (RSRP, DL power
/// of the other macro cells, best macro, its DL2 interference) and serving-cell rows (cell,
/// gain, UL power, `uav_dl_power`). Every row a parameter of its own: Rust tells LLVM that
/// parameters do not alias, and without that it cannot vectorise the table lookups.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
fn sinr_rows(
    kc: &LinkConsts,
    nc: u32,
    (inv1, inv2): (&[f64; MAX_MACRO], &[f64; MAX_MACRO + UAV_CELLS]),
    (rsrp, other, best, i_dl2): (&[f64], &[f64], &[u32], &[f64]),
    (cell, gain, p_ul, uav_dl): (&[u32], &[f64], &[f64], &[f64]),
    dl2: &mut [f64],
    ul1: &mut [f64],
    ul2: &mut [f64],
) {
    let n = dl2.len();
    let (rsrp, other, best, i_dl2) = (&rsrp[..n], &other[..n], &best[..n], &i_dl2[..n]);
    let (cell, gain, p_ul, uav_dl) = (&cell[..n], &gain[..n], &p_ul[..n], &uav_dl[..n]);
    let (ul1, ul2) = (&mut ul1[..n], &mut ul2[..n]);
    for u in 0..n {
        // A UAV user hears every macro cell on air (all of them unless `fix_uav_dl` runs);
        // a macro user all but its own. `min` proves the indices in bounds.
        let (signal, i_macro) = if cell[u] >= nc {
            (kc.p_uav_mw * gain[u], other[u] + rsrp[u])
        } else {
            (rsrp[u], i_dl2[u])
        };
        let rx = p_ul[u] * gain[u];
        dl2[u] = dl_sinr(kc, signal, i_macro, uav_dl[u]);
        ul1[u] = rx * inv1[(best[u] as usize).min(MAX_MACRO - 1)];
        ul2[u] = rx * inv2[(cell[u] as usize).min(MAX_MACRO + UAV_CELLS - 1)];
    }
}

/// The UAV users' DL2 SINR when some macro cell is silent in the access slots (its own
/// best one included): `user_sinrs` assumed all on air.
#[cold]
fn fix_uav_dl(g: &PhaseGains, cand: &[usize], q: &Silent, sc: &mut Scratch) {
    let (n, nc, kc) = (g.n_users, g.n_macro(), &g.consts);
    uav_users_of(nc as u32, &sc.now.cell, &mut sc.uav_users);
    for &u in &sc.uav_users {
        let u = u as usize;
        let j = sc.now.cell[u] as usize - nc;
        let i_macro = macro_dl_power(g, u, true, &q.access[..q.n_access]);
        let uav_dl = uav_dl_power(g, cand, q, u, j);
        sc.sinr[n + u] = dl_sinr(kc, kc.p_uav_mw * sc.now.gain[u], i_macro, uav_dl);
    }
}

/// Whether the macro users' DL1 is the phase's (`PhaseGains::sinr_dl1_macro`): no macro
/// cell silent in the backhaul slots.
#[inline(always)]
fn dl1_cached(g: &PhaseGains, q: &Silent) -> bool {
    q.n_backhaul == 0 && g.sinr_dl1_macro.len() == g.n_users
}

/// DL and UL rate of a macro user [Mbps] from its cell's shares in the backhaul and access
/// slots, its four SINRs and their log2(1 + SINR), `DROPPED` when dropped (SPEC.md 7).
#[inline(always)]
pub fn macro_user_rates(
    kc: &LinkConsts,
    share: [f64; 2],
    sinr: [f64; 4],
    shannon: [f64; 4],
) -> [f64; 2] {
    let w = kc.bandwidth_hz / 1e6;
    let se = |slot: usize, dir: usize| truncate(kc, sinr[slot], shannon[slot], dir);
    let dl = w * (kc.tdd[0] * share[0] * se(0, 0) + kc.tdd[1] * share[1] * se(1, 0));
    let ul = w * (kc.tdd[2] * share[0] * se(2, 1) + kc.tdd[3] * share[1] * se(3, 1));
    [
        if sinr[0].min(sinr[1]) >= kc.drop_sinr {
            dl
        } else {
            DROPPED
        },
        if sinr[2].min(sinr[3]) >= kc.drop_sinr {
            ul
        } else {
            DROPPED
        },
    ]
}

/// What a user's rate on one UAV cell depends on besides its own SINRs (SPEC.md 7).
#[derive(Debug, Clone, Copy, Default)]
pub struct UavAccess {
    /// Band per unit of spectral efficiency, W · 1/n(m, s) [Mbps per bit/s/Hz].
    pub band_mbps: f64,
    /// DL and UL backhaul rate per user of the UAV, rate / b_m [Mbps], or `DROPPED` where
    /// the UAV's backhaul SINR is below Υmin (which drops all its users): one number per
    /// direction for the rate pass to look up, not two.
    pub per_user_mbps: [f64; 2],
}

impl UavAccess {
    /// `per_user_mbps` of a UAV whose backhaul gives `rate` [bit/s] at `sinr` [linear] to
    /// each of its `b` users.
    #[inline(always)]
    pub fn per_user(kc: &LinkConsts, rate: f64, sinr: f64, b: u32) -> f64 {
        if sinr >= kc.drop_sinr {
            rate / (1e6 * b.max(1) as f64)
        } else {
            DROPPED
        }
    }
}

/// DL and UL rate of a user on a UAV cell [Mbps] from its access SINRs and their log2(1 +
/// SINR): min(access, backhaul per user), `DROPPED` when the access or the backhaul SINR is
/// below Υmin (SPEC.md 7; the backhaul's drop is `per_user_mbps`, below every rate).
#[inline(always)]
pub fn uav_user_rates(
    kc: &LinkConsts,
    a: &UavAccess,
    sinr: [f64; 2],
    shannon: [f64; 2],
) -> [f64; 2] {
    let rate = |dir: usize, slot: usize| {
        let se = truncate(kc, sinr[dir], shannon[dir], dir);
        if sinr[dir] >= kc.drop_sinr {
            (kc.tdd[slot] * a.band_mbps * se).min(a.per_user_mbps[dir])
        } else {
            DROPPED
        }
    };
    [rate(0, 1), rate(1, 3)]
}

/// Every user's DL and UL rate into `sc.rate` [Mbps]: both formulas for everyone and the
/// serving cell's kept, branch-free so that it vectorises.
#[inline(always)]
fn user_rates(g: &PhaseGains, q: &Silent, load: &Load, bh: &[Backhaul; UAVS], sc: &mut Scratch) {
    let (n, nc, kc) = (g.n_users, g.n_macro() as u32, &g.consts);
    // Per UAV cell, as plain arrays the loop can gather from (cells without users get
    // finite values nobody reads).
    let band: [f64; UAV_CELLS] = std::array::from_fn(|j| kc.bandwidth_hz / 1e6 * load.share_uav[j]);
    let cap =
        |j: usize, rate: f64, sinr: f64| UavAccess::per_user(kc, rate, sinr, load.b[j / SECTORS]);
    let cap_dl: [f64; UAV_CELLS] = std::array::from_fn(|j| {
        let b = &bh[j / SECTORS];
        cap(j, b.rate_dl, b.sinr_dl)
    });
    let cap_ul: [f64; UAV_CELLS] = std::array::from_fn(|j| {
        let b = &bh[j / SECTORS];
        cap(j, b.rate_ul, b.sinr_ul)
    });
    let macro_shares = (&load.share_bh, &load.share_acc);
    let uav = (&band, &cap_dl, &cap_ul);
    sc.rate.resize(2 * n, 0.0);
    let (dl, ul) = sc.rate.split_at_mut(n);
    let mut sinr: [&[f64]; 4] = std::array::from_fn(|slot| &sc.sinr[slot * n..][..n]);
    let mut shannon: [&[f64]; 4] = std::array::from_fn(|slot| &sc.shannon[slot * n..][..n]);
    if dl1_cached(g, q) {
        (sinr[0], shannon[0]) = (&g.sinr_dl1_macro, &g.shannon_dl1_macro);
    }
    rate_rows(
        kc,
        nc,
        macro_shares,
        uav,
        (sinr, shannon),
        (&g.best_macro, &sc.now.cell),
        dl,
        ul,
    );
}

/// Per UAV cell: band per unit of efficiency, DL and UL backhaul per user (see
/// `UavAccess`).
type UavCells<'a> = (
    &'a [f64; UAV_CELLS],
    &'a [f64; UAV_CELLS],
    &'a [f64; UAV_CELLS],
);

/// The rate rows of `user_rates` from the macro cells' shares (backhaul, access slots), the
/// UAV cells' tables, the [slot][u] SINR and log2 rows and each user's best macro and
/// serving cell; parameters of their own for the reason `sinr_rows` gives.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
fn rate_rows(
    kc: &LinkConsts,
    nc: u32,
    (share_bh, share_acc): (&[f64; MAX_MACRO], &[f64; MAX_MACRO]),
    (band, cap_dl, cap_ul): UavCells,
    (sinr, shannon): ([&[f64]; 4], [&[f64]; 4]),
    (best, cell): (&[u32], &[u32]),
    dl: &mut [f64],
    ul: &mut [f64],
) {
    let n = dl.len();
    let (ul, best, cell) = (&mut ul[..n], &best[..n], &cell[..n]);
    let (sinr, shannon) = (sinr.map(|r| &r[..n]), shannon.map(|r| &r[..n]));
    for u in 0..n {
        let b = (best[u] as usize).min(MAX_MACRO - 1);
        let x = [sinr[0][u], sinr[1][u], sinr[2][u], sinr[3][u]];
        let y = [shannon[0][u], shannon[1][u], shannon[2][u], shannon[3][u]];
        let on_macro = macro_user_rates(kc, [share_bh[b], share_acc[b]], x, y);
        // A UAV user's SINRs sit in the DL2 and UL2 rows (`user_sinrs`).
        let j = (cell[u].wrapping_sub(nc) as usize).min(UAV_CELLS - 1);
        let a = UavAccess {
            band_mbps: band[j],
            per_user_mbps: [cap_dl[j], cap_ul[j]],
        };
        let on_uav = uav_user_rates(kc, &a, [x[1], x[3]], [y[1], y[3]]);
        [dl[u], ul[u]] = if cell[u] >= nc { on_uav } else { on_macro };
    }
}

/// Evaluates one placement: `cand[m]` is UAV m's global candidate index (an empty slice for
/// the reference cases without UAVs). Each step is one short pass over the users or cells.
/// For many placements of one phase, `Sweep` is faster.
pub fn evaluate(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    // `sc` may come from another phase: nothing of it is reused.
    sc.pair_of = None;
    evaluate_simd(ph, cand, sc)
}

/// Placements of one phase evaluated one after another. Consecutive table indices differ
/// in the third UAV only, so the association of the first two is kept while they stay put;
/// holding the phase borrowed is what makes that safe.
#[derive(Debug)]
pub struct Sweep<'g> {
    ph: &'g Phase,
    sc: Scratch,
}

impl<'g> Sweep<'g> {
    pub fn new(ph: &'g Phase) -> Self {
        Sweep {
            ph,
            sc: Scratch::default(),
        }
    }

    /// `evaluate` of `cand` (the same numbers).
    pub fn evaluate(&mut self, cand: &[usize]) -> PlacementKpis {
        evaluate_simd(self.ph, cand, &mut self.sc)
    }
}

/// Compiled for plain x86-64, AVX2 and AVX-512F, the widest the CPU has picked at run time
/// (`Simd::detect`): the passes are written for SIMD, and the baseline's SSE2 has a quarter
/// of AVX-512's width and no gathers. No build fuses multiply-adds, so all give the same bits.
fn evaluate_simd(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    match Simd::detect() {
        // SAFETY: `detect` has checked the CPU for the build's instruction set.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { evaluate_avx512(ph, cand, sc) },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { evaluate_avx2(ph, cand, sc) },
        _ => evaluate_passes(ph, cand, sc),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn evaluate_avx512(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(ph, cand, sc)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn evaluate_avx2(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(ph, cand, sc)
}

#[inline(always)]
fn evaluate_passes(ph: &Phase, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    let g = &ph.gains;
    let pair = (cand.len() == UAVS).then(|| [cand[0], cand[1]]);
    let reuse = pair.is_some() && sc.pair_of == pair;
    associate_all(g, cand, sc, reuse);
    sc.pair_of = pair;
    let (load, q, ui) = if distinct(cand) {
        let (load, ui) = ul_interference(g, &ph.sums, cand, &sc.now.cell);
        (load, silent_cells(g, cand, &load), ui)
    } else {
        uav_users_of(g.n_macro() as u32, &sc.now.cell, &mut sc.uav_users);
        let load = cell_load(g, cand, &sc.now.cell, &sc.uav_users);
        let q = silent_cells(g, cand, &load);
        let (cell, p_ul) = (&sc.now.cell, &sc.now.p_ul);
        let ui = ul_interference_per_user(g, cand, &load, &q, &sc.uav_users, cell, p_ul);
        (load, q, ui)
    };
    let mut bh = [Backhaul::default(); UAVS];
    for (m, &k) in cand.iter().enumerate() {
        bh[m] = backhaul(g, &load, &ui, m, k);
    }
    user_sinrs(g, cand, &q, &load, &ui, sc);
    user_rates(g, &q, &load, &bh, sc);

    let n = g.n_users;
    let (dl, ul) = sc.rate.split_at(n);
    let [mc, r1, r2, r3] = mc_kpis(&g.mc, dl, ul, &mut sc.kpi);
    let mut k = PlacementKpis {
        mc,
        region: [r1, r2, r3],
        mean_dl_all: served_sum(dl) / n as f64,
        mean_ul_all: served_sum(ul) / n as f64,
        ..Default::default()
    };
    for (m, &kk) in cand.iter().enumerate() {
        k.bh_dl[m] = bh[m].rate_dl / 1e6;
        k.bh_ul[m] = bh[m].rate_ul / 1e6;
        k.donor[m] = g.macro_ids[g.donor[kk] as usize];
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::cpu::global_candidates;
    use crate::mobility::phase_users;
    use crate::placement::Placements;
    use crate::Scenario;

    #[test]
    fn every_build_gives_the_same_bits() {
        // The AVX2 and AVX-512 builds must agree exactly with the baseline one (no fused
        // multiply-adds, same order of operations), or a table would depend on the machine.
        let mut s = Scenario::paper();
        s.link.rate = crate::scenario::RateModel::Truncated;
        for s in [Scenario::paper(), s] {
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let mut sc = Scratch::default();
            for i in (0..p.len()).step_by(1009) {
                let cand = global_candidates(&p, i);
                let base = evaluate_passes(&ph, &cand, &mut sc);
                assert_eq!(evaluate(&ph, &cand, &mut sc), base, "placement {i}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: checked just above.
                    assert_eq!(unsafe { evaluate_avx2(&ph, &cand, &mut sc) }, base);
                }
            }
        }
    }

    #[test]
    fn a_sweep_gives_what_single_evaluations_give() {
        // `Sweep` keeps the first two UAVs' association and DL sums across placements; runs
        // of the third UAV and the jumps between them must give exactly the one-shot numbers. The
        // 60-user case leaves macro cells without users (silent in the access slots) while
        // UAVs serve users, the case `fix_uav_dl` handles.
        let sixty = Scenario::from_toml("[users]\ncount = 60\n").unwrap();
        let mut fixes = 0;
        // Placements after which the first two UAVs stay but one of their sectors goes on
        // or off air: the kept DL sums (`pair_dl`) must be redone there.
        let mut redone = 0;
        for s in [Scenario::paper(), sixty] {
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let g = &ph.gains;
            let mut sweep = Sweep::new(&ph);
            let mut sc = Scratch::default();
            let picks = (0..400).chain((400..p.len()).step_by(173)).chain([5, 5, 0]);
            let mut last: Option<(Vec<usize>, Vec<bool>)> = None;
            for i in picks {
                let cand = global_candidates(&p, i);
                let one = evaluate(&ph, &cand, &mut Scratch::default());
                assert_eq!(sweep.evaluate(&cand), one, "placement {i}");
                evaluate(&ph, &cand, &mut sc);
                uav_users_of(g.n_macro() as u32, &sc.now.cell, &mut sc.uav_users);
                let load = cell_load(g, &cand, &sc.now.cell, &sc.uav_users);
                let q = silent_cells(g, &cand, &load);
                fixes += (q.n_access > 0 && !sc.uav_users.is_empty()) as usize;
                let now = (cand[..2].to_vec(), q.on[..2 * SECTORS].to_vec());
                if let Some((pair, on)) = last.replace(now.clone()) {
                    redone += (pair == now.0 && on != now.1) as usize;
                }
            }
        }
        assert!(fixes > 0, "no placement exercised fix_uav_dl");
        assert!(
            redone > 0,
            "no placement changed the first two UAVs' sectors on air"
        );
    }

    /// Cell loads and UL interference straight from their definitions (SPEC.md 6-7), user
    /// by user with `associate`: the reference both UL paths are checked against.
    fn loads_and_ul_by_definition(g: &PhaseGains, cand: &[usize]) -> (Load, UlInterference) {
        let (n, nc) = (g.n_users, g.n_macro());
        let on: Vec<(u32, f64)> = (0..n).map(|u| associate(g, cand, u)).collect();
        let mut l = empty_load();
        for &(c, _) in &on {
            match (c as usize).checked_sub(nc) {
                Some(j) => l.n_uav[j] += 1,
                None => l.n_macro[c as usize] += 1,
            }
        }
        book_on_donors(g, cand, &mut l);
        let mut ui = UlInterference {
            i1: [0.0; MAX_MACRO],
            i2: [0.0; MAX_MACRO],
            i2_uav: [0.0; UAV_CELLS],
        };
        for (u, &(cell, p)) in on.iter().enumerate() {
            for c in (0..nc).filter(|&c| c != cell as usize) {
                ui.i2[c] += p * g.g_mu(c, u);
                // In UL1 only the macro users send (the UAV users are served in UL2).
                if (cell as usize) < nc {
                    ui.i1[c] += p * g.g_mu(c, u);
                }
            }
            for (m, &k) in cand.iter().enumerate() {
                for s in (0..SECTORS).filter(|&s| nc + SECTORS * m + s != cell as usize) {
                    ui.i2_uav[SECTORS * m + s] += p * g.g_au(k, s, u);
                }
            }
        }
        for (i2, n) in ui.i2_uav.iter_mut().zip(&l.n_uav) {
            if *n == 0 {
                *i2 = 0.0;
            }
        }
        add_backhaul_ul1(g, cand, &l, &mut ui.i1);
        (l, ui)
    }

    #[test]
    fn ul_interference_from_the_sums_is_the_definition() {
        // The candidates' sums plus the losers handed back must give every count exactly and
        // every UL sum to rounding, as must the user-by-user path; the scenarios take in
        // macro cells without users (60 users) and shadow fading.
        let scenarios = [
            "",
            "[users]\ncount = 60\n",
            "[propagation]\nprofile = \"38901\"\nshadow_fading = true\n",
        ];
        // Relative to interference plus noise, what a SINR divides by: a cell whose true
        // sum is ~0 may keep a residue of the cancelled terms far below the noise.
        let close = |a: &[f64], b: &[f64], noise: f64, what: &str| {
            for (x, y) in a.iter().zip(b) {
                let scale = x.abs().max(y.abs()) + noise;
                assert!((x - y).abs() <= 1e-9 * scale, "{what}: {a:?} against {b:?}");
            }
        };
        let (mut twice, mut thrice) = (0, 0);
        for toml in scenarios {
            let s = Scenario::from_toml(toml).unwrap();
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let g = &ph.gains;
            let mut sc = Scratch::default();
            let noise = g.consts.noise_mw;
            for i in (0..200).chain((200..p.len()).step_by(61)) {
                let cand = global_candidates(&p, i);
                evaluate(&ph, &cand, &mut sc);
                let (load, ui) = ul_interference(g, &ph.sums, &cand, &sc.now.cell);
                let (want, want_ui) = loads_and_ul_by_definition(g, &cand);
                let at = format!("{toml:?} placement {i}");
                assert_eq!(load.n_macro, want.n_macro, "{at}");
                assert_eq!(load.n_uav, want.n_uav, "{at}");
                assert_eq!((load.b, load.b_donor), (want.b, want.b_donor), "{at}");
                close(&ui.i1, &want_ui.i1, noise, &format!("{at} i1"));
                close(&ui.i2, &want_ui.i2, noise, &format!("{at} i2"));
                close(&ui.i2_uav, &want_ui.i2_uav, noise, &format!("{at} i2_uav"));
                uav_users_of(g.n_macro() as u32, &sc.now.cell, &mut sc.uav_users);
                let q = silent_cells(g, &cand, &load);
                let (cell, p_ul) = (&sc.now.cell, &sc.now.p_ul);
                let per_user =
                    ul_interference_per_user(g, &cand, &load, &q, &sc.uav_users, cell, p_ul);
                close(
                    &per_user.i2_uav,
                    &want_ui.i2_uav,
                    noise,
                    &format!("{at} per user i2_uav"),
                );
                close(
                    &per_user.i1,
                    &want_ui.i1,
                    noise,
                    &format!("{at} per user i1"),
                );
                for u in 0..g.n_users {
                    let n = (0..UAVS)
                        .filter(|&m| g.rsrp_uav_mw[cand[m] * g.n_users + u] > g.rsrp_macro_mw[u])
                        .count();
                    twice += (n == 2) as usize;
                    thrice += (n == 3) as usize;
                }
            }
        }
        assert!(
            twice > 0 && thrice > 0,
            "users two ({twice}) and three ({thrice}) candidates can take"
        );
    }

    #[test]
    fn bulk_association_is_the_per_user_one() {
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
        let g = &ph.gains;
        let mut sc = Scratch::default();
        // Runs of the third UAV (the pair kept, its users handed back and taken over), then
        // jumps between pairs.
        let mut last_pair = None;
        let mut updates = 0;
        for i in (0..300).chain((300..p.len()).step_by(997)) {
            let cand = global_candidates(&p, i);
            let reuse = last_pair == Some([cand[0], cand[1]]);
            last_pair = Some([cand[0], cand[1]]);
            updates += (reuse && !sc.taken.is_empty()) as usize;
            associate_all(g, &cand, &mut sc, reuse);
            uav_users_of(g.n_macro() as u32, &sc.now.cell, &mut sc.uav_users);
            let want: Vec<(u32, f64)> = (0..g.n_users).map(|u| associate(g, &cand, u)).collect();
            let got: Vec<(u32, f64)> = sc
                .now
                .cell
                .iter()
                .copied()
                .zip(sc.now.p_ul.clone())
                .collect();
            assert_eq!(got, want, "placement {i}");
            let on_uav: Vec<u32> = (0..g.n_users as u32)
                .filter(|&u| want[u as usize].0 as usize >= g.n_macro())
                .collect();
            assert_eq!(sc.uav_users, on_uav, "placement {i}");
        }
        assert!(updates > 0, "no placement handed users back to the pair");
    }
}
