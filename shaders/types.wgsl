// Structs shared with the host. Kept in sync with src/backend/gpu_types.rs: same names, same
// field order, same sizes (the Rust side asserts each size). WGSL has no #include: the host
// prepends this file to every module (src/backend/gpu.rs, `shaders`).

const SECTORS: u32 = 3u;
const UAVS: u32 = 3u;
const UAV_CELLS: u32 = 9u;
const MAX_MACRO: u32 = 21u;

// Kept in sync with src/backend/gpu_types.rs `Params` (480 bytes).
struct Params {
    n_users: u32,
    n_macro: u32,
    n_cand: u32,
    n_placements: u32,
    first: u32,
    scratch_stride: u32,
    n_mc: u32,
    truncated: u32,
    // Trip count of the final loop that proves no loop was cut short (2).
    canary_len: u32,
    // The MC users and the others some candidate can take (the rest are never on a UAV).
    n_takeable: u32,
    _pad1: u32,
    _pad2: u32,
    counts: vec4<u32>,
    offsets: vec4<u32>,
    seg_start: vec4<u32>,
    seg_len: vec4<u32>,
    // p_macro_mw, p_uav_mw, noise_mw, drop_sinr
    power: vec4<f32>,
    // DL1, DL2, UL1, UL2
    tdd: vec4<f32>,
    // bandwidth_hz, -, -, -
    band: vec4<f32>,
    // attenuation DL, UL, SINR floor DL, UL
    trunc_att_min: vec4<f32>,
    // cap DL, UL, -, -
    trunc_max: vec4<f32>,
    ul_macro_users: array<vec4<f32>, 6>,
    macro_ids: array<vec4<u32>, 6>,
    // Users per best macro cell c (all users), at row c/4, lane c%4.
    n_best_macro: array<vec4<u32>, 6>,
}

// Kept in sync with src/backend/gpu_types.rs `GpuUser` (32 bytes). One row per use
// (`undo_losers`, the rate passes), so that a use loads a user once. u32 rows holding f32 bits, so that the cell index never
// passes through a float (an adapter could flush it as a denormal).
struct GpuUser {
    // rsrp_macro_mw, p_ul_macro_mw (f32 bits), best_macro, -
    on_macro: vec4<u32>,
    // rsrp_macro_mw, dl_other_macro_mw, UL power received at the best macro cell from the
    // macro power (p_ul_macro_mw · g_mu) [mW] (f32 bits), best_macro
    rates: vec4<u32>,
}

// Kept in sync with src/backend/gpu_types.rs `GpuCandUser` (32 bytes).
struct GpuCandUser {
    // g_au of sectors 0..2 [linear], biased RSRP of the best sector [mW]
    gain_rsrp: vec4<f32>,
    // p_ul_uav_mw (f32 bits), best_sector: read for the winning UAV only
    winner: vec2<u32>,
    _pad0: u32,
    _pad1: u32,
}

// Kept in sync with src/backend/gpu_types.rs `GpuCand` (432 bytes). The candidate's sums
// as if it were the only UAV on air, every user it can take attached to it.
struct GpuCand {
    // UL2 power at sectors 0..2 from every user outside the sector [mW]
    ul_alone_mw: vec4<f32>,
    // its users per best sector
    n_alone: vec4<u32>,
    donor: u32,
    p_bh_ul_mw: f32,
    _pad0: u32,
    _pad1: u32,
    // its users per best macro cell c at [c / 4][c % 4]
    n_alone_macro: array<vec4<u32>, 6>,
    // UL1 and UL2 changes at macro cell c from its users' moves to UAV power [mW]
    ul1_moves_mw: array<vec4<f32>, 6>,
    ul2_moves_mw: array<vec4<f32>, 6>,
    // g_bh to macro cell c [linear]
    g_bh: array<vec4<f32>, 6>,
}

// Kept in sync with src/backend/gpu_types.rs `GpuPair` (32 bytes): candidates `from` and
// `to` of different UAVs at from * n_cand + to.
struct GpuPair {
    // UL2 change at to's sectors 0..2 when from's users move to their UAV power [mW]
    ul_moves_mw: vec4<f32>,
    // start and length in `overlap` of the users both can take (from's UAV first)
    overlap: vec2<u32>,
    _pad0: u32,
    _pad1: u32,
}

// Kept in sync with src/backend/gpu_types.rs `GpuKpis` (144 bytes). Kpis in the order
// drop_dl, drop_ul, dl_p5, ul_p5, dl_p50, ul_p50.
struct GpuKpis {
    mc: array<f32, 6>,
    region: array<array<f32, 6>, 3>,
    bh_dl: array<f32, 3>,
    bh_ul: array<f32, 3>,
    donor: array<u32, 3>,
    mean_dl_all: f32,
    mean_ul_all: f32,
    // 1 when every loop of the invocation ran to its end (see `canary` in link.wgsl).
    complete: u32,
}

// Kept in sync with src/backend/gpu_types.rs `LinkParams` (32 bytes).
struct LinkParams {
    profile: u32,
    mechanical: u32,
    n: u32,
    _pad: u32,
    fc_ghz: f32,
    max_gain_dbi: f32,
    beamwidth_deg: f32,
    max_attenuation_db: f32,
}

// Kept in sync with src/backend/gpu_types.rs `GpuLinkQuery` (32 bytes). Scalars, not vec3,
// because a vec3 member would be 16-byte aligned.
struct GpuLinkQuery {
    from_x: f32,
    from_y: f32,
    from_z: f32,
    azimuth_deg: f32,
    to_x: f32,
    to_y: f32,
    to_z: f32,
    downtilt_deg: f32,
}

// Kept in sync with src/backend/gpu_types.rs `GpuLinkResult` (32 bytes).
struct GpuLinkResult {
    d2d: f32,
    d3d: f32,
    p_los: f32,
    pl_los_db: f32,
    pl_nlos_db: f32,
    pl_db: f32,
    gain_dbi: f32,
    _pad: f32,
}
