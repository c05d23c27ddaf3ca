//! Cells (SPEC.md 6-7): the users attached to each cell, each UAV's users booked on its
//! donor, the shares of the band that follow from those counts, and which cells are on air
//! in which slots (a cell transmits iff it has users; a donor also in the backhaul slots).

use crate::layout::{MAX_MACRO, MAX_UAVS, SECTORS, UAV_CELLS};
use crate::phase::gains::PhaseGains;

/// Users per cell (SPEC.md 6-7), counted at attachment (before drops), for up to `J` UAV
/// cells (`UAV_CELLS`, or the paper's 9 on the three-UAV path, `link::evaluate`).
#[derive(Debug, Clone, Copy)]
pub struct Load<const J: usize = UAV_CELLS> {
    /// n(c) of each macro cell.
    pub n_macro: [u32; MAX_MACRO],
    /// n(m, s) of each UAV sector.
    pub n_uav: [u32; J],
    /// Users attached to each UAV, all sectors (b_m).
    pub b: [u32; MAX_UAVS],
    /// b(d): users attached to the UAVs whose donor is macro d.
    pub b_donor: [u32; MAX_MACRO],
    /// A macro user's share of the band in the backhaul slots, 1/(n(c) + b(c)), and in the
    /// access slots, 1/n(c); a UAV user's, 1/n(m, s) (SPEC.md 7). Once per cell, not per user.
    pub share_bh: [f64; MAX_MACRO],
    pub share_acc: [f64; MAX_MACRO],
    pub share_uav: [f64; J],
}

impl<const J: usize> Load<J> {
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

/// Cell loads from the association (`cell`, and `uav_users` its users on UAV cells), with
/// each UAV's users booked on its donor: the phase's macro loads, less the UAV users.
#[inline(always)]
pub fn cell_load<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    cell: &[u32],
    uav_users: &[u32],
) -> Load<J> {
    let nc = g.n_macro();
    let mut l = empty_load();
    l.n_macro[..nc].copy_from_slice(&g.n_best_macro);
    for &u in uav_users {
        let u = u as usize;
        l.n_macro[(g.best_macro[u] as usize).min(MAX_MACRO - 1)] -= 1;
        l.n_uav[(cell[u] as usize - nc).min(J - 1)] += 1;
    }
    book_on_donors(g, cand, &mut l);
    l
}

/// `Load` from its cell counts: each UAV's users booked on its donor, and the shares.
#[inline(always)]
pub(super) fn book_on_donors<const J: usize>(g: &PhaseGains, cand: &[usize], l: &mut Load<J>) {
    for (m, &k) in cand.iter().enumerate() {
        l.b[m] = l.n_uav[SECTORS * m..SECTORS * (m + 1)].iter().sum();
        l.b_donor[g.donor[k] as usize] += l.b[m];
    }
    let inv = |n: u32| if n > 0 { 1.0 / n as f64 } else { 0.0 };
    for c in 0..g.n_macro() {
        l.share_bh[c] = inv(l.n_macro[c] + l.b_donor[c]);
        l.share_acc[c] = inv(l.n_macro[c]);
    }
    // Every cell, those of absent UAVs too (no users, share 0): a fixed trip count.
    for j in 0..J {
        l.share_uav[j] = inv(l.n_uav[j]);
    }
}

/// A `Load` with no user counted anywhere.
#[inline]
pub(super) fn empty_load<const J: usize>() -> Load<J> {
    Load {
        n_macro: [0; MAX_MACRO],
        n_uav: [0; J],
        b: [0; MAX_UAVS],
        b_donor: [0; MAX_MACRO],
        share_bh: [0.0; MAX_MACRO],
        share_acc: [0.0; MAX_MACRO],
        share_uav: [0.0; J],
    }
}

/// Cells that are silent in a slot of one placement, listed once so that the per-user sums
/// touch only them (usually none).
#[derive(Debug, Clone, Copy)]
pub struct Silent<const J: usize = UAV_CELLS> {
    /// Macro cells without users and without backhaul load (silent in DL1).
    pub backhaul: [u32; MAX_MACRO],
    pub n_backhaul: usize,
    /// Macro cells without users (silent in DL2).
    pub access: [u32; MAX_MACRO],
    pub n_access: usize,
    /// UAV sectors with users, as (offset of the sector's row in `g_au`, UAV cell j).
    pub uav_on: [(usize, usize); J],
    pub n_uav_on: usize,
    /// [j] whether UAV cell j has users.
    pub on: [bool; J],
}

/// The silent macro cells and the UAV sectors on air of a placement.
#[inline(always)]
pub fn silent_cells<const J: usize>(g: &PhaseGains, cand: &[usize], load: &Load<J>) -> Silent<J> {
    let mut q = Silent {
        backhaul: [0; MAX_MACRO],
        n_backhaul: 0,
        access: [0; MAX_MACRO],
        n_access: 0,
        uav_on: [(0, 0); J],
        n_uav_on: 0,
        on: [false; J],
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
