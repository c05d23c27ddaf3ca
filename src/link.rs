//! One placement, end to end (SPEC.md 6-8): association, donors and activity, cell loads and
//! shares, SINR in the four IAB interference cases DL1/DL2/UL1/UL2, power control, drops,
//! rates with the backhaul bottleneck, and the KPIs.
//!
//! Twin: `shaders/link.wgsl` — same steps, same order, same function names. The CPU path is
//! the reference (f64).

use crate::gains::{LinkConsts, PhaseGains};
use crate::kpi::{mc_kpis, served_sum, KpiBuffers, PlacementKpis, DROPPED};
use crate::layout::{SECTORS, SITES, UAVS};
use crate::log2::{log2_1p, log2_1p_into};
use crate::simd::Simd;

/// Most macro cells a scenario can have on air.
pub const MAX_MACRO: usize = SITES * SECTORS;
/// UAV cells: three UAVs of three sectors.
pub const UAV_CELLS: usize = UAVS * SECTORS;

/// Per-thread buffers, reused across placements. Rows are [u]-indexed so that the passes
/// over the users are straight loops the compiler vectorises.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    /// [u] serving cell: macro index c < C, or C + 3·m + s for UAV m's sector s.
    cell: Vec<u32>,
    /// [u] UL transmit power towards the serving cell [mW].
    p_ul: Vec<f64>,
    /// [u] RSRP of the serving cell, UAV cells biased [mW] (association's running best).
    rsrp: Vec<f64>,
    /// The users attached to a UAV, ascending.
    uav_users: Vec<u32>,
    /// [u] DL gain sum of the UAV sectors on air, own sector included [linear].
    uav_dl: Vec<f64>,
    /// [slot][u] DL power of the other macro cells on air in DL2, then DL1 when needed [mW].
    i_dl: Vec<f64>,
    /// [slot][u] SINR in the slots DL1, DL2, UL1, UL2 [linear] (see `user_sinrs`).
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

/// `associate` of every user into `sc.cell`, `sc.p_ul`, one candidate at a time over
/// contiguous rows (so that it vectorises), then the list of UAV users.
#[inline(always)]
fn associate_all(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) {
    let (n, nc) = (g.n_users, g.n_macro());
    sc.cell.clear();
    sc.cell.extend_from_slice(&g.best_macro);
    sc.p_ul.clear();
    sc.p_ul.extend_from_slice(&g.p_ul_macro_mw);
    sc.rsrp.clear();
    sc.rsrp.extend_from_slice(&g.rsrp_macro_mw);
    for (m, &k) in cand.iter().enumerate() {
        let rows = k * n..(k + 1) * n;
        let base = (nc + SECTORS * m) as u32;
        let cand_rows = g.rsrp_uav_mw[rows.clone()]
            .iter()
            .zip(&g.best_sector[rows.clone()])
            .zip(&g.p_ul_uav_mw[rows]);
        let best = sc.rsrp.iter_mut().zip(&mut sc.cell).zip(&mut sc.p_ul);
        for (((rsrp, cell), p_ul), ((&r, &s), &p)) in best.zip(cand_rows) {
            // Strictly greater: ties stay on the cell found first, as in `associate`.
            let better = r > *rsrp;
            *rsrp = if better { r } else { *rsrp };
            *cell = if better { base + s } else { *cell };
            *p_ul = if better { p } else { *p_ul };
        }
    }
    sc.uav_users.resize(n, 0);
    let mut len = 0;
    for (u, &c) in sc.cell.iter().enumerate() {
        sc.uav_users[len.min(n - 1)] = u as u32;
        len += (c >= nc as u32) as usize;
    }
    sc.uav_users.truncate(len);
}

/// Cell loads from the association, with each UAV's users booked on its donor.
#[inline(always)]
pub fn cell_load(g: &PhaseGains, cand: &[usize], cell: &[u32]) -> Load {
    let nc = g.n_macro();
    let mut l = Load {
        n_macro: [0; MAX_MACRO],
        n_uav: [0; UAV_CELLS],
        b: [0; UAVS],
        b_donor: [0; MAX_MACRO],
        share_bh: [0.0; MAX_MACRO],
        share_acc: [0.0; MAX_MACRO],
        share_uav: [0.0; UAV_CELLS],
    };
    // Four interleaved histograms over the cell index (macro cells, then UAV cells): no
    // branch, and neighbouring users do not wait on each other's increments.
    const CELLS: usize = MAX_MACRO + UAV_CELLS;
    let mut count = [[0u32; CELLS]; 4];
    for (i, &c) in cell.iter().enumerate() {
        count[i % 4][(c as usize).min(CELLS - 1)] += 1;
    }
    for c in 0..nc + UAV_CELLS {
        let n: u32 = count.iter().map(|h| h[c]).sum();
        if c < nc {
            l.n_macro[c] = n;
        } else {
            l.n_uav[c - nc] = n;
        }
    }
    for (m, &k) in cand.iter().enumerate() {
        l.b[m] = l.n_uav[SECTORS * m..SECTORS * (m + 1)].iter().sum();
        l.b_donor[g.donor[k] as usize] += l.b[m];
    }
    let inv = |n: u32| if n > 0 { 1.0 / n as f64 } else { 0.0 };
    for c in 0..nc {
        l.share_bh[c] = inv(l.n_macro[c] + l.b_donor[c]);
        l.share_acc[c] = inv(l.n_macro[c]);
    }
    for j in 0..UAV_CELLS {
        l.share_uav[j] = inv(l.n_uav[j]);
    }
    l
}

/// UL interference at every receiver: start from all users at their macro power (the
/// phase's totals), then move the UAV users — they leave UL1, change power in UL2, and at
/// their own UAV sector are no interference at all — and add the UAVs' UL1 backhaul. Only the
/// UAV users are visited, which is what keeps this cheap; the totals are f64 sums, so taking a
/// sector's own (strong) users back out of them loses nothing that matters. (The f32 twin in
/// `shaders/link.wgsl` sums a sector's interference directly instead: there the cancellation
/// would matter.)
#[inline(always)]
pub fn ul_interference(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load,
    q: &Silent,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> UlInterference {
    let nc = g.n_macro();
    let mut ui = UlInterference {
        i1: [0.0; MAX_MACRO],
        i2: [0.0; MAX_MACRO],
        i2_uav: [0.0; UAV_CELLS],
    };
    ui.i1[..nc].copy_from_slice(&g.ul_macro_users_mw);
    ui.i2[..nc].copy_from_slice(&g.ul_macro_users_mw);
    for &u in uav_users {
        let u = u as usize;
        // Take u out at its macro power everywhere, put it back where it never was (its own
        // best cell: the totals leave a cell's own users out), and add it at its UAV power in
        // UL2. Branch-free over contiguous gains, so the loop vectorises.
        let (pm, pu) = (g.p_ul_macro_mw[u], p_ul[u]);
        let gains = &g.g_um[u * nc..(u + 1) * nc];
        for ((i1, i2), gv) in ui.i1[..nc].iter_mut().zip(&mut ui.i2[..nc]).zip(gains) {
            *i1 -= pm * gv;
            *i2 += (pu - pm) * gv;
        }
        let b = g.best_macro[u] as usize;
        ui.i1[b] += pm * gains[b];
        ui.i2[b] += pm * gains[b];
    }
    if !cand.is_empty() {
        ui.i2_uav = ul_uav_sectors(g, cand, q, uav_users, cell, p_ul);
    }
    for (m, &k) in cand.iter().enumerate() {
        if load.b[m] == 0 {
            continue;
        }
        let d = g.donor[k] as usize;
        for v in (0..nc).filter(|v| *v != d) {
            ui.i1[v] += g.p_bh_ul_mw[k] * g.g_bh(k, v);
        }
    }
    ui
}

/// UL2 interference at the nine UAV sectors, 0 at those without users: the phase's total
/// at macro power, with each UAV user moved to its UAV power and taken out of its own
/// sector. All nine sums in one pass over the UAV users, over a fixed nine rows (the
/// sectors without users are computed too and dropped at the end).
#[inline(always)]
fn ul_uav_sectors(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> [f64; UAV_CELLS] {
    let (n, nc) = (g.n_users, g.n_macro());
    // Fewer than three UAVs (hand-made cases) borrow a real row for the missing sectors,
    // which are never on air.
    let row: [usize; UAV_CELLS] = std::array::from_fn(|j| match cand.get(j / SECTORS) {
        Some(k) => k * SECTORS + j % SECTORS,
        None => 0,
    });
    let mut i2: [f64; UAV_CELLS] = std::array::from_fn(|j| g.ul_sector_macro_mw[row[j]]);
    for &u in uav_users {
        let u = u as usize;
        let (pm, pu, own) = (g.p_ul_macro_mw[u], p_ul[u], cell[u] as usize - nc);
        for j in 0..UAV_CELLS {
            let gv = g.g_au[row[j] * n + u];
            i2[j] += if j == own { -pm * gv } else { (pu - pm) * gv };
        }
    }
    let mut out = [0.0; UAV_CELLS];
    for &(_, j) in &q.uav_on[..q.n_uav_on] {
        out[j] = i2[j];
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

/// DL2 gain sum at user `u` of the UAV sectors on air, less UAV cell `own` [linear].
#[inline(always)]
pub fn uav_dl_power(g: &PhaseGains, q: &Silent, u: usize, own: usize) -> f64 {
    let mut p = 0.0;
    for &(row, j) in &q.uav_on[..q.n_uav_on] {
        if j != own {
            p += g.g_au[row + u];
        }
    }
    p
}

/// `uav_dl_power` of every user with no cell left out, a row at a time (contiguous, so it
/// vectorises; same order of additions).
#[inline(always)]
fn uav_dl_power_all(g: &PhaseGains, q: &Silent, out: &mut Vec<f64>) {
    let n = g.n_users;
    out.clear();
    out.resize(n, 0.0);
    for &(row, _) in &q.uav_on[..q.n_uav_on] {
        for (p, gv) in out.iter_mut().zip(&g.g_au[row..row + n]) {
            *p += gv;
        }
    }
}

/// The DL power every user gets from the other macro cells on air [mW] (`macro_dl_power`
/// without the best cell) into `sc.i_dl`: the phase's total less the silent cells, one row
/// at a time; in DL2 always, in DL1 only when `with_dl1` (else the phase's DL1 applies).
#[inline(always)]
fn macro_dl_power_all(g: &PhaseGains, q: &Silent, with_dl1: bool, sc: &mut Scratch) {
    let (n, pm) = (g.n_users, g.consts.p_macro_mw);
    sc.i_dl.clear();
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

/// A macro user's SINR in DL2, UL1, UL2 [linear] (SPEC.md 7; DL1 is `s / (I_DL1 + N)`, see
/// `user_sinrs`) from its RSRP `s` [mW], the UL power its cell receives from it `rx` [mW],
/// its DL2 interference from the other macro cells `i_dl2` [mW] and `uav_dl` (its
/// `uav_dl_power`, no cell left out); `inv_den` = 1 / (share · (I + N)) of its cell in UL1 and
/// UL2 [1/mW], computed once per cell rather than divided per user.
#[inline(always)]
pub fn macro_user_sinrs(
    kc: &LinkConsts,
    s: f64,
    rx: f64,
    i_dl2: f64,
    uav_dl: f64,
    inv_den: [f64; 2],
) -> [f64; 3] {
    [
        s / (i_dl2 + kc.p_uav_mw * uav_dl + kc.noise_mw),
        rx * inv_den[0],
        rx * inv_den[1],
    ]
}

/// A UAV user's access SINR on UAV cell j, DL and UL [linear] (SPEC.md 7).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn uav_user_sinrs(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    load: &Load,
    ui: &UlInterference,
    u: usize,
    j: usize,
    p_ul: f64,
) -> [f64; 2] {
    let kc = &g.consts;
    let gain = g.g_au(cand[j / SECTORS], j % SECTORS, u);
    let i_dl = macro_dl_power(g, u, true, &q.access[..q.n_access])
        + kc.p_uav_mw * uav_dl_power(g, q, u, j);
    [
        kc.p_uav_mw * gain / (i_dl + kc.noise_mw),
        p_ul * gain / (load.share_uav[j] * (ui.i2_uav[j] + kc.noise_mw)),
    ]
}

/// Every user's SINRs into `sc.sinr`, slot-major (DL1, DL2, UL1, UL2), and their log2(1 +
/// SINR) into `sc.shannon` in one bulk pass. All users first go through the macro formula
/// (branch-free, so it vectorises); then the UAV users are overwritten with their access DL
/// in the DL2 row and access UL in the UL2 row (the slots they are served in); their DL1 and
/// UL1 entries keep finite macro values nobody reads.
#[inline(always)]
fn user_sinrs(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    load: &Load,
    ui: &UlInterference,
    sc: &mut Scratch,
) {
    let n = g.n_users;
    let cached = dl1_cached(g, q);
    uav_dl_power_all(g, q, &mut sc.uav_dl);
    macro_dl_power_all(g, q, !cached, sc);
    let n0 = g.consts.noise_mw;
    // A cell without users has share 0; only UAV users read it here, and they are
    // overwritten, so any finite value keeps the bulk log2 on its fast path.
    let inv = |share: f64, i: f64| {
        if share > 0.0 {
            1.0 / (share * (i + n0))
        } else {
            1.0
        }
    };
    let inv1: [f64; MAX_MACRO] = std::array::from_fn(|c| inv(load.share_bh[c], ui.i1[c]));
    let inv2: [f64; MAX_MACRO] = std::array::from_fn(|c| inv(load.share_acc[c], ui.i2[c]));
    sc.sinr.resize(4 * n, 0.0);
    let (dl1, rest) = sc.sinr.split_at_mut(n);
    let (dl2, rest) = rest.split_at_mut(n);
    let (ul1, ul2) = rest.split_at_mut(n);
    let (i_dl2, i_dl1) = sc.i_dl.split_at(n);
    if cached {
        dl1.copy_from_slice(&g.sinr_dl1_macro);
    } else {
        for ((x, &s), &i) in dl1.iter_mut().zip(&g.rsrp_macro_mw).zip(i_dl1) {
            *x = s / (i + n0);
        }
    }
    let (kc, top) = (&g.consts, MAX_MACRO - 1);
    let rows = dl2.iter_mut().zip(ul1.iter_mut().zip(ul2.iter_mut()));
    let user = (g.rsrp_macro_mw.iter().zip(&g.p_ul_macro_mw))
        .zip(g.g_best_macro.iter().zip(&g.best_macro))
        .zip(i_dl2.iter().zip(&sc.uav_dl));
    for ((dl2, (ul1, ul2)), (((&s, &p), (&gb, &c)), (&i2, &pu))) in rows.zip(user) {
        // `min` proves the index in bounds, which keeps the loop vectorisable.
        let c = (c as usize).min(top);
        [*dl2, *ul1, *ul2] = macro_user_sinrs(kc, s, p * gb, i2, pu, [inv1[c], inv2[c]]);
    }
    let nc = g.n_macro();
    for &u in &sc.uav_users {
        let u = u as usize;
        let j = sc.cell[u] as usize - nc;
        [dl2[u], ul2[u]] = uav_user_sinrs(g, cand, q, load, ui, u, j, sc.p_ul[u]);
    }
    sc.shannon.resize(4 * n, 0.0);
    let from = if cached {
        sc.shannon[..n].copy_from_slice(&g.shannon_dl1_macro);
        n
    } else {
        0
    };
    log2_1p_into(&sc.sinr[from..], &mut sc.shannon[from..]);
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

/// DL and UL rate of a user on UAV cell j [Mbps] from its access SINRs and their log2(1 +
/// SINR): min(access, backhaul per user), `DROPPED` when the access or the backhaul SINR is
/// below Υmin (SPEC.md 7).
#[inline]
pub fn uav_user_rates(
    g: &PhaseGains,
    load: &Load,
    bh: &Backhaul,
    j: usize,
    sinr: [f64; 2],
    shannon: [f64; 2],
) -> [f64; 2] {
    let kc = &g.consts;
    let access = kc.bandwidth_hz / 1e6 * load.share_uav[j];
    let per_user = 1e6 * load.b[j / SECTORS] as f64;
    let rate = |dir: usize, slot: usize, bh_sinr: f64, bh_rate: f64| {
        let se = truncate(kc, sinr[dir], shannon[dir], dir);
        let ok = sinr[dir] >= kc.drop_sinr && bh_sinr >= kc.drop_sinr;
        if ok {
            (kc.tdd[slot] * access * se).min(bh_rate / per_user)
        } else {
            DROPPED
        }
    };
    [
        rate(0, 1, bh.sinr_dl, bh.rate_dl),
        rate(1, 3, bh.sinr_ul, bh.rate_ul),
    ]
}

/// The four slot rows of a [slot][u] buffer, a user at a time.
#[inline(always)]
fn slot_rows(v: &[f64], n: usize) -> impl Iterator<Item = [f64; 4]> + '_ {
    let (a, r) = v.split_at(n);
    let (b, r) = r.split_at(n);
    let (c, d) = r.split_at(n);
    a.iter()
        .zip(b)
        .zip(c.iter().zip(d))
        .map(|((a, b), (c, d))| [*a, *b, *c, *d])
}

/// Every user's DL and UL rate into `sc.rate` [Mbps]: the macro formula for all (vectorised),
/// then the UAV users overwritten.
#[inline(always)]
fn user_rates(g: &PhaseGains, load: &Load, bh: &[Backhaul; UAVS], sc: &mut Scratch) {
    let n = g.n_users;
    sc.rate.resize(2 * n, 0.0);
    let (dl, ul) = sc.rate.split_at_mut(n);
    let top = MAX_MACRO - 1;
    let shares = |c: u32| {
        let c = (c as usize).min(top);
        [load.share_bh[c], load.share_acc[c]]
    };
    let user = slot_rows(&sc.sinr, n)
        .zip(slot_rows(&sc.shannon, n))
        .zip(&g.best_macro);
    for ((dl, ul), ((sinr, shannon), &c)) in dl.iter_mut().zip(ul.iter_mut()).zip(user) {
        [*dl, *ul] = macro_user_rates(&g.consts, shares(c), sinr, shannon);
    }
    let nc = g.n_macro();
    for &u in &sc.uav_users {
        let u = u as usize;
        let j = sc.cell[u] as usize - nc;
        // A UAV user's SINRs sit in the DL2 and UL2 rows (`user_sinrs`).
        let access = |v: &[f64]| [v[n + u], v[3 * n + u]];
        let (sinr, shannon) = (access(&sc.sinr), access(&sc.shannon));
        [dl[u], ul[u]] = uav_user_rates(g, load, &bh[j / SECTORS], j, sinr, shannon);
    }
}

/// Evaluates one placement: `cand[m]` is UAV m's global candidate index (an empty slice for
/// the reference cases without UAVs). Each step is one short pass over the users or cells.
///
/// Compiled for plain x86-64, AVX2 and AVX-512F, the widest the CPU has picked at run time
/// (`Simd::detect`): the passes are written for SIMD, and the baseline's SSE2 has a quarter
/// of AVX-512's width and no gathers. No build fuses multiply-adds, so all give the same bits.
pub fn evaluate(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    match Simd::detect() {
        // SAFETY: `detect` has checked the CPU for the build's instruction set.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { evaluate_avx512(g, cand, sc) },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { evaluate_avx2(g, cand, sc) },
        _ => evaluate_passes(g, cand, sc),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn evaluate_avx512(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(g, cand, sc)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn evaluate_avx2(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    evaluate_passes(g, cand, sc)
}

#[inline(always)]
fn evaluate_passes(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    associate_all(g, cand, sc);
    let load = cell_load(g, cand, &sc.cell);
    let q = silent_cells(g, cand, &load);
    let ui = ul_interference(g, cand, &load, &q, &sc.uav_users, &sc.cell, &sc.p_ul);
    let mut bh = [Backhaul::default(); UAVS];
    for (m, &k) in cand.iter().enumerate() {
        bh[m] = backhaul(g, &load, &ui, m, k);
    }
    user_sinrs(g, cand, &q, &load, &ui, sc);
    user_rates(g, &load, &bh, sc);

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
            let g = PhaseGains::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let mut sc = Scratch::default();
            for i in (0..p.len()).step_by(1009) {
                let cand = global_candidates(&p, i);
                let base = evaluate_passes(&g, &cand, &mut sc);
                assert_eq!(evaluate(&g, &cand, &mut sc), base, "placement {i}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: checked just above.
                    assert_eq!(unsafe { evaluate_avx2(&g, &cand, &mut sc) }, base);
                }
            }
        }
    }

    #[test]
    fn bulk_association_is_the_per_user_one() {
        let s = Scenario::paper();
        let p = Placements::new(&s);
        let g = PhaseGains::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
        let mut sc = Scratch::default();
        for i in (0..p.len()).step_by(997) {
            let cand = global_candidates(&p, i);
            associate_all(&g, &cand, &mut sc);
            let want: Vec<(u32, f64)> = (0..g.n_users).map(|u| associate(&g, &cand, u)).collect();
            let got: Vec<(u32, f64)> = sc.cell.iter().copied().zip(sc.p_ul.clone()).collect();
            assert_eq!(got, want, "placement {i}");
            let on_uav: Vec<u32> = (0..g.n_users as u32)
                .filter(|&u| want[u as usize].0 as usize >= g.n_macro())
                .collect();
            assert_eq!(sc.uav_users, on_uav, "placement {i}");
        }
    }
}
