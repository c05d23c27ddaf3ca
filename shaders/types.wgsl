// Structs shared with the host: the twins of src/backend/gpu/types.rs, same names, same
// field order (tests/gpu/gpu.rs checks naga's sizes and offsets against Rust). WGSL
// has no #include: the host prepends the generated constants (SECTORS, UAVS — the
// scenario's UAV count, one module per count —, MAX_UAVS, REGIONS, MAX_MACRO,
// MACRO_ROWS, KPIS, ...) and this file to every module (src/backend/gpu/shaders.rs).

// Uniform of the `evaluate` kernel.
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
    // Candidates per UAV and the offset of its candidates, UAV m at [m / 4][m % 4].
    counts: array<vec4<u32>, UAV_ROWS>,
    offsets: array<vec4<u32>, UAV_ROWS>,
    // Where UAV m's first candidate's row of pairs starts (`cand_sums::PairIndex`).
    pair_rows: array<vec4<u32>, UAV_ROWS>,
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
    ul_macro_users: array<vec4<f32>, MACRO_ROWS>,
    macro_ids: array<vec4<u32>, MACRO_ROWS>,
    // Users per best macro cell c (all users), at row c/4, lane c%4.
    n_best_macro: array<vec4<u32>, MACRO_ROWS>,
}

// One row per use (`undo_losers`, the rate passes), so that a use loads a user once. u32
// rows holding f32 bits, so that the cell index never passes through a float (an adapter
// could flush it as a denormal).
struct GpuUser {
    // rsrp_macro_mw, p_ul_macro_mw (f32 bits), best_macro, -
    on_macro: vec4<u32>,
    // rsrp_macro_mw, dl_other_macro_mw, UL power received at the best macro cell from the
    // macro power (p_ul_macro_mw · g_mu) [mW] (f32 bits), best_macro
    rates: vec4<u32>,
}

// One (candidate, user) pair.
struct GpuCandUser {
    // g_au of sectors 0..2 [linear], biased RSRP of the best sector [mW]
    gain_rsrp: vec4<f32>,
    // p_ul_uav_mw (f32 bits), best_sector: read for the winning UAV only
    winner: vec2<u32>,
    _pad0: u32,
    _pad1: u32,
}

// One candidate's sums as if it were the only UAV on air, every user it can take attached
// to it.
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
    n_alone_macro: array<vec4<u32>, MACRO_ROWS>,
    // UL1 and UL2 changes at macro cell c from its users' moves to UAV power [mW]
    ul1_moves_mw: array<vec4<f32>, MACRO_ROWS>,
    ul2_moves_mw: array<vec4<f32>, MACRO_ROWS>,
    // g_bh to macro cell c [linear]
    g_bh: array<vec4<f32>, MACRO_ROWS>,
}

// Candidates `from` and `to` of different UAVs: candidate k of UAV m has a row over the
// other UAVs' candidates in candidate order, starting at UAV m's `pair_rows` plus
// (k - offset) * (n_cand - count) (`cand_sums::PairIndex`).
struct GpuPair {
    // UL2 change at to's sectors 0..2 when from's users move to their UAV power [mW]
    ul_moves_mw: vec4<f32>,
    // start and length in `overlap` of the users both can take (from's UAV first)
    overlap: vec2<u32>,
    _pad0: u32,
    _pad1: u32,
}

// Every KPI of one placement; KPIS in the order drop_dl, drop_ul, dl_p5, ul_p5, dl_p50,
// ul_p50 (`Kpis::NAMES`), for the MC regions R1..R3; the per-UAV values for UAVS UAVs of
// room for MAX_UAVS (the rest 0), so that the struct is the same for every UAV count.
struct GpuKpis {
    mc: array<f32, KPIS>,
    region: array<array<f32, KPIS>, REGIONS>,
    bh_dl: array<f32, MAX_UAVS>,
    bh_ul: array<f32, MAX_UAVS>,
    donor: array<u32, MAX_UAVS>,
    mean_dl_all: f32,
    mean_ul_all: f32,
    // 1 when every loop of the invocation ran to its end (`canary` in link/mod.wgsl).
    complete: u32,
}

// Uniform of the `links` kernel; `profile` is PROFILE_PAPER or PROFILE_38901, `uav_access`
// ACCESS_36777 or ACCESS_A2G, `a2g` the a2g environment's (a, b, eta_los_db, eta_nlos_db).
struct LinkParams {
    profile: u32,
    mechanical: u32,
    n: u32,
    uav_access: u32,
    fc_ghz: f32,
    max_gain_dbi: f32,
    beamwidth_deg: f32,
    max_attenuation_db: f32,
    a2g: vec4<f32>,
}

// One link: transmitter sector at `from`, receiver at `to`. Scalars, not vec3, because a
// vec3 member would be 16-byte aligned.
struct GpuLinkQuery {
    from_x: f32,
    from_y: f32,
    from_z: f32,
    azimuth_deg: f32,
    to_x: f32,
    to_y: f32,
    to_z: f32,
    downtilt_deg: f32,
    // LINK_GROUND, LINK_ACCESS or LINK_BACKHAUL.
    kind: u32,
}

// `LinkLoss` of one link and the sector gain towards the receiver.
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

// Uniform of the `simulate` kernel (traffic/slots.wgsl).
struct TrafficParams {
    n_users: u32,
    n_macro: u32,
    n_cells: u32,
    n_placements: u32,
    n_arrivals: u32,
    slots: u32,
    // This dispatch simulates slots k0..k1.
    k0: u32,
    k1: u32,
    // The first arrival in a slot at or after k0.
    first_arrival: u32,
    // Words of one placement's network in `net_f` and `net_u`.
    stride_f: u32,
    stride_u: u32,
    canary_len: u32,
    truncated: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
    // noise_mw, bandwidth_hz, slot length [s], -
    link: vec4<f32>,
    // DL, UL file [bit], -, -
    file_bits: vec4<f32>,
    // attenuation DL, UL, SINR floor DL, UL
    trunc_att_min: vec4<f32>,
    // cap DL, UL, -, -
    trunc_max: vec4<f32>,
}

// One user's transfers between two dispatches of the `simulate` kernel.
struct GpuFlow {
    // first hop left DL, UL; bits waiting at the UAV DL, UL [bit]
    hops: vec4<f32>,
    // delivered end to end DL, UL [bit]
    done: vec2<f32>,
    // arrival index of the open session DL, UL, or NO_SESSION
    open: vec2<u32>,
}
