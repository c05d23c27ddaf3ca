//! Per-phase sums of each UAV candidate as if it were the only UAV on air, and of pairs of
//! candidates (SPEC.md 6-7): what `link::ul_interference` starts a placement's cell loads and
//! UL interference from, so that it visits only the users two or three of the placement's
//! candidates can take (for `paper` about 37 of 500) instead of every UAV user (about 130).
//!
//! The GPU kernel does the same from f32 copies of these sums (`backend::gpu`'s
//! `kernel_sums`), summed again where the kernel's f32 comparison lets a candidate take other
//! users than the f64 one does.

use rayon::prelude::*;

use super::gains::{PhaseGains, MACRO_ROW, UAV_ROW};
use crate::layout::SECTORS;

/// The sums, in f64. Index names as in `gains`: `k` candidate, `s` sector, `c` macro cell.
#[derive(Debug, Clone, Default)]
pub struct CandidateSums {
    /// [k] the users candidate k can take (its biased RSRP above the best macro's, the
    /// comparison `link::associate` makes), ascending.
    pub takes: Vec<Vec<u32>>,
    /// [k·SECTORS + s] how many of them are on sector s (their best sector of k).
    pub n_alone: Vec<u32>,
    /// [k·MACRO_ROW + c] how many of them have c as best macro.
    pub n_alone_macro: Vec<u32>,
    /// [k·MACRO_ROW + c] the UL1 and UL2 change at macro c when they all move to k, as
    /// `link::ul_interference_per_user` moves a UAV user [mW] (padding 0).
    pub ul1_moves_mw: Vec<f64>,
    pub ul2_moves_mw: Vec<f64>,
    /// [k·SECTORS + s] UL2 at sector (k, s) with k the only UAV on air: every user outside
    /// the sector, k's users at their power towards k, the others at macro power [mW].
    pub ul_alone_mw: Vec<f64>,
    /// [(from·K + to)·SECTORS + s] the UL2 change at sector (to, s) when from's users move
    /// from macro power to their power towards from [mW]; 0 for from = to.
    pub ul_moves_mw: Vec<f64>,
    /// [a·K + b] for a < b: the users both can take, `overlap[start..start + len]` as
    /// [start, len].
    pub overlap_at: Vec<[u32; 2]>,
    pub overlap: Vec<u32>,
}

impl CandidateSums {
    /// The sums of every candidate of `g` (empty without candidates).
    pub fn new(g: &PhaseGains) -> Self {
        let n = g.n_users;
        let takes = |k: usize, u: usize| g.rsrp_uav_mw[k * n + u] > g.rsrp_macro_mw[u];
        Self::with_takes(g, takes_by(g, takes))
    }

    /// The sums for the users `takes[k]` (ascending) of each candidate k, a candidate per
    /// rayon task: n_cand² pairs of sums over a candidate's users are the bulk of it.
    pub fn with_takes(g: &PhaseGains, takes: Vec<Vec<u32>>) -> Self {
        let nk = g.n_cand;
        let rows: Vec<Rows> = (0..nk)
            .into_par_iter()
            .map(|k| Rows::new(g, &takes, k))
            .collect();
        let mut s = CandidateSums {
            overlap_at: vec![[0, 0]; nk * nk],
            ..Default::default()
        };
        for (k, r) in rows.into_iter().enumerate() {
            s.n_alone.extend(r.n_alone);
            s.n_alone_macro.extend(r.n_alone_macro);
            s.ul1_moves_mw.extend(r.ul1_moves_mw);
            s.ul2_moves_mw.extend(r.ul2_moves_mw);
            s.ul_alone_mw.extend(r.ul_alone_mw);
            s.ul_moves_mw.extend(r.ul_moves_mw);
            for (b, both) in (k + 1..nk).zip(r.overlap) {
                let start = s.overlap.len() as u32;
                s.overlap_at[k * nk + b] = [start, both.len() as u32];
                s.overlap.extend(both);
            }
        }
        s.takes = takes;
        s
    }

    /// The users candidates a and b (a ≠ b) can both take.
    #[inline(always)]
    pub fn overlap(&self, a: usize, b: usize) -> &[u32] {
        let nk = self.takes.len();
        let [start, len] = self.overlap_at[a.min(b) * nk + a.max(b)];
        &self.overlap[start as usize..(start + len) as usize]
    }

    /// `ul_moves_mw` of (from, to): one entry per sector of to.
    #[inline(always)]
    pub fn moves_at(&self, from: usize, to: usize) -> &[f64] {
        let nk = self.takes.len();
        &self.ul_moves_mw[(from * nk + to) * SECTORS..][..SECTORS]
    }
}

/// One candidate's part of `CandidateSums`: its rows of each field, and its overlap lists
/// with every later candidate.
struct Rows {
    n_alone: Vec<u32>,
    n_alone_macro: Vec<u32>,
    ul1_moves_mw: Vec<f64>,
    ul2_moves_mw: Vec<f64>,
    ul_alone_mw: Vec<f64>,
    ul_moves_mw: Vec<f64>,
    overlap: Vec<Vec<u32>>,
}

impl Rows {
    fn new(g: &PhaseGains, takes: &[Vec<u32>], k: usize) -> Self {
        let nk = g.n_cand;
        let mut r = Rows {
            n_alone: vec![0; SECTORS],
            n_alone_macro: vec![0; MACRO_ROW],
            ul1_moves_mw: vec![0.0; MACRO_ROW],
            ul2_moves_mw: vec![0.0; MACRO_ROW],
            ul_alone_mw: vec![0.0; SECTORS],
            ul_moves_mw: vec![0.0; nk * SECTORS],
            overlap: (k + 1..nk).map(|b| both(&takes[k], &takes[b])).collect(),
        };
        r.alone(g, &takes[k], k);
        r.moves(g, &takes[k], k);
        r
    }

    /// Candidate k's counts, macro moves and sector sums.
    fn alone(&mut self, g: &PhaseGains, takes: &[u32], k: usize) {
        let (n, nc) = (g.n_users, g.n_macro());
        let mut mine = vec![false; n];
        for &u in takes {
            let u = u as usize;
            mine[u] = true;
            let (b, pm, pu) = (
                g.best_macro[u] as usize,
                g.p_ul_macro_mw[u],
                g.p_ul_uav_mw[k * n + u],
            );
            self.n_alone[g.best_sector[k * n + u] as usize] += 1;
            self.n_alone_macro[b] += 1;
            for (c, gc) in g.g_um[u * MACRO_ROW..][..nc].iter().enumerate() {
                let (w1, w2) = if c == b { (0.0, pu) } else { (pm, pu - pm) };
                self.ul1_moves_mw[c] -= w1 * gc;
                self.ul2_moves_mw[c] += w2 * gc;
            }
        }
        for sec in 0..SECTORS {
            self.ul_alone_mw[sec] = (0..n)
                .map(|u| match mine[u] {
                    true if g.best_sector[k * n + u] as usize == sec => 0.0,
                    true => g.p_ul_uav_mw[k * n + u] * g.g_au(k, sec, u),
                    false => g.p_ul_macro_mw[u] * g.g_au(k, sec, u),
                })
                .sum();
        }
    }

    /// What from's users (`takes`) change at every other candidate's sectors: each user's
    /// row of `g_ua` (all candidates' sector gains, contiguous) weighted and added, in the
    /// users' order.
    fn moves(&mut self, g: &PhaseGains, takes: &[u32], from: usize) {
        let (n, nk) = (g.n_users, g.n_cand);
        let mut acc = vec![0.0; nk * UAV_ROW];
        for &u in takes {
            let u = u as usize;
            let w = g.p_ul_uav_mw[from * n + u] - g.p_ul_macro_mw[u];
            for (a, gain) in acc.iter_mut().zip(g.g_ua_user(u)) {
                *a += w * gain;
            }
        }
        for to in (0..nk).filter(|&to| to != from) {
            let row = &acc[to * UAV_ROW..][..SECTORS];
            self.ul_moves_mw[to * SECTORS..][..SECTORS].copy_from_slice(row);
        }
    }
}

/// [k] the users u of candidate k for which `takes(k, u)`, ascending.
pub fn takes_by(g: &PhaseGains, takes: impl Fn(usize, usize) -> bool) -> Vec<Vec<u32>> {
    (0..g.n_cand)
        .map(|k| {
            (0..g.n_users as u32)
                .filter(|&u| takes(k, u as usize))
                .collect()
        })
        .collect()
}

/// The users in both ascending lists, by merging.
fn both(a: &[u32], b: &[u32]) -> Vec<u32> {
    let (mut i, mut j, mut out) = (0, 0, Vec::new());
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                (i, j) = (i + 1, j + 1);
            }
        }
    }
    out
}
