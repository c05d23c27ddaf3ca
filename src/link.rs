//! One placement, end to end (SPEC.md 6-8): association, donors and activity, cell loads and
//! shares, SINR in the four IAB interference cases DL1/DL2/UL1/UL2, power control, drops,
//! rates with the backhaul bottleneck, and the KPIs.
//!
//! Twin: `shaders/link.wgsl` — same steps, same order, same function names. The CPU path is
//! the reference (f64).

use crate::gains::{LinkConsts, PhaseGains};
use crate::kpi::{KpiAccumulator, PlacementKpis};
use crate::layout::{SECTORS, SITES, UAVS};

/// Most macro cells a scenario can have on air.
pub const MAX_MACRO: usize = SITES * SECTORS;
/// UAV cells: three UAVs of three sectors.
pub const UAV_CELLS: usize = UAVS * SECTORS;

/// Per-thread buffers, reused across placements.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    /// [u] serving cell: macro index c < C, or C + 3·m + s for UAV m's sector s.
    cell: Vec<u32>,
    /// [u] UL transmit power towards the serving cell [mW].
    p_ul: Vec<f64>,
    /// KPI accumulators: all MC users, then R1..R3.
    acc: [KpiAccumulator; 1 + UAVS],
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
    let shannon = (1.0 + sinr).log2();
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

/// Cell loads from the association, with each UAV's users booked on its donor.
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
    for &c in cell {
        let c = c as usize;
        if c < nc {
            l.n_macro[c] += 1;
        } else {
            l.n_uav[c - nc] += 1;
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
pub fn ul_interference(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load,
    q: &Silent,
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
    let on = &q.uav_on[..q.n_uav_on];
    for &(row, j) in on {
        ui.i2_uav[j] = g.ul_sector_macro_mw[row / g.n_users];
    }
    for u in 0..g.n_users {
        if (cell[u] as usize) < nc {
            continue;
        }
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
        let own = cell[u] as usize - nc;
        for &(row, j) in on {
            let gv = g.g_au[row + u];
            ui.i2_uav[j] += if j == own { -pm * gv } else { (pu - pm) * gv };
        }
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

/// DL1 and UL1 backhaul of UAV `m` at candidate `k` (SPEC.md 7).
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

/// DL2 power at user `u` from the UAV sectors on air, less UAV cell `own` (UAV_CELLS for
/// none) [mW].
#[inline]
pub fn uav_dl_power(g: &PhaseGains, q: &Silent, u: usize, own: usize) -> f64 {
    let mut p = 0.0;
    for &(row, j) in &q.uav_on[..q.n_uav_on] {
        if j != own {
            p += g.g_au[row + u];
        }
    }
    g.consts.p_uav_mw * p
}

/// DL and UL rate of a macro user on cell c [bit/s], None when dropped (SPEC.md 7).
pub fn macro_user_rates(
    g: &PhaseGains,
    q: &Silent,
    load: &Load,
    ui: &UlInterference,
    u: usize,
    c: usize,
    p_ul: f64,
) -> (Option<f64>, Option<f64>) {
    let kc = &g.consts;
    let (w, n0) = (kc.bandwidth_hz, kc.noise_mw);
    let s = g.rsrp_macro_mw[u];
    let i_dl1 = macro_dl_power(g, u, false, &q.backhaul[..q.n_backhaul]);
    let i_dl2 =
        macro_dl_power(g, u, false, &q.access[..q.n_access]) + uav_dl_power(g, q, u, UAV_CELLS);
    let (sinr1, sinr2) = (s / (i_dl1 + n0), s / (i_dl2 + n0));
    let (share1, share2) = (load.share_bh[c], load.share_acc[c]);
    let dl = (sinr1.min(sinr2) >= kc.drop_sinr).then(|| {
        w * (kc.tdd[0] * share1 * spectral_efficiency(kc, sinr1, 0)
            + kc.tdd[1] * share2 * spectral_efficiency(kc, sinr2, 0))
    });
    let rx = p_ul * g.g_mu(c, u);
    let ul1 = rx / (share1 * (ui.i1[c] + n0));
    let ul2 = rx / (share2 * (ui.i2[c] + n0));
    let ul = (ul1.min(ul2) >= kc.drop_sinr).then(|| {
        w * (kc.tdd[2] * share1 * spectral_efficiency(kc, ul1, 1)
            + kc.tdd[3] * share2 * spectral_efficiency(kc, ul2, 1))
    });
    (dl, ul)
}

/// DL and UL rate of a user on UAV m's sector s [bit/s]: min(access, backhaul per user), None
/// when the access or the backhaul SINR is below Υmin (SPEC.md 7).
#[allow(clippy::too_many_arguments)]
pub fn uav_user_rates(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent,
    load: &Load,
    ui: &UlInterference,
    bh: &Backhaul,
    u: usize,
    j: usize,
    p_ul: f64,
) -> (Option<f64>, Option<f64>) {
    let kc = &g.consts;
    let (w, n0) = (kc.bandwidth_hz, kc.noise_mw);
    let (m, s) = (j / SECTORS, j % SECTORS);
    let k = cand[m];
    let gain = g.g_au(k, s, u);
    let i_dl = macro_dl_power(g, u, true, &q.access[..q.n_access]) + uav_dl_power(g, q, u, j);
    let sinr_dl = kc.p_uav_mw * gain / (i_dl + n0);
    let share = load.share_uav[j];
    let per_user = load.b[m] as f64;
    let dl = (sinr_dl >= kc.drop_sinr && bh.sinr_dl >= kc.drop_sinr).then(|| {
        (kc.tdd[1] * w * share * spectral_efficiency(kc, sinr_dl, 0)).min(bh.rate_dl / per_user)
    });
    let sinr_ul = p_ul * gain / (share * (ui.i2_uav[j] + n0));
    let ul = (sinr_ul >= kc.drop_sinr && bh.sinr_ul >= kc.drop_sinr).then(|| {
        (kc.tdd[3] * w * share * spectral_efficiency(kc, sinr_ul, 1)).min(bh.rate_ul / per_user)
    });
    (dl, ul)
}

/// Evaluates one placement: `cand[m]` is UAV m's global candidate index (an empty slice for
/// the reference cases without UAVs).
pub fn evaluate(g: &PhaseGains, cand: &[usize], sc: &mut Scratch) -> PlacementKpis {
    let n = g.n_users;
    sc.cell.resize(n, 0);
    sc.p_ul.resize(n, 0.0);
    for u in 0..n {
        (sc.cell[u], sc.p_ul[u]) = associate(g, cand, u);
    }
    let load = cell_load(g, cand, &sc.cell);
    let q = silent_cells(g, cand, &load);
    let ui = ul_interference(g, cand, &load, &q, &sc.cell, &sc.p_ul);
    let mut bh = [Backhaul::default(); UAVS];
    for (m, &k) in cand.iter().enumerate() {
        bh[m] = backhaul(g, &load, &ui, m, k);
    }
    sc.acc.iter_mut().for_each(KpiAccumulator::clear);
    let (mut sum_dl, mut sum_ul) = (0.0, 0.0);
    let nc = g.n_macro();
    for u in 0..n {
        let c = sc.cell[u] as usize;
        let (dl, ul) = if c < nc {
            macro_user_rates(g, &q, &load, &ui, u, c, sc.p_ul[u])
        } else {
            uav_user_rates(
                g,
                cand,
                &q,
                &load,
                &ui,
                &bh[(c - nc) / SECTORS],
                u,
                c - nc,
                sc.p_ul[u],
            )
        };
        let (dl, ul) = (dl.map(|r| r / 1e6), ul.map(|r| r / 1e6));
        sum_dl += dl.unwrap_or(0.0);
        sum_ul += ul.unwrap_or(0.0);
        let region = g.region[u] as usize;
        if region > 0 {
            sc.acc[0].push(dl, ul);
            sc.acc[region].push(dl, ul);
        }
    }
    let mut k = PlacementKpis {
        mc: sc.acc[0].finish(),
        region: [sc.acc[1].finish(), sc.acc[2].finish(), sc.acc[3].finish()],
        mean_dl_all: sum_dl / n as f64,
        mean_ul_all: sum_ul / n as f64,
        ..Default::default()
    };
    for (m, &kk) in cand.iter().enumerate() {
        k.bh_dl[m] = bh[m].rate_dl / 1e6;
        k.bh_ul[m] = bh[m].rate_ul / 1e6;
        k.donor[m] = g.macro_ids[g.donor[kk] as usize];
    }
    k
}
