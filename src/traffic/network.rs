//! One placement's radio network as the slot simulation reads it (docs/TRAFFIC.md §T3): plain
//! gain matrices and the full-load association and drops, whatever built them — a phase's
//! gains (`Network::of_placement`) or a hand-made case (the tests).

use crate::layout::SECTORS;
use crate::link::Scratch;
use crate::phase::gains::{LinkConsts, PhaseGains};

/// The network of one placement: C macro cells (cells 0..C), then UAV m's sector s as cell
/// C + 3·m + s.
#[derive(Debug, Clone)]
pub struct Network {
    /// Noise, bandwidth, Υmin, rate model (`tdd` is not read: the slots are the fractions).
    pub consts: LinkConsts,
    /// Macro cells C.
    pub n_macro: usize,
    /// [cell] DL transmit power [mW].
    pub p_tx_mw: Vec<f64>,
    /// [cell][u] channel gain between a cell and a user, both ways [linear].
    pub gain: Vec<f64>,
    /// [u] serving cell (SPEC.md 6, at full load as today).
    pub cell: Vec<u32>,
    /// [u] UL transmit power towards the serving cell [mW].
    pub p_ul_mw: Vec<f64>,
    /// [dir][u] dropped in DL (0) or UL (1) by SPEC.md 7's rule at full load.
    pub dropped: [Vec<bool>; 2],
    /// Each UAV's backhaul, UAV 1 first.
    pub uavs: Vec<UavBackhaul>,
}

/// The backhaul of one UAV (SPEC.md 5-6).
#[derive(Debug, Clone)]
pub struct UavBackhaul {
    /// Donor macro cell (an index below C).
    pub donor: usize,
    /// [c] gain between the UAV's backhaul sector and macro cell c [linear].
    pub g_bh: Vec<f64>,
    /// UL backhaul transmit power [mW].
    pub p_ul_mw: f64,
}

impl Network {
    /// Users.
    pub fn n_users(&self) -> usize {
        self.cell.len()
    }

    /// Cells, macro and UAV sectors.
    pub fn n_cells(&self) -> usize {
        self.p_tx_mw.len()
    }

    /// Gain between `cell` and user `u` [linear].
    #[inline]
    pub fn g(&self, cell: usize, u: usize) -> f64 {
        self.gain[cell * self.n_users() + u]
    }

    /// The UAV whose sector `cell` is, None for a macro cell.
    #[inline]
    pub fn uav_of(&self, cell: usize) -> Option<usize> {
        cell.checked_sub(self.n_macro).map(|j| j / SECTORS)
    }

    /// The network of placement `cand` of a phase, from its gains `g` and the scratch `sc`
    /// in which `link::evaluate` has just evaluated the same placement at full load (its
    /// association and its drops: SPEC.md 6-7 as today).
    pub fn of_placement(g: &PhaseGains, cand: &[usize], sc: &Scratch) -> Network {
        let (n, nc, kc) = (g.n_users, g.n_macro(), g.consts);
        let cells = nc + SECTORS * cand.len();
        let mut gain = Vec::with_capacity(cells * n);
        gain.extend_from_slice(&g.g_mu[..nc * n]);
        for &k in cand {
            gain.extend_from_slice(&g.g_au[k * SECTORS * n..][..SECTORS * n]);
        }
        let mut p_tx_mw = vec![kc.p_macro_mw; nc];
        p_tx_mw.resize(cells, kc.p_uav_mw);
        let (cell, p_ul) = sc.association();
        let (dl, ul) = sc.rates();
        let uavs = cand
            .iter()
            .map(|&k| UavBackhaul {
                donor: g.donor[k] as usize,
                g_bh: (0..nc).map(|c| g.g_bh(k, c)).collect(),
                p_ul_mw: g.p_bh_ul_mw[k],
            })
            .collect();
        Network {
            consts: kc,
            n_macro: nc,
            p_tx_mw,
            gain,
            cell: cell.to_vec(),
            p_ul_mw: p_ul.to_vec(),
            dropped: [dl, ul].map(|r| r.iter().map(|&x| x < 0.0).collect()),
            uavs,
        }
    }
}
