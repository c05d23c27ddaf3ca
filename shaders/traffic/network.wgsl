// One placement's radio network as the slot simulation reads it (docs/TRAFFIC.md §T3). Twin
// of src/traffic/network.rs: the host packs each placement's `Network` (its full-load
// association, UL powers and drops from `link::evaluate`, and its gain rows), cast to f32,
// into one stretch of `net_f` and one of `net_u` (`pack` in src/backend/gpu/traffic.rs):
//
//   net_f: gain[cell][u] (n_cells · n_users), p_ul_mw[u], p_tx_mw[cell],
//          g_bh[m][c] (UAVS · n_macro), p_bh_ul_mw[m]
//   net_u: cell[u] | DROP_DL_FLAG | DROP_UL_FLAG, donor[m]
//
// Cells 0..n_macro are the macro cells, then UAV m's sector s is cell n_macro + 3m + s.

@group(0) @binding(0) var<uniform> TP: TrafficParams;
// Every arrival as (slot, user), ascending by slot, then by user (`PhaseTraffic::arrivals`).
@group(0) @binding(1) var<storage, read> arrivals: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read> net_f: array<f32>;
@group(0) @binding(3) var<storage, read> net_u: array<u32>;

// Start of placement `p`'s stretch of `net_f` and `net_u`; set once per invocation.
var<private> base_f: u32;
var<private> base_u: u32;

fn n_users() -> u32 { return TP.n_users; }
fn n_cells() -> u32 { return TP.n_cells; }
fn noise_mw() -> f32 { return TP.link.x; }

// Gain between `cell` and user `u`, both ways [linear].
fn g(cell: u32, u: u32) -> f32 {
    return net_f[base_f + cell * TP.n_users + u];
}

fn p_ul_mw(u: u32) -> f32 {
    return net_f[base_f + TP.n_cells * TP.n_users + u];
}

fn p_tx_mw(cell: u32) -> f32 {
    return net_f[base_f + (TP.n_cells + 1u) * TP.n_users + cell];
}

// Gain between UAV m's backhaul sector and macro cell c [linear].
fn g_bh(m: u32, c: u32) -> f32 {
    return net_f[base_f + (TP.n_cells + 1u) * TP.n_users + TP.n_cells + m * TP.n_macro + c];
}

fn p_bh_ul_mw(m: u32) -> f32 {
    return net_f[base_f + (TP.n_cells + 1u) * TP.n_users + TP.n_cells + UAVS * TP.n_macro + m];
}

// User u's serving cell and drop flags, one word.
fn user_word(u: u32) -> u32 {
    return net_u[base_u + u];
}

fn cell_of(word: u32) -> u32 {
    return word & CELL_MASK;
}

// Dropped in direction `dir` (0 DL, 1 UL) by SPEC.md 7's rule at full load (§T5).
fn dropped(word: u32, dir: u32) -> bool {
    return (word & (DROP_DL_FLAG << dir)) != 0u;
}

fn donor(m: u32) -> u32 {
    return net_u[base_u + TP.n_users + m];
}

// Whether `cell` is a UAV sector.
fn on_uav(cell: u32) -> bool {
    return cell >= TP.n_macro;
}

// The UAV whose sector `cell` is (for a UAV sector only).
fn uav_of(cell: u32) -> u32 {
    return (cell - TP.n_macro) / SECTORS;
}
