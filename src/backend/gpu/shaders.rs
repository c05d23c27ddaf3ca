//! The WGSL sources and their assembly into modules.
//!
//! WGSL has no `#include`: each module is its files joined, after a block of `const`
//! declarations generated from the Rust constants ([`constants`]), so that the shaders'
//! array sizes, loop bounds and codes are the host's by construction. The `evaluate` kernel
//! is `shaders/link/` (the stages, with the stems of `src/link/`) and `shaders/kpi.wgsl`; the
//! `links` kernel is `shaders/links.wgsl` over the propagation and antenna twins; the
//! `simulate` kernel of the dynamic traffic model is `shaders/traffic/` (the stages, with the
//! stems of `src/traffic/`).

use std::fmt::Write;

use super::types::{KPIS, MACRO_ROWS, UAV_ROWS};
use crate::kpi::DROPPED;
use crate::layout::{MAX_MACRO, MAX_UAVS, PAPER_UAVS, REGIONS, SECTORS};
use crate::propagation::{
    LOS_DISTANCE_M, MIN_D3D_M, SPEED_OF_LIGHT, UMA_AV_LOS_HEIGHT_M, UMA_AV_MIN_HEIGHT_M,
    UMA_MIN_D2D_M,
};

pub const TYPES: &str = include_str!("../../../shaders/types.wgsl");
pub const PROPAGATION: &str = include_str!("../../../shaders/propagation.wgsl");
pub const ANTENNA: &str = include_str!("../../../shaders/antenna.wgsl");
pub const LINKS: &str = include_str!("../../../shaders/links.wgsl");
pub const KPI: &str = include_str!("../../../shaders/kpi.wgsl");
pub const RATES_SCRATCH: &str = include_str!("../../../shaders/link/rates_scratch.wgsl");
pub const RATES_PRIVATE: &str = include_str!("../../../shaders/link/rates_private.wgsl");

/// The stages of the `evaluate` kernel by stem, as `shaders/link/<stem>.wgsl` and
/// `src/link/<stem>.rs` name them, in the order they are joined.
pub const LINK_STAGES: [(&str, &str); 6] = [
    ("mod", include_str!("../../../shaders/link/mod.wgsl")),
    (
        "associate",
        include_str!("../../../shaders/link/associate.wgsl"),
    ),
    ("cells", include_str!("../../../shaders/link/cells.wgsl")),
    ("ul", include_str!("../../../shaders/link/ul.wgsl")),
    ("sinr", include_str!("../../../shaders/link/sinr.wgsl")),
    ("rates", include_str!("../../../shaders/link/rates.wgsl")),
];

/// The stages of the `simulate` kernel by stem, as `shaders/traffic/<stem>.wgsl` and
/// `src/traffic/<stem>.rs` name them, in the order they are joined.
pub const TRAFFIC_STAGES: [(&str, &str); 2] = [
    (
        "network",
        include_str!("../../../shaders/traffic/network.wgsl"),
    ),
    ("slots", include_str!("../../../shaders/traffic/slots.wgsl")),
];

/// Every file under `shaders/`, by its path there, with its source.
pub fn files() -> Vec<(String, &'static str)> {
    let top = [
        ("types.wgsl", TYPES),
        ("propagation.wgsl", PROPAGATION),
        ("antenna.wgsl", ANTENNA),
        ("links.wgsl", LINKS),
        ("kpi.wgsl", KPI),
        ("link/rates_scratch.wgsl", RATES_SCRATCH),
        ("link/rates_private.wgsl", RATES_PRIVATE),
    ];
    let stages = LINK_STAGES.map(|(stem, src)| (format!("link/{stem}.wgsl"), src));
    let traffic = TRAFFIC_STAGES.map(|(stem, src)| (format!("traffic/{stem}.wgsl"), src));
    top.into_iter()
        .map(|(name, src)| (name.to_string(), src))
        .chain(stages)
        .chain(traffic)
        .collect()
}

/// Workgroup size of both kernels (`@workgroup_size(WORKGROUP_SIZE)`).
pub const WORKGROUP_SIZE: u32 = 64;

/// Most MC users whose rates the `evaluate` kernel keeps in private memory
/// (`rates_private.wgsl`); phases with more use the scratch buffer (`rates_scratch.wgsl`).
pub const PRIVATE_MC: usize = 128;

/// `LinkParams::profile` of the `paper` and `38901` propagation profiles.
pub const PROFILE_PAPER: u32 = 0;
pub const PROFILE_38901: u32 = 1;
/// `GpuLinkQuery::kind` of `propagation::LinkKind`'s ground, access and backhaul links.
pub const LINK_GROUND: u32 = 0;
pub const LINK_ACCESS: u32 = 1;
pub const LINK_BACKHAUL: u32 = 2;
/// `LinkParams::uav_access` of the `36777` and `a2g` access models.
pub const ACCESS_36777: u32 = 0;
pub const ACCESS_A2G: u32 = 1;
/// `Model::model` in propagation.wgsl: `propagation::Model`'s variants.
pub const MODEL_UMA: u32 = 0;
pub const MODEL_UMA_AV: u32 = 1;
pub const MODEL_A2G: u32 = 2;

/// The u32 constants every module starts with, but the UAV count's (`constants`): (WGSL
/// name, value).
pub const U32_CONSTANTS: [(&str, usize); 19] = [
    ("SECTORS", SECTORS),
    ("MAX_UAVS", MAX_UAVS),
    ("UAV_ROWS", UAV_ROWS),
    ("REGIONS", REGIONS),
    ("MAX_MACRO", MAX_MACRO),
    // vec4 rows of a user's gains to the macro cells (`PhaseGains::g_um`, MACRO_ROW wide)
    // and of the per-macro-cell rows of `Params` and `GpuCand`.
    ("MACRO_ROWS", MACRO_ROWS),
    ("KPIS", KPIS),
    ("PRIVATE_MC", PRIVATE_MC),
    ("WORKGROUP_SIZE", WORKGROUP_SIZE as usize),
    ("PROFILE_PAPER", PROFILE_PAPER as usize),
    ("PROFILE_38901", PROFILE_38901 as usize),
    ("LINK_GROUND", LINK_GROUND as usize),
    ("LINK_ACCESS", LINK_ACCESS as usize),
    ("LINK_BACKHAUL", LINK_BACKHAUL as usize),
    ("ACCESS_36777", ACCESS_36777 as usize),
    ("ACCESS_A2G", ACCESS_A2G as usize),
    ("MODEL_UMA", MODEL_UMA as usize),
    ("MODEL_UMA_AV", MODEL_UMA_AV as usize),
    ("MODEL_A2G", MODEL_A2G as usize),
];

/// The f32 constants every module starts with: (WGSL name, value), rounded once to f32.
pub const F32_CONSTANTS: [(&str, f64); 8] = [
    // Rate of a dropped user (rates are never negative).
    ("DROPPED", DROPPED),
    ("SPEED_OF_LIGHT", SPEED_OF_LIGHT),
    ("LOS_DISTANCE_M", LOS_DISTANCE_M),
    ("UMA_MIN_D2D_M", UMA_MIN_D2D_M),
    ("MIN_D3D_M", MIN_D3D_M),
    ("UMA_AV_MIN_HEIGHT_M", UMA_AV_MIN_HEIGHT_M),
    ("UMA_AV_LOS_HEIGHT_M", UMA_AV_LOS_HEIGHT_M),
    ("PI", std::f64::consts::PI),
];

/// The `const` block prepended to every module: `UAVS` = `uavs` and `UAV_CELLS` (its
/// sectors), `const NAME: u32 = 21u;` for each of [`U32_CONSTANTS`] and
/// `const NAME: f32 = -1.0f;` for each of [`F32_CONSTANTS`]. The UAV count is a constant,
/// not a uniform, so that the loops over the UAVs keep constant trip counts (unrolled, free
/// against the software adapters' loop budget): one module per count. The f32 literals are
/// Rust's shortest text that reads back as the same f32, with the `f` suffix so that WGSL
/// reads them as f32 directly (no second rounding through its abstract float).
pub fn constants(uavs: usize) -> String {
    let mut s =
        String::from("// Generated from the Rust constants (src/backend/gpu/shaders.rs).\n");
    let per_count = [("UAVS", uavs), ("UAV_CELLS", uavs * SECTORS)];
    for (name, v) in per_count.into_iter().chain(U32_CONSTANTS) {
        let v = u32::try_from(v).expect("a WGSL u32 constant");
        let _ = writeln!(s, "const {name}: u32 = {v}u;");
    }
    for (name, v) in F32_CONSTANTS {
        let _ = writeln!(s, "const {name}: f32 = {:?}f;", v as f32);
    }
    s
}

/// No open session (`GpuFlow::open`).
pub const NO_SESSION: u32 = u32::MAX;
/// Codes of the `simulate` kernel's session rows besides an end slot: still open after the
/// last slot, an arrival ignored (its user was busy), a session dropped at its arrival.
pub const SESSION_OPEN: u32 = u32::MAX - 1;
pub const SESSION_IGNORED: u32 = u32::MAX - 2;
pub const SESSION_DROPPED: u32 = u32::MAX - 3;
/// A user's network word: its cell in the low bits, then its DL and UL drop flags.
pub const DROP_DL_FLAG: u32 = 1 << 30;
pub const CELL_MASK: u32 = DROP_DL_FLAG - 1;
const _: () = assert!(crate::layout::MAX_MACRO + crate::layout::UAV_CELLS <= CELL_MASK as usize);
// One invocation per cell fills the per-cell rows of a slot.
const _: () =
    assert!(crate::layout::MAX_MACRO + crate::layout::UAV_CELLS <= WORKGROUP_SIZE as usize);

/// The u32 constants of the `simulate` kernel besides [`U32_CONSTANTS`], but the users per
/// invocation (`traffic_module`).
pub const TRAFFIC_U32_CONSTANTS: [(&str, u32); 6] = [
    ("NO_SESSION", NO_SESSION),
    ("SESSION_OPEN", SESSION_OPEN),
    ("SESSION_IGNORED", SESSION_IGNORED),
    ("SESSION_DROPPED", SESSION_DROPPED),
    ("DROP_DL_FLAG", DROP_DL_FLAG),
    ("CELL_MASK", CELL_MASK),
];

/// `traffic::FRAME` as two bits per slot, slot k at bits 2k..2k+2, the cases numbered in
/// `Case` order (DL1 0, DL2 1, UL1 2, UL2 3): the kernel's `case_of`.
pub fn frame_cases() -> u32 {
    use crate::traffic::Case;
    crate::traffic::FRAME
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let code = match c {
                Case::Dl1 => 0,
                Case::Dl2 => 1,
                Case::Ul1 => 2,
                Case::Ul2 => 3,
            };
            code << (2 * k)
        })
        .sum()
}

/// Users each invocation of the `simulate` kernel owns for `n_users` users:
/// ⌈n_users / WORKGROUP_SIZE⌉ (at least 1), the size of its private arrays.
pub fn user_rows(n_users: usize) -> usize {
    n_users.div_ceil(WORKGROUP_SIZE as usize).max(1)
}

/// The module of the `simulate` kernel for `uavs` UAVs and `user_rows` users per invocation:
/// one module per pair, so that the private arrays and the loops over an invocation's users
/// are as short as the phase allows.
pub fn traffic_module(uavs: usize, user_rows: usize) -> String {
    let mut s = constants(uavs);
    let rows = u32::try_from(user_rows).expect("a WGSL u32 constant");
    let _ = writeln!(s, "const USER_ROWS: u32 = {rows}u;");
    let _ = writeln!(s, "const FRAME_CASES: u32 = {}u;", frame_cases());
    for (name, v) in TRAFFIC_U32_CONSTANTS {
        let _ = writeln!(s, "const {name}: u32 = {v}u;");
    }
    for p in std::iter::once(TYPES).chain(TRAFFIC_STAGES.map(|(_, src)| src)) {
        s.push('\n');
        s.push_str(p);
    }
    s
}

/// Whether a phase with `n_mc` MC users runs the private-memory module.
pub fn private_rates(n_mc: usize) -> bool {
    n_mc <= PRIVATE_MC
}

/// The module of the `evaluate` kernel for `uavs` UAVs, with the MC users' rates in
/// private memory or in the scratch buffer.
pub fn evaluate_module(private_rates: bool, uavs: usize) -> String {
    let rates = if private_rates {
        RATES_PRIVATE
    } else {
        RATES_SCRATCH
    };
    let mut parts = vec![TYPES, rates];
    parts.extend(LINK_STAGES.map(|(_, src)| src));
    parts.push(KPI);
    module(&parts, uavs)
}

/// The module of the `links` kernel (which no UAV count enters).
pub fn links_module() -> String {
    module(&[TYPES, PROPAGATION, ANTENNA, LINKS], PAPER_UAVS)
}

/// The generated constants for `uavs` UAVs and then `parts`, joined.
pub fn module(parts: &[&str], uavs: usize) -> String {
    let mut s = constants(uavs);
    for p in parts {
        s.push('\n');
        s.push_str(p);
    }
    s
}

/// How a kernel reads one of its buffers; binding i of a kernel is the i-th of its list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    /// `var<uniform>`
    Uniform,
    /// `var<storage, read>`
    Read,
    /// `var<storage, read_write>`
    ReadWrite,
}

/// The bindings of the `evaluate` kernel, binding i the i-th (`shaders/link/mod.wgsl`;
/// 7 is the scratch of `rates_scratch.wgsl`, which the private-memory module leaves unused).
pub const EVALUATE_BINDINGS: [Binding; 9] = [
    Binding::Uniform,   // P
    Binding::Read,      // users
    Binding::Read,      // g_um
    Binding::Read,      // cand_users
    Binding::Read,      // cands
    Binding::Read,      // pairs
    Binding::ReadWrite, // out
    Binding::ReadWrite, // scratch
    Binding::Read,      // overlap
];

/// The bindings of the `simulate` kernel, binding i the i-th (`shaders/traffic/network.wgsl`
/// 0-3, `shaders/traffic/slots.wgsl` 4-7).
pub const TRAFFIC_BINDINGS: [Binding; 8] = [
    Binding::Uniform,   // TP
    Binding::Read,      // arrivals
    Binding::Read,      // net_f
    Binding::Read,      // net_u
    Binding::ReadWrite, // flows
    Binding::ReadWrite, // backhaul
    Binding::ReadWrite, // sessions
    Binding::ReadWrite, // complete
];

/// The bindings of the `links` kernel (`shaders/links.wgsl`).
pub const LINKS_BINDINGS: [Binding; 3] = [
    Binding::Uniform,   // LP
    Binding::Read,      // queries
    Binding::ReadWrite, // results
];
