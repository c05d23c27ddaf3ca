//! The per-thread buffers of `evaluate` (`Scratch`): every stage writes its rows here, so
//! that one placement allocates nothing once the buffers have grown to the phase's users.

use super::associate::Association;
use crate::kpi::KpiBuffers;
use crate::layout::{PerUav, MAX_UAVS, SECTORS};

/// Per-thread buffers, reused across placements. Rows are [u]-indexed so that the passes
/// over the users are straight loops the compiler vectorises.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    /// The association and the partial ones it is built from (see `associate_all`).
    pub(super) assoc: Association,
    /// The candidates of all UAVs but the last that `assoc.pair` holds, if it holds any.
    pub(super) pair_of: Option<PerUav<usize>>,
    /// The users attached to a UAV, ascending, listed only where a step needs them
    /// (`uav_users_of`): `ul_interference` does not.
    pub(super) uav_users: Vec<u32>,
    /// [u] `uav_dl_power` [linear].
    pub(super) uav_dl: Vec<f64>,
    /// [u] its partial sum over the sectors of all UAVs but the last, for users on
    /// `assoc.pair`'s cell and for users on the last UAV, kept while those candidates and
    /// their sectors' activity stay (`pair_dl_of`; see `uav_dl_power_all`).
    pub(super) pair_dl: [Vec<f64>; 2],
    pub(super) pair_dl_of: Option<[bool; (MAX_UAVS - 1) * SECTORS]>,
    /// [u] 0.0, the gain row of a sector off air; 0, a cell row that puts everyone on a
    /// macro cell.
    pub(super) zeros: Vec<f64>,
    pub(super) zero_cells: Vec<u32>,
    /// [slot][u] DL power of the other macro cells on air in DL2, then DL1 when needed [mW].
    pub(super) i_dl: Vec<f64>,
    /// [slot][u] SINR in the slots DL1, DL2, UL1, UL2 [linear] (see `user_sinrs`; the DL1
    /// row is left stale when the phase's DL1 applies).
    pub(super) sinr: Vec<f64>,
    /// [slot][u] log2(1 + SINR) of `sinr` [bit/s/Hz].
    pub(super) shannon: Vec<f64>,
    /// [dir][u] DL and UL rate [Mbps], `kpi::DROPPED` when dropped.
    pub(super) rate: Vec<f64>,
    pub(super) kpi: KpiBuffers,
}

impl Scratch {
    /// The last placement's association: [u] serving cell (macro index c < C, or C + 3·m + s
    /// for UAV m's sector s) and UL transmit power towards it [mW].
    pub fn association(&self) -> (&[u32], &[f64]) {
        (&self.assoc.now.cell, &self.assoc.now.p_ul)
    }

    /// The last placement's [u] DL and UL rates [Mbps], `kpi::DROPPED` where dropped.
    pub fn rates(&self) -> (&[f64], &[f64]) {
        self.rate.split_at(self.rate.len() / 2)
    }
}
