// One placement's radio network as the slot simulation reads it (docs/TRAFFIC.md §T3). Twin
// of src/traffic/network.rs: the host packs each placement's `Network` (its full-load
// association, UL powers and drops from `link::evaluate`, and its gains), cast to f32, into
// one stretch of `net_f` and one of `net_u` (`pack` in src/backend/gpu/traffic.rs):
//
//   net_f: gains [r][u] vec4 r of user u's row (GAIN_ROWS · n_users vec4s), p_ul_mw[u],
//          p_tx_mw[cell], g_bh[m][c] (UAVS · n_macro), p_bh_ul_mw[m], zeros to a multiple of 4
//   net_u: cell[u] | DROP_DL_FLAG | DROP_UL_FLAG, donor[m]
//
// Cells 0..n_macro are the macro cells, then UAV m's sector s is cell n_macro + 3m + s. A
// user's gain row holds macro cell c at c and UAV sector s at MAX_MACRO + s (`padded`),
// zeros elsewhere, in vec4s: a software adapter loads a vec4 at about the cost of a scalar,
// and the loops over a row have constant bounds, so they unroll. Vec4 r of consecutive users
// is contiguous, so that the invocations of a warp (consecutive users) load one stretch.

@group(0) @binding(0) var<uniform> TP: TrafficParams;
// Every arrival as (slot, user), ascending by slot, then by user (`PhaseTraffic::arrivals`).
@group(0) @binding(1) var<storage, read> arrivals: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read> net_f: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> net_u: array<u32>;

const MAX_CELLS: u32 = MAX_MACRO + UAV_CELLS;
// vec4s of a user's gain row, and its padded cells.
const GAIN_ROWS: u32 = (MAX_CELLS + 3u) / 4u;
const CELL_ROW: u32 = 4u * GAIN_ROWS;

// Start of placement `p`'s stretch of `net_f` (in f32 words) and `net_u`; set once per
// invocation.
var<private> base_f: u32;
var<private> base_u: u32;

fn n_users() -> u32 { return TP.n_users; }
fn n_cells() -> u32 { return TP.n_cells; }
fn noise_mw() -> f32 { return TP.link.x; }

// The f32 word `i` of the placement's stretch.
fn f_at(i: u32) -> f32 {
    let w = base_f + i;
    return net_f[w / 4u][w % 4u];
}

// Vec4 r of user u's gain row.
fn gain_row(u: u32, r: u32) -> vec4<f32> {
    return net_f[base_f / 4u + r * TP.n_users + u];
}

// Gain between `cell` and user `u`, both ways [linear].
fn g(cell: u32, u: u32) -> f32 {
    let q = padded(cell);
    return gain_row(u, q / 4u)[q % 4u];
}

// Where the scalar rows start, after the gain rows.
fn scalars() -> u32 {
    return TP.n_users * CELL_ROW;
}

fn p_ul_mw(u: u32) -> f32 {
    return f_at(scalars() + u);
}

fn p_tx_mw(cell: u32) -> f32 {
    return f_at(scalars() + TP.n_users + cell);
}

// Gain between UAV m's backhaul sector and macro cell c [linear].
fn g_bh(m: u32, c: u32) -> f32 {
    return f_at(scalars() + TP.n_users + TP.n_cells + m * TP.n_macro + c);
}

fn p_bh_ul_mw(m: u32) -> f32 {
    return f_at(scalars() + TP.n_users + TP.n_cells + UAVS * TP.n_macro + m);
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

// The padded index of `cell` in a gain row (macro c at c, UAV sector s at MAX_MACRO + s).
fn padded(cell: u32) -> u32 {
    return select(cell, MAX_MACRO + cell - TP.n_macro, on_uav(cell));
}
