//! The per-phase inputs of the `evaluate` kernel: f32 casts of `PhaseGains` and of the
//! candidates' sums, in the order the kernel visits the users, and the constant part of
//! `Params`.

use std::borrow::Cow;

use bytemuck::Zeroable;

use super::shaders;
use super::types::{GpuCand, GpuCandUser, GpuPair, GpuUser, Params, MACRO_ROWS, UAV_ROWS};
use crate::error::{Error, Result};
use crate::layout::{MAX_MACRO, SECTORS};
use crate::phase::cand_sums::{takes_by, CandidateSums, PairIndex};
use crate::phase::gains::{PhaseGains, MACRO_ROW};
use crate::phase::Phase;
use crate::placement::Placements;

/// The f32 buffers of one phase and the constant part of `Params`.
pub(super) struct PhaseInputs {
    pub(super) params: Params,
    /// f32 slots of scratch per invocation (`Params::scratch_stride`).
    pub(super) scratch_stride: usize,
    /// Whether the MC users' rates fit in private memory (`shaders::private_rates`).
    pub(super) private_rates: bool,
    pub(super) users: Vec<GpuUser>,
    /// `PhaseGains::g_um` in visiting order, MACRO_ROWS vec4 rows per user.
    pub(super) g_um: Vec<[f32; 4]>,
    pub(super) cand_users: Vec<GpuCandUser>,
    pub(super) cands: Vec<GpuCand>,
    pub(super) pairs: Vec<GpuPair>,
    /// The users two candidates of different UAVs can both take (`GpuPair::overlap`).
    pub(super) overlap: Vec<u32>,
}

impl PhaseInputs {
    /// The inputs of phase `ph` for placements `p`; refuses what the kernel cannot index.
    pub(super) fn new(ph: &Phase, p: &Placements) -> Result<Self> {
        let g = &ph.gains;
        let (n, nc, nk) = (g.n_users, g.n_macro(), g.n_cand);
        if nc > MAX_MACRO || nk == 0 || p.all().len() != nk {
            return Err(Error::Gpu(format!(
                "the GPU evaluates placements of the disaster case: got {nc} macro cells and {nk} candidates for {} placements",
                p.len()
            )));
        }
        if p.len() > u32::MAX as usize || nk * n > u32::MAX as usize {
            return Err(Error::Gpu("the scenario exceeds 32-bit indices".into()));
        }
        let sums = kernel_sums(ph);
        if sums.pairs.len() > u32::MAX as usize {
            return Err(Error::Gpu("the scenario exceeds 32-bit indices".into()));
        }
        let order = visit_order(g, &sums.takes);
        let params = params(g, p, &sums.pairs, order.n_takeable);
        let (pairs, overlap) = gpu_pairs(g, &sums, &order);
        Ok(PhaseInputs {
            params,
            scratch_stride: params.scratch_stride as usize,
            private_rates: shaders::private_rates(params.n_mc as usize),
            users: order.users.iter().map(|&u| gpu_user(g, u)).collect(),
            g_um: order
                .users
                .iter()
                .flat_map(|&u| g.g_um[u * MACRO_ROW..][..MACRO_ROW].chunks_exact(4))
                .map(|c| std::array::from_fn(|l| c[l] as f32))
                .collect(),
            cand_users: gpu_cand_users(g, &order),
            cands: (0..nk).map(|k| gpu_cand(g, &sums, k)).collect(),
            pairs,
            overlap,
        })
    }
}

/// A per-UAV value of `Params` in rows of four (0 where `f` gives none).
fn uav_rows(f: impl Fn(usize) -> Option<usize>) -> [[u32; 4]; UAV_ROWS] {
    std::array::from_fn(|r| std::array::from_fn(|l| f(4 * r + l).unwrap_or(0) as u32))
}

/// The constant part of `Params` (`first` and `n_placements` are the dispatch's).
fn params(g: &PhaseGains, p: &Placements, pairs: &PairIndex, n_takeable: usize) -> Params {
    let kc = &g.consts;
    // The MC users come first, in `g.mc`'s order, so its regions are the segments.
    let start = g.mc.start.map(|x| x as u32);
    let seg_start = [start[0], start[1], start[2], 0];
    let seg_len = [
        start[1] - start[0],
        start[2] - start[1],
        start[3] - start[2],
        start[3],
    ];
    let counts = p.counts();
    let rows = |v: &[f64]| -> [[f32; 4]; MACRO_ROWS] {
        std::array::from_fn(|r| {
            std::array::from_fn(|l| v.get(4 * r + l).map_or(0.0, |x| *x as f32))
        })
    };
    // f32 slots of scratch per invocation: none when the rates stay in private memory.
    let scratch_stride = if shaders::private_rates(seg_len[3] as usize) {
        0
    } else {
        2 * seg_len[3]
    };
    let mut n_best_macro = [[0u32; 4]; MACRO_ROWS];
    for &b in &g.best_macro {
        n_best_macro[b as usize / 4][b as usize % 4] += 1;
    }
    Params {
        n_users: g.n_users as u32,
        n_macro: g.n_macro() as u32,
        n_cand: g.n_cand as u32,
        n_placements: 0,
        first: 0,
        scratch_stride,
        n_mc: seg_len[3],
        truncated: kc.truncated as u32,
        canary_len: 2,
        n_takeable: n_takeable as u32,
        _pad: [0; 2],
        counts: uav_rows(|m| counts.get(m).copied()),
        offsets: uav_rows(|m| (m < p.uavs()).then(|| p.offset(m))),
        pair_rows: uav_rows(|m| (m < p.uavs()).then(|| pairs.uav_row(m))),
        seg_start,
        seg_len,
        power: [kc.p_macro_mw, kc.p_uav_mw, kc.noise_mw, kc.drop_sinr].map(|x| x as f32),
        tdd: kc.tdd.map(|x| x as f32),
        band: [kc.bandwidth_hz as f32, 0.0, 0.0, 0.0],
        trunc_att_min: truncation_rows(kc).0,
        trunc_max: truncation_rows(kc).1,
        ul_macro_users: rows(&g.ul_macro_users_mw),
        macro_ids: std::array::from_fn(|r| {
            std::array::from_fn(|l| g.macro_ids.get(4 * r + l).copied().unwrap_or(0))
        }),
        n_best_macro,
    }
}

/// User u's rows (`GpuUser`).
fn gpu_user(g: &PhaseGains, u: usize) -> GpuUser {
    let b = g.best_macro[u];
    let rx = g.p_ul_macro_mw[u] * g.g_mu(b as usize, u);
    let [rsrp, other, p_ul] = [
        g.rsrp_macro_mw[u],
        g.dl_other_macro_mw[u],
        g.p_ul_macro_mw[u],
    ]
    .map(|x| x as f32);
    GpuUser {
        on_macro: [rsrp.to_bits(), p_ul.to_bits(), b, 0],
        rates: [rsrp.to_bits(), other.to_bits(), (rx as f32).to_bits(), b],
    }
}

/// Every (candidate, user) row (`GpuCandUser`), candidate-major, the users in visiting order.
fn gpu_cand_users(g: &PhaseGains, order: &VisitOrder) -> Vec<GpuCandUser> {
    let n = g.n_users;
    let mut cand_users = Vec::with_capacity(g.n_cand * n);
    for k in 0..g.n_cand {
        for &u in &order.users {
            let best = g.best_sector[k * n + u];
            let gain: [f32; SECTORS] = std::array::from_fn(|s| g.g_au(k, s, u) as f32);
            cand_users.push(GpuCandUser {
                gain_rsrp: [gain[0], gain[1], gain[2], rsrp_uav_f32(g, k, u)],
                winner: [(g.p_ul_uav_mw[k * n + u] as f32).to_bits(), best],
                _pad: [0; 2],
            });
        }
    }
    cand_users
}

/// The biased RSRP `link::associate` compares (`PhaseGains::rsrp_uav_mw`) [mW], rounded once,
/// so that the kernel compares the numbers the CPU does.
fn rsrp_uav_f32(g: &PhaseGains, k: usize, u: usize) -> f32 {
    g.rsrp_uav_mw[k * g.n_users + u] as f32
}

/// The candidates' sums for the users the kernel's f32 comparison lets each candidate take
/// (`takes_user`): the phase's own where that comparison agrees with the f64 one for every
/// candidate and user (nearly always), else summed again.
fn kernel_sums(ph: &Phase) -> Cow<'_, CandidateSums> {
    let g = &ph.gains;
    let takes = takes_by(g, |k, u| takes_user(g, k, u));
    if takes == ph.sums.takes {
        Cow::Borrowed(&ph.sums)
    } else {
        Cow::Owned(CandidateSums::with_takes(g, takes))
    }
}

/// Candidate k's row of the sums in f32 (`GpuCand`).
fn gpu_cand(g: &PhaseGains, cs: &CandidateSums, k: usize) -> GpuCand {
    let mut c = GpuCand::zeroed();
    for s in 0..SECTORS {
        c.n_alone[s] = cs.n_alone[k * SECTORS + s];
        c.ul_alone_mw[s] = cs.ul_alone_mw[k * SECTORS + s] as f32;
    }
    for v in 0..g.n_macro() {
        let (r, l) = (v / 4, v % 4);
        c.n_alone_macro[r][l] = cs.n_alone_macro[k * MACRO_ROW + v];
        c.ul1_moves_mw[r][l] = cs.ul1_moves_mw[k * MACRO_ROW + v] as f32;
        c.ul2_moves_mw[r][l] = cs.ul2_moves_mw[k * MACRO_ROW + v] as f32;
        c.g_bh[r][l] = g.g_bh(k, v) as f32;
    }
    c.donor = g.donor[k];
    c.p_bh_ul_mw = g.p_bh_ul_mw[k] as f32;
    c
}

/// Every (from, to) pair of candidates of different UAVs in f32 (`GpuPair`), at
/// `cs.pairs.at(from, to)`, and the users both can take as positions in visiting order
/// (listed once, where from's UAV is first).
fn gpu_pairs(g: &PhaseGains, cs: &CandidateSums, order: &VisitOrder) -> (Vec<GpuPair>, Vec<u32>) {
    let mut position = vec![0u32; g.n_users];
    for (i, &u) in order.users.iter().enumerate() {
        position[u] = i as u32;
    }
    let mut pairs = vec![GpuPair::zeroed(); cs.pairs.len()];
    let mut overlap = Vec::new();
    for from in 0..g.n_cand {
        for to in cs.pairs.others(from) {
            let pair = &mut pairs[cs.pairs.at(from, to)];
            for (s, d) in cs.moves_at(from, to).iter().enumerate() {
                pair.ul_moves_mw[s] = *d as f32;
            }
            // Candidates are numbered UAV by UAV: from's UAV is first iff from < to.
            if from < to {
                let start = overlap.len();
                overlap.extend(cs.overlap(from, to).iter().map(|&u| position[u as usize]));
                overlap[start..].sort_unstable();
                pair.overlap = [start as u32, (overlap.len() - start) as u32];
            }
        }
    }
    // One UAV has no pairs; a binding holds at least one struct (never read then).
    if pairs.is_empty() {
        pairs.push(GpuPair::zeroed());
    }
    (pairs, overlap)
}

/// Whether candidate k's biased RSRP beats the macro's for user u, in the f32 the kernel
/// compares.
fn takes_user(g: &PhaseGains, k: usize, u: usize) -> bool {
    rsrp_uav_f32(g, k, u) > g.rsrp_macro_mw[u] as f32
}

/// The order the kernel visits the users in (shaders/link/mod.wgsl): the MC users region by
/// region, then the others that some candidate can take (in some list of `takes`, the
/// kernel's `kernel_sums`), then those none can take, which are never on a UAV.
struct VisitOrder {
    /// Original user indices in visiting order.
    users: Vec<usize>,
    /// The MC users and those some candidate can take, the users before the rest.
    n_takeable: usize,
}

fn visit_order(g: &PhaseGains, takes: &[Vec<u32>]) -> VisitOrder {
    let n = g.n_users;
    let mut can_take = vec![false; n];
    for &u in takes.iter().flatten() {
        can_take[u as usize] = true;
    }
    let takeable = |u: usize| can_take[u];
    let mut users: Vec<usize> = g.mc.users.iter().map(|&u| u as usize).collect();
    let (mut can, mut never): (Vec<usize>, Vec<usize>) = (0..n)
        .filter(|&u| g.region[u] == 0)
        .partition(|&u| takeable(u));
    users.append(&mut can);
    let n_takeable = users.len();
    users.append(&mut never);
    VisitOrder { users, n_takeable }
}

/// The truncated-Shannon parameters of both directions as the kernels' uniforms hold them:
/// (attenuation DL, UL, minimum SINR DL, UL) and (maximum efficiency DL, UL, 0, 0), in f32.
pub(super) fn truncation_rows(kc: &crate::phase::gains::LinkConsts) -> ([f32; 4], [f32; 4]) {
    let att_min = [
        kc.trunc_att[0],
        kc.trunc_att[1],
        kc.trunc_min_sinr[0],
        kc.trunc_min_sinr[1],
    ];
    let max = [kc.trunc_max[0], kc.trunc_max[1], 0.0, 0.0];
    (att_min.map(|x| x as f32), max.map(|x| x as f32))
}
