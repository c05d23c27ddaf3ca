//! `#[repr(C)]` Pod structs shared with the shaders: the twins of shaders/types.wgsl, same
//! names, same field order. Only 4-byte scalars and `[_; 4]` rows appear, so the Rust layout
//! equals WGSL's storage layout without hidden padding (`Pod` refuses padding); the uniform
//! structs use 16-byte rows because WGSL uniform arrays need a 16-byte stride. A naga test
//! (tests/gpu/gpu.rs) checks each WGSL struct's size and fields' offsets against
//! its twin's.

use bytemuck::{Pod, Zeroable};

use crate::kpi::Kpis;
use crate::layout::{MAX_UAVS, REGIONS};
use crate::phase::gains::MACRO_ROW;

/// vec4 rows of the per-UAV arrays of `Params` (`MAX_UAVS` lanes).
pub const UAV_ROWS: usize = MAX_UAVS / 4;
const _: () = assert!(4 * UAV_ROWS == MAX_UAVS);

/// vec4 rows of the per-macro-cell arrays (`MACRO_ROW` lanes, MAX_MACRO of them used).
pub const MACRO_ROWS: usize = MACRO_ROW / 4;
const _: () = assert!(4 * MACRO_ROWS == MACRO_ROW);
/// KPIs of one group, in `Kpis::NAMES` order.
pub const KPIS: usize = Kpis::NAMES.len();

/// Uniform of the `evaluate` kernel: one dispatch's chunk and the phase constants.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Params {
    pub n_users: u32,
    pub n_macro: u32,
    pub n_cand: u32,
    /// Placements in this dispatch.
    pub n_placements: u32,
    /// Placement index of the dispatch's first invocation.
    pub first: u32,
    /// f32 slots of scratch per invocation: served DL rates then served UL rates of MC users.
    pub scratch_stride: u32,
    /// Number of MC users (all regions).
    pub n_mc: u32,
    /// Rate model: 0 Shannon, 1 truncated.
    pub truncated: u32,
    /// Trip count of the kernel's last loop, which proves that the adapter cut no loop short
    /// (`canary` in shaders/link/mod.wgsl); 2.
    pub canary_len: u32,
    /// The MC users and the others some candidate can take (the users after them are never
    /// on a UAV).
    pub n_takeable: u32,
    pub _pad: [u32; 2],
    /// Candidates per UAV, UAV m at row m/4, lane m%4 (0 beyond the scenario's UAVs).
    pub counts: [[u32; 4]; UAV_ROWS],
    /// Offset of each UAV's candidates in the global candidate list, as `counts`.
    pub offsets: [[u32; 4]; UAV_ROWS],
    /// Where UAV m's first candidate's row of `GpuPair`s starts (`cand_sums::PairIndex`),
    /// as `counts`.
    pub pair_rows: [[u32; 4]; UAV_ROWS],
    /// Start of region R1..R3's segment in each half of an invocation's scratch (w unused).
    pub seg_start: [u32; 4],
    /// MC users of R1..R3 (w = all MC users).
    pub seg_len: [u32; 4],
    /// p_macro_mw, p_uav_mw, noise_mw, drop_sinr.
    pub power: [f32; 4],
    /// Time fractions DL1, DL2, UL1, UL2.
    pub tdd: [f32; 4],
    /// bandwidth_hz, 0, 0, 0.
    pub band: [f32; 4],
    /// Truncated Shannon: attenuation DL, UL, SINR floor DL, UL [linear].
    pub trunc_att_min: [f32; 4],
    /// Truncated Shannon: cap DL, UL, 0, 0.
    pub trunc_max: [f32; 4],
    /// ul_macro_users_mw[c] at row c/4, lane c%4.
    pub ul_macro_users: [[f32; 4]; MACRO_ROWS],
    /// Global id of macro cell c at row c/4, lane c%4.
    pub macro_ids: [[u32; 4]; MACRO_ROWS],
    /// Users per best macro cell c (all users), at row c/4, lane c%4.
    pub n_best_macro: [[u32; 4]; MACRO_ROWS],
}

/// Per-user, placement-independent data, in the order the kernel visits the users (see
/// `PhaseInputs`): one 16-byte row per use (`on_macro` for the users the kernel takes back
/// out of a candidate's sums, `rates` for the rate passes), so that a use loads a user once.
/// The rows are u32 with the f32 values as bits, so that the cell index never passes through
/// a float (an adapter could flush it as a denormal).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuUser {
    /// rsrp_macro_mw, p_ul_macro_mw [mW] (f32 bits), best_macro, 0.
    pub on_macro: [u32; 4],
    /// rsrp_macro_mw, dl_other_macro_mw, the UL power its best macro cell receives from it at
    /// macro power (p_ul_macro_mw · g_mu) [mW] (f32 bits), best_macro.
    pub rates: [u32; 4],
}

/// One (candidate, user) pair. The three sector gains and the biased RSRP share a 16-byte
/// row, so that one load serves the association and both interference sums; the UL power
/// and best sector are read only for the UAV that wins.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuCandUser {
    /// g_au of sectors 0..2 [linear]; the biased RSRP of the best sector [mW], computed in
    /// f64 exactly like `link::associate` so that the association compares the same numbers.
    pub gain_rsrp: [f32; 4],
    /// p_ul_uav_mw [mW] (f32 bits), best_sector.
    pub winner: [u32; 2],
    pub _pad: [u32; 2],
}

/// One UAV candidate, and its sums as if it were the only UAV on air: every user it would
/// take (biased RSRP above the macro's, in the f32 the kernel compares) attached to it. The
/// kernel starts a placement from its three candidates' sums and corrects them for the users
/// two or three of them can take (`GpuPair`). Summed in f64.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuCand {
    /// UL2 power at sectors 0..2 from every user outside the sector, its own users at their
    /// UAV power, the others at macro power [mW]; lane 3 unused.
    pub ul_alone_mw: [f32; 4],
    /// Its users per best sector (lane 3: 0).
    pub n_alone: [u32; 4],
    pub donor: u32,
    pub p_bh_ul_mw: f32,
    pub _pad: [u32; 2],
    /// Its users per best macro cell c, at row c/4, lane c%4.
    pub n_alone_macro: [[u32; 4]; MACRO_ROWS],
    /// UL1 and UL2 at macro cell c (row c/4, lane c%4): what its users change by moving from
    /// macro to UAV power (`link::ul_interference`) [mW].
    pub ul1_moves_mw: [[f32; 4]; MACRO_ROWS],
    pub ul2_moves_mw: [[f32; 4]; MACRO_ROWS],
    /// g_bh to macro cell c, at row c/4, lane c%4 [linear].
    pub g_bh: [[f32; 4]; MACRO_ROWS],
}

/// Two candidates of different UAVs, at `from` · n_cand + `to`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuPair {
    /// UL2 change at `to`'s sectors 0..2 when `from`'s users (`GpuCand`) move from macro
    /// to their UAV power [mW]; lane 3 unused.
    pub ul_moves_mw: [f32; 4],
    /// Start and length, in the `overlap` list, of the users both can take (where `from`'s
    /// UAV comes before `to`'s; 0, 0 otherwise).
    pub overlap: [u32; 2],
    pub _pad: [u32; 2],
}

/// Every column of `PlacementKpis` of one placement, in f32 (Kpis in `Kpis::NAMES` order).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuKpis {
    pub mc: [f32; KPIS],
    /// The MC regions R1..R3.
    pub region: [[f32; KPIS]; REGIONS],
    /// Per UAV, the scenario's first and 0 beyond.
    pub bh_dl: [f32; MAX_UAVS],
    pub bh_ul: [f32; MAX_UAVS],
    pub donor: [u32; MAX_UAVS],
    pub mean_dl_all: f32,
    pub mean_ul_all: f32,
    /// 1 when every loop of the invocation ran to its end.
    pub complete: u32,
}

/// Uniform of the `links` kernel.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LinkParams {
    /// `shaders::PROFILE_PAPER` or `shaders::PROFILE_38901`.
    pub profile: u32,
    /// Mechanical tilt (profile `38901` option).
    pub mechanical: u32,
    pub n: u32,
    /// `shaders::ACCESS_36777` or `shaders::ACCESS_A2G`.
    pub uav_access: u32,
    pub fc_ghz: f32,
    pub max_gain_dbi: f32,
    pub beamwidth_deg: f32,
    pub max_attenuation_db: f32,
    /// The a2g environment's (a, b, η_LOS, η_NLOS) (`A2gEnvironment::params`).
    pub a2g: [f32; 4],
}

/// One link: transmitter sector at `from`, receiver at `to`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuLinkQuery {
    pub from: [f32; 3],
    pub azimuth_deg: f32,
    pub to: [f32; 3],
    pub downtilt_deg: f32,
    /// `shaders::LINK_GROUND`, `LINK_ACCESS` or `LINK_BACKHAUL`.
    pub kind: u32,
}

/// `LinkLoss` of one link and the sector gain towards the receiver.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuLinkResult {
    pub d2d: f32,
    pub d3d: f32,
    pub p_los: f32,
    pub pl_los_db: f32,
    pub pl_nlos_db: f32,
    pub pl_db: f32,
    pub gain_dbi: f32,
    pub _pad: f32,
}

/// Uniform of the `simulate` kernel (shaders/traffic/): one dispatch's placements and slots
/// and the phase's constants (docs/TRAFFIC.md §T1-T4).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct TrafficParams {
    pub n_users: u32,
    pub n_macro: u32,
    /// Macro cells and UAV sectors.
    pub n_cells: u32,
    /// Placements (workgroups) in this dispatch.
    pub n_placements: u32,
    /// Arrivals of the phase.
    pub n_arrivals: u32,
    /// Slots simulated per placement.
    pub slots: u32,
    /// This dispatch simulates slots `k0..k1`; the first one starts every placement from
    /// nothing, the one ending at `slots` records the sessions still open.
    pub k0: u32,
    pub k1: u32,
    /// Index of the first arrival in a slot at or after `k0`.
    pub first_arrival: u32,
    /// f32 and u32 words of one placement's network (`traffic::pack`).
    pub stride_f: u32,
    pub stride_u: u32,
    /// Trip count of the kernel's last loop, which proves that the adapter cut no loop short;
    /// 2.
    pub canary_len: u32,
    /// Rate model: 0 Shannon, 1 truncated.
    pub truncated: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub _pad3: u32,
    /// noise_mw, bandwidth_hz, slot length [s], 0.
    pub link: [f32; 4],
    /// DL and UL file [bit], 0, 0.
    pub file_bits: [f32; 4],
    /// Truncated Shannon: attenuation DL, UL, SINR floor DL, UL [linear].
    pub trunc_att_min: [f32; 4],
    /// Truncated Shannon: cap DL, UL, 0, 0.
    pub trunc_max: [f32; 4],
}

/// One user's transfers between two dispatches of the `simulate` kernel (the rows of
/// `traffic::slots::Flows`), DL then UL in each pair.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFlow {
    /// Bits the first hop still has to carry (DL, UL), then bits waiting at the UAV (DL, UL).
    pub hops: [f32; 4],
    /// Bits of the open session delivered end to end.
    pub done: [f32; 2],
    /// Arrival index of the open session, or `shaders::NO_SESSION`.
    pub open: [u32; 2],
}
