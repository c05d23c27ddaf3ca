//! SINR (SPEC.md 7) of every user in the four slots DL1, DL2, UL1, UL2: the DL power of the
//! macro cells and UAV sectors on air at each user, the UL interference per cell from `ul`,
//! and log2(1 + SINR) of the lot in one bulk pass. A UAV user's access SINRs sit in the DL2
//! and UL2 rows, the slots it is served in.

use super::associate::uav_users_of;
use super::cells::{Load, Silent};
use super::scratch::Scratch;
use super::ul::UlInterference;
use crate::layout::{MAX_MACRO, MAX_UAVS, SECTORS, UAV_CELLS};
use crate::log2::log2_1p_into;
use crate::phase::gains::{LinkConsts, PhaseGains};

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
pub fn uav_dl_power<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent<J>,
    u: usize,
    own: usize,
) -> f64 {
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

/// `uav_dl_power` of every user into `sc.uav_dl`: the UAVs' sector rows (the sectors off
/// air read a row of zeros, and adding 0.0 changes no sum), in the order `uav_dl_power`
/// adds them. A macro user has no UAV cell to leave out and gets every sector on air.
/// With two UAVs or more the sums over all but the last are kept across placements
/// (`pair_dl`): a user's partial sum depends only on which of their sectors are on air and
/// on its own cell, which is `assoc.pair`'s unless the last UAV took the user — then it is
/// none of theirs.
#[inline(always)]
fn uav_dl_power_all<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent<J>,
    sc: &mut Scratch,
) {
    let (n, nc) = (g.n_users, g.n_macro() as u32);
    sc.zeros.resize(n, 0.0);
    let mut rows: [&[f64]; J] = [&sc.zeros; J];
    for &(row, j) in &q.uav_on[..q.n_uav_on] {
        rows[j] = &g.g_au[row..row + n];
    }
    sc.uav_dl.resize(n, 0.0);
    let Some(last) = cand.len().checked_sub(1).filter(|&l| l > 0) else {
        sc.uav_dl.fill(0.0);
        uav_dl_rows(nc, &rows, 0..cand.len(), &sc.assoc.now.cell, &mut sc.uav_dl);
        return;
    };
    let mut on = [false; (MAX_UAVS - 1) * SECTORS];
    on[..SECTORS * last].copy_from_slice(&q.on[..SECTORS * last]);
    if sc.pair_dl_of != Some(on) {
        sc.zero_cells.resize(n, 0);
        let own = [&sc.assoc.pair.cell, &sc.zero_cells];
        for (sum, cell) in sc.pair_dl.iter_mut().zip(own) {
            sum.clear();
            sum.resize(n, 0.0);
            uav_dl_rows(nc, &rows, 0..last, cell, sum);
        }
        sc.pair_dl_of = Some(on);
    }
    let third: [&[f64]; SECTORS] = rows[SECTORS * last..][..SECTORS].try_into().unwrap();
    let [kept, taken] = &sc.pair_dl;
    let from = (&sc.assoc.pair.cell[..], &kept[..], &taken[..]);
    last_uav_dl_rows(nc, (last, third), from, &sc.assoc.now.cell, &mut sc.uav_dl);
}

/// The loop of `uav_dl_power_all`: UAVs `ms`' three sector rows per pass, added to `out` in
/// ascending sector order. `out` is a parameter of its own for the reason `sinr_rows` gives;
/// a single pass over all nine rows (and a blocked one) compiles to scalar code.
#[inline(always)]
fn uav_dl_rows<const J: usize>(
    nc: u32,
    rows: &[&[f64]; J],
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

/// The last UAV's (`m`'s) pass of `uav_dl_rows`, starting each user from its kept partial
/// sum: the one with `assoc.pair`'s own cell (`kept`) if the user is still on it, else
/// `taken`.
#[inline(always)]
fn last_uav_dl_rows(
    nc: u32,
    (m, [a, b, c]): (usize, [&[f64]; SECTORS]),
    (pair_cell, kept, taken): (&[u32], &[f64], &[f64]),
    cell: &[u32],
    out: &mut [f64],
) {
    let n = out.len();
    let j = nc + (SECTORS * m) as u32;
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
fn macro_dl_power_all<const J: usize>(
    g: &PhaseGains,
    q: &Silent<J>,
    with_dl1: bool,
    sc: &mut Scratch,
) {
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
pub(super) fn user_sinrs<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent<J>,
    load: &Load<J>,
    ui: &UlInterference<J>,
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
    for j in 0..J {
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
    // With the phase's DL1 (`cached`) the DL1 rows stay unwritten: `rates::user_rates` reads
    // the phase's.
    if !cached {
        for ((x, &s), &i) in dl1.iter_mut().zip(&g.rsrp_macro_mw).zip(i_dl1) {
            *x = s / (i + kc.noise_mw);
        }
    }
    let now = &sc.assoc.now;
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
fn fix_uav_dl<const J: usize>(g: &PhaseGains, cand: &[usize], q: &Silent<J>, sc: &mut Scratch) {
    let (n, nc, kc) = (g.n_users, g.n_macro(), &g.consts);
    uav_users_of(nc as u32, &sc.assoc.now.cell, &mut sc.uav_users);
    for &u in &sc.uav_users {
        let u = u as usize;
        let j = sc.assoc.now.cell[u] as usize - nc;
        let i_macro = macro_dl_power(g, u, true, &q.access[..q.n_access]);
        let uav_dl = uav_dl_power(g, cand, q, u, j);
        sc.sinr[n + u] = dl_sinr(kc, kc.p_uav_mw * sc.assoc.now.gain[u], i_macro, uav_dl);
    }
}

/// Whether the macro users' DL1 is the phase's (`PhaseGains::sinr_dl1_macro`): no macro
/// cell silent in the backhaul slots.
#[inline(always)]
pub(super) fn dl1_cached<const J: usize>(g: &PhaseGains, q: &Silent<J>) -> bool {
    q.n_backhaul == 0 && g.sinr_dl1_macro.len() == g.n_users
}
