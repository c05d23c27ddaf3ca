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
    /// Where the pairs of candidates of different UAVs sit in the two fields below.
    pub pairs: PairIndex,
    /// [pairs.at(from, to)·SECTORS + s] the UL2 change at sector (to, s) when from's users
    /// move from macro power to their power towards from [mW].
    pub ul_moves_mw: Vec<f64>,
    /// [pairs.at(a, b)] for a < b: the users both can take, `overlap[start..start + len]`
    /// as [start, len] ([0, 0] at b < a).
    pub overlap_at: Vec<[u32; 2]>,
    pub overlap: Vec<u32>,
}

/// The pairs of candidates that can share a placement, those of different UAVs: candidate k
/// of UAV m has a row over the other UAVs' candidates (n_cand − n_m of them, in candidate
/// order), the rows in candidate order. Two candidates of one UAV never meet, so they have
/// no room: the pair sums of K UAVs take n_cand² − Σ n_m² entries, none for one UAV.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairIndex {
    /// [k] the UAV of candidate k.
    uav: Vec<u32>,
    /// [m] UAV m's first candidate; [K] = n_cand.
    first: Vec<usize>,
    /// [k] start of candidate k's row.
    row: Vec<usize>,
}

impl PairIndex {
    /// The pairs of `counts[m]` candidates of each UAV m, UAV1's first.
    pub fn new(counts: &[usize]) -> Self {
        let nk: usize = counts.iter().sum();
        let mut p = PairIndex {
            first: vec![0],
            ..Default::default()
        };
        for (m, &n) in counts.iter().enumerate() {
            p.uav.extend(std::iter::repeat_n(m as u32, n));
            p.first.push(p.first[m] + n);
        }
        let mut start = 0;
        for &m in &p.uav {
            p.row.push(start);
            start += nk - counts[m as usize];
        }
        p.row.push(start);
        p
    }

    /// Number of (ordered) pairs.
    pub fn len(&self) -> usize {
        self.row.last().copied().unwrap_or(0)
    }

    /// Whether no two candidates can share a placement (one UAV, or none).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Start of UAV m's first candidate's row.
    pub fn uav_row(&self, m: usize) -> usize {
        self.row[self.first[m]]
    }

    /// Position of the pair (from, to), candidates of different UAVs.
    #[inline(always)]
    pub fn at(&self, from: usize, to: usize) -> usize {
        let m = self.uav[from] as usize;
        debug_assert_ne!(
            m, self.uav[to] as usize,
            "candidates {from} and {to} of one UAV"
        );
        let (lo, hi) = (self.first[m], self.first[m + 1]);
        self.row[from] + if to < lo { to } else { to - (hi - lo) }
    }

    /// The candidates of other UAVs than `from`'s, ascending: its row's columns in order.
    pub fn others(&self, from: usize) -> impl Iterator<Item = usize> {
        let m = self.uav[from] as usize;
        (0..self.first[m]).chain(self.first[m + 1]..self.uav.len())
    }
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
        debug_assert_eq!(g.uav_counts.iter().sum::<usize>(), nk);
        let pairs = PairIndex::new(&g.uav_counts);
        let rows: Vec<Rows> = (0..nk)
            .into_par_iter()
            .map(|k| Rows::new(g, &takes, &pairs, k))
            .collect();
        let mut s = CandidateSums {
            overlap_at: vec![[0, 0]; pairs.len()],
            ..Default::default()
        };
        for (k, r) in rows.into_iter().enumerate() {
            s.n_alone.extend(r.n_alone);
            s.n_alone_macro.extend(r.n_alone_macro);
            s.ul1_moves_mw.extend(r.ul1_moves_mw);
            s.ul2_moves_mw.extend(r.ul2_moves_mw);
            s.ul_alone_mw.extend(r.ul_alone_mw);
            s.ul_moves_mw.extend(r.ul_moves_mw);
            for (b, both) in later_others(&pairs, k).zip(r.overlap) {
                let start = s.overlap.len() as u32;
                s.overlap_at[pairs.at(k, b)] = [start, both.len() as u32];
                s.overlap.extend(both);
            }
        }
        s.takes = takes;
        s.pairs = pairs;
        s
    }

    /// The users candidates a and b (of different UAVs) can both take.
    #[inline(always)]
    pub fn overlap(&self, a: usize, b: usize) -> &[u32] {
        let [start, len] = self.overlap_at[self.pairs.at(a.min(b), a.max(b))];
        &self.overlap[start as usize..(start + len) as usize]
    }

    /// `ul_moves_mw` of (from, to), candidates of different UAVs: one entry per sector of to.
    #[inline(always)]
    pub fn moves_at(&self, from: usize, to: usize) -> &[f64] {
        &self.ul_moves_mw[self.pairs.at(from, to) * SECTORS..][..SECTORS]
    }
}

/// The candidates of other UAVs than k's after k, ascending: the pairs (k, b), k < b, that
/// hold an overlap list.
fn later_others(pairs: &PairIndex, k: usize) -> impl Iterator<Item = usize> + '_ {
    pairs.others(k).filter(move |&b| b > k)
}

/// One candidate's part of `CandidateSums`: its rows of each field, and its overlap lists
/// with every later candidate of another UAV.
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
    fn new(g: &PhaseGains, takes: &[Vec<u32>], pairs: &PairIndex, k: usize) -> Self {
        let others = pairs.others(k).count();
        let mut r = Rows {
            n_alone: vec![0; SECTORS],
            n_alone_macro: vec![0; MACRO_ROW],
            ul1_moves_mw: vec![0.0; MACRO_ROW],
            ul2_moves_mw: vec![0.0; MACRO_ROW],
            ul_alone_mw: vec![0.0; SECTORS],
            ul_moves_mw: vec![0.0; others * SECTORS],
            overlap: later_others(pairs, k)
                .map(|b| both(&takes[k], &takes[b]))
                .collect(),
        };
        r.alone(g, &takes[k], k);
        r.moves(g, &takes[k], pairs, k);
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

    /// What from's users (`takes`) change at the sectors of every candidate of another UAV:
    /// each user's row of `g_ua` (all candidates' sector gains, contiguous) weighted and
    /// added over those candidates, in the users' order.
    fn moves(&mut self, g: &PhaseGains, takes: &[u32], pairs: &PairIndex, from: usize) {
        let n = g.n_users;
        let m = pairs.uav[from] as usize;
        // The other UAVs' candidates are the two runs around from's UAV.
        let runs = [0..pairs.first[m], pairs.first[m + 1]..g.n_cand];
        let mut acc = vec![0.0; runs.iter().map(|r| r.len()).sum::<usize>() * UAV_ROW];
        for &u in takes {
            let u = u as usize;
            let w = g.p_ul_uav_mw[from * n + u] - g.p_ul_macro_mw[u];
            let (row, mut rest) = (g.g_ua_user(u), &mut acc[..]);
            for r in &runs {
                let (head, tail) = rest.split_at_mut(r.len() * UAV_ROW);
                for (a, gain) in head.iter_mut().zip(&row[r.start * UAV_ROW..]) {
                    *a += w * gain;
                }
                rest = tail;
            }
        }
        for (j, cell) in acc.chunks_exact(UAV_ROW).enumerate() {
            self.ul_moves_mw[j * SECTORS..][..SECTORS].copy_from_slice(&cell[..SECTORS]);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_of_different_uavs_are_numbered_once_each_and_one_uav_has_none() {
        // UAVs of 2, 3 and 1 candidates: rows of 4, 4, 3, 3, 3 and 5 others.
        let p = PairIndex::new(&[2, 3, 1]);
        assert_eq!(p.len(), 6 * 6 - (4 + 9 + 1));
        assert_eq!((p.at(0, 2), p.at(0, 5), p.at(1, 2)), (0, 3, 4));
        assert_eq!(
            (p.at(2, 0), p.at(2, 1), p.at(2, 5), p.at(3, 0)),
            (8, 9, 10, 11)
        );
        assert_eq!((p.at(5, 0), p.at(5, 4)), (17, 21));
        assert_eq!((p.uav_row(0), p.uav_row(1), p.uav_row(2)), (0, 8, 17));
        let mut seen: Vec<usize> = (0..6)
            .flat_map(|a| p.others(a).map(move |b| (a, b)))
            .map(|(a, b)| p.at(a, b))
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..p.len()).collect::<Vec<_>>());
        assert_eq!(p.others(3).collect::<Vec<_>>(), [0, 1, 5]);
        assert!(PairIndex::new(&[20_000]).is_empty());
    }
}
