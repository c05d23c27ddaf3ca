// One placement per invocation (SPEC.md 6-8). Twin of src/link.rs: same steps, same order,
// same function names; f32 where the CPU has f64. Placement-independent data come from
// src/gains.rs, cast to f32 on the host after their totals were summed in f64, so the
// per-placement work stays "subtract what changed" exactly as on the CPU.
//
// Deviations from the CPU, and why:
// - The CPU keeps each user's serving cell and UL power in a per-thread buffer; here that
//   would be 2 words per user per invocation (75 MB for `paper`), so `associate` is
//   recomputed in each pass over the users from the (candidate, user) rows the pass loads
//   anyway.
// - The host orders the users: the MC users region by region, then the other users some
//   candidate can take, then the users no candidate can take (`n_takeable` on). Those last
//   never change cell, so the rate passes give them the macro-user formulas only; each MC
//   region's users are one loop, whose region is known.
// - Storage loads are the expensive instruction on software adapters (Mesa's llvmpipe loads
//   lane by lane, in branches not taken too), so what a pass needs of a user or of a
//   (candidate, user) pair is one 16-byte row, the per-cell terms of the rates are tables in
//   private memory, and the silent cells are lists (usually empty) rather than a test per
//   cell and user.
// - The percentiles come from selecting ranks (`select_rank`), not from sorting: about 3n
//   buffer accesses where a sort needs n log n.
// - Every loop must end by itself: naga's loop counters are off (`runtime_checks` in
//   src/backend/gpu.rs), since they cost 12-17 % of a table on lavapipe.
//
// Not a deviation: the cell counts and UL sums (`ul_interference`) start from sums per
// candidate, as if it were the only UAV (`GpuCand`, `GpuPair`: f32 copies of
// src/cand_sums.rs), and visit only the users two or three of the placement's candidates can
// take (for `paper` about 37 of 500), as on the CPU.

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> users: array<GpuUser>;
// g_mu of user u and macro cell c at [u * MACRO_ROWS + c / 4][c % 4].
@group(0) @binding(2) var<storage, read> g_um: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> cand_users: array<GpuCandUser>;
@group(0) @binding(4) var<storage, read> cands: array<GpuCand>;
@group(0) @binding(5) var<storage, read> pairs: array<GpuPair>;
@group(0) @binding(6) var<storage, read_write> out: array<GpuKpis>;
// Binding 7 and the served MC users' rates: shaders/rates_scratch.wgsl or
// shaders/rates_private.wgsl, joined before this file.
// The users two candidates of different UAVs can both take, pair after pair (`GpuPair`).
@group(0) @binding(8) var<storage, read> overlap: array<u32>;

// Rate of a dropped user (rates are never negative).
const DROPPED: f32 = -1.0;
// vec4 rows of g_um per user (MAX_MACRO padded to 24).
const MACRO_ROWS: u32 = 6u;

// Per-invocation state, private rather than passed by value so that no function copies the
// arrays. `Load`, `UlInterference` and `Silent` of link.rs.
var<private> cand: array<u32, 3>;
var<private> n_macro_load: array<u32, 21>;
var<private> n_uav_load: array<u32, 9>;
var<private> b_load: array<u32, 3>;
var<private> b_donor: array<u32, 21>;
// UL1 and UL2 interference at macro cell c: [c / 4][c % 4] (rows of four for `undo_moves`).
var<private> i1: array<vec4<f32>, 6>;
var<private> i2: array<vec4<f32>, 6>;
var<private> i2_uav: array<f32, 9>;
var<private> silent_access: array<u32, 21>;
var<private> n_silent_access: u32;
var<private> silent_backhaul: array<u32, 21>;
var<private> n_silent_backhaul: u32;
// The current user's row (g_au of sectors 0..2, biased RSRP) of each UAV's candidate.
var<private> cu: array<vec4<f32>, 3>;

struct Backhaul {
    sinr_dl: f32,
    sinr_ul: f32,
    rate_dl: f32,
    rate_ul: f32,
}
var<private> bh: array<Backhaul, 3>;

// What a user's rates need of its cell, one row per cell so that a user reads one.
// Macro cell: share1, share2, 1 / (share1 (I1 + N)), 1 / (share2 (I2 + N)).
var<private> macro_cell: array<vec4<f32>, 21>;
// UAV cell: share, 1 / (share (I2 + N)), DL and UL backhaul rate per user of its UAV.
var<private> uav_cell: array<vec4<f32>, 9>;
// Bit m: UAV m's DL (UL) backhaul SINR is below the drop threshold.
var<private> bh_dropped: vec2<u32>;

struct Assoc {
    cell: u32,
    p_ul: f32,
}

fn p_macro_mw() -> f32 { return P.power.x; }
fn p_uav_mw() -> f32 { return P.power.y; }
fn noise_mw() -> f32 { return P.power.z; }
fn drop_sinr() -> f32 { return P.power.w; }
fn bandwidth_hz() -> f32 { return P.band.x; }

fn g_mu_at(c: u32, u: u32) -> f32 {
    return g_um[u * MACRO_ROWS + c / 4u][c % 4u];
}

fn g_bh_at(k: u32, c: u32) -> f32 {
    return cands[k].g_bh[c / 4u][c % 4u];
}

fn i1_at(c: u32) -> f32 {
    return i1[c / 4u][c % 4u];
}

fn i2_at(c: u32) -> f32 {
    return i2[c / 4u][c % 4u];
}

fn ul_macro_users_mw(c: u32) -> f32 {
    return P.ul_macro_users[c / 4u][c % 4u];
}

fn active_access(c: u32) -> bool {
    return n_macro_load[c] > 0u;
}

fn active_backhaul(c: u32) -> bool {
    return n_macro_load[c] > 0u || b_donor[c] > 0u;
}

fn cand_user(m: u32, u: u32) -> u32 {
    return cand[m] * P.n_users + u;
}

fn load_cand_users(u: u32) {
    for (var m = 0u; m < UAVS; m++) {
        cu[m] = cand_users[cand_user(m, u)].gain_rsrp;
    }
}

// Branch-free: both sides of a branch run on a SIMD adapter whenever its lanes disagree.
fn spectral_efficiency(sinr: f32, dir: u32) -> f32 {
    let shannon = log2(1.0 + sinr);
    let truncated = select(min(P.trunc_att_min[dir] * shannon, P.trunc_max[dir]), 0.0,
                           sinr < P.trunc_att_min[2u + dir]);
    return select(truncated, shannon, P.truncated == 0u);
}

// The UAV whose candidate the user attaches to, UAVS for its best macro cell, whose RSRP
// is `rsrp_macro` [mW]: the highest biased RSRP, ties to the macro cell and then to the
// lower UAV. Needs load_cand_users(u) first.
fn winning_uav(rsrp_macro: f32) -> u32 {
    var best = rsrp_macro;
    var won = UAVS;
    for (var m = 0u; m < UAVS; m++) {
        if cu[m].w > best {
            best = cu[m].w;
            won = m;
        }
    }
    return won;
}

// Needs load_cand_users(u) first; `rsrp_macro` and `p_ul_macro` [mW] are the user's on its
// best macro cell. The winner's UL power and sector are read for the winner only.
fn associate(u: u32, rsrp_macro: f32, p_ul_macro: f32, best_macro: u32) -> Assoc {
    let won = winning_uav(rsrp_macro);
    if won == UAVS {
        return Assoc(best_macro, p_ul_macro);
    }
    let x = cand_users[cand_user(won, u)].winner;
    return Assoc(P.n_macro + SECTORS * won + x.y, bitcast<f32>(x.x));
}

// Users per cell were counted by `ul_interference`; this books each UAV's users on its
// donor (b_m, b(d)); the shares follow in `cell_rows`.
fn book_on_donors() {
    for (var c = 0u; c < MAX_MACRO; c++) {
        b_donor[c] = 0u;
    }
    for (var m = 0u; m < UAVS; m++) {
        b_load[m] = n_uav_load[SECTORS * m] + n_uav_load[SECTORS * m + 1u] + n_uav_load[SECTORS * m + 2u];
        b_donor[cands[cand[m]].donor] += b_load[m];
    }
}

// The macro cells silent in the backhaul and in the access slots, as lists (`Silent`).
fn silent_cells() {
    n_silent_access = 0u;
    n_silent_backhaul = 0u;
    for (var c = 0u; c < MAX_MACRO; c++) {
        if c < P.n_macro {
            if !active_access(c) {
                silent_access[n_silent_access] = c;
                n_silent_access += 1u;
            }
            if !active_backhaul(c) {
                silent_backhaul[n_silent_backhaul] = c;
                n_silent_backhaul += 1u;
            }
        }
    }
}

// Takes a user's moves back out of the UL sums of macro cells 4r..4r+3, for `n` candidates
// that booked it (`GpuCand`) at UL powers summing to `p` [mW] but lost it: a move leaves UL1
// and changes from the macro power `pm` to the UAV power in UL2, except at its own best
// macro cell, whose totals never held it. Padded cells have gain 0.
fn undo_moves(r: u32, u: u32, best_macro: u32, pm: f32, n: f32, p: f32) {
    let g = g_um[u * MACRO_ROWS + r];
    let cells = vec4<u32>(4u * r) + vec4<u32>(0u, 1u, 2u, 3u);
    let t = select(vec4<f32>(pm), vec4<f32>(0.0), cells == vec4<u32>(best_macro)) * g;
    i1[r] += n * t;
    i2[r] -= p * g - n * t;
}

// User `u` of the overlap list of UAVs a and b (`ab` = a + b): each candidate that can take
// it booked it in the sums `ul_interference` starts from, but it is on the one `associate`
// picks. Takes it back out of the others' (the losers'): their sector counts, the count of
// the macro cell it left, the UL moves at the macro cells and the UL2 changes at every UAV
// sector.
fn undo_losers(u: u32, ab: u32) {
    let row = users[u].on_macro;
    let usr = bitcast<vec4<f32>>(row);
    let best_macro = row.z;
    let pm = usr.y;
    load_cand_users(u);
    let takes = vec3<bool>(cu[0].w > usr.x, cu[1].w > usr.x, cu[2].w > usr.x);
    // A user all three can take is in all three lists; the list of UAVs 0 and 1 undoes it.
    if ab != 1u && takes[3u - ab] {
        return;
    }
    let won = winning_uav(usr.x);
    var n_lost = 0.0;
    var p_lost = 0.0;
    for (var m = 0u; m < UAVS; m++) {
        if takes[m] && m != won {
            let x = cand_users[cand_user(m, u)].winner;
            let p = bitcast<f32>(x.x);
            let own = SECTORS * m + x.y;
            n_uav_load[own] -= 1u;
            n_macro_load[best_macro] += 1u;
            n_lost += 1.0;
            p_lost += p;
            for (var m2 = 0u; m2 < UAVS; m2++) {
                for (var s = 0u; s < SECTORS; s++) {
                    let j = SECTORS * m2 + s;
                    i2_uav[j] -= select(p - pm, -pm, j == own) * cu[m2][s];
                }
            }
        }
    }
    // Six calls, not a loop: a loop the compiler keeps would index i1 and i2 at run time.
    undo_moves(0u, u, best_macro, pm, n_lost, p_lost);
    undo_moves(1u, u, best_macro, pm, n_lost, p_lost);
    undo_moves(2u, u, best_macro, pm, n_lost, p_lost);
    undo_moves(3u, u, best_macro, pm, n_lost, p_lost);
    undo_moves(4u, u, best_macro, pm, n_lost, p_lost);
    undo_moves(5u, u, best_macro, pm, n_lost, p_lost);
}

// The `GpuPair` of UAV m's candidate and UAV o's.
fn pair_of(m: u32, o: u32) -> u32 {
    return cand[m] * P.n_cand + cand[o];
}

// The cell counts and both UL sums of link.rs `ul_interference`: the macro receivers (the
// host's totals with every user at macro power, then the UAV users' moves) and the UAV
// sectors (every user outside the sector). Each candidate's sums as if it were the only UAV
// (`GpuCand`, host sums) and what its users change at the other two's sectors (`GpuPair`)
// give both for every user but those two or three candidates can take; only those are
// visited.
fn ul_interference() {
    let nc = P.n_macro;
    for (var r = 0u; r < MACRO_ROWS; r++) {
        i1[r] = P.ul_macro_users[r];
        i2[r] = i1[r];
    }
    for (var v = 0u; v < MAX_MACRO; v++) {
        n_macro_load[v] = P.n_best_macro[v / 4u][v % 4u];
    }
    for (var m = 0u; m < UAVS; m++) {
        let k = cand[m];
        for (var r = 0u; r < MACRO_ROWS; r++) {
            i1[r] += cands[k].ul1_moves_mw[r];
            i2[r] += cands[k].ul2_moves_mw[r];
            let taken = cands[k].n_alone_macro[r];
            for (var l = 0u; l < 4u; l++) {
                if 4u * r + l < MAX_MACRO {
                    n_macro_load[4u * r + l] -= taken[l];
                }
            }
        }
        let ul = cands[k].ul_alone_mw;
        let n = cands[k].n_alone;
        for (var s = 0u; s < SECTORS; s++) {
            i2_uav[SECTORS * m + s] = ul[s];
            n_uav_load[SECTORS * m + s] = n[s];
        }
    }
    for (var m = 0u; m < UAVS; m++) {
        for (var o = 0u; o < UAVS; o++) {
            if o != m {
                let d = pairs[pair_of(o, m)].ul_moves_mw;
                for (var s = 0u; s < SECTORS; s++) {
                    i2_uav[SECTORS * m + s] += d[s];
                }
            }
        }
    }
    for (var a = 0u; a < UAVS; a++) {
        for (var b = a + 1u; b < UAVS; b++) {
            let list = pairs[pair_of(a, b)].overlap;
            for (var t = list.x; t < list.x + list.y; t++) {
                undo_losers(overlap[t], a + b);
            }
        }
    }
    book_on_donors();
    for (var m = 0u; m < UAVS; m++) {
        if b_load[m] == 0u {
            continue;
        }
        let k = cand[m];
        let c = cands[k];
        for (var v = 0u; v < nc; v++) {
            if v != c.donor {
                i1[v / 4u][v % 4u] += c.p_bh_ul_mw * g_bh_at(k, v);
            }
        }
    }
    for (var j = 0u; j < UAV_CELLS; j++) {
        if n_uav_load[j] == 0u {
            i2_uav[j] = 0.0;
        }
    }
}

fn backhaul(m: u32) -> Backhaul {
    if b_load[m] == 0u {
        return Backhaul(0.0, 0.0, 0.0, 0.0);
    }
    let k = cand[m];
    let c = cands[k];
    let d = c.donor;
    let s = p_macro_mw() * g_bh_at(k, d);
    var i = 0.0;
    for (var j = 0u; j < P.n_macro; j++) {
        if j != d && active_backhaul(j) {
            i += p_macro_mw() * g_bh_at(k, j);
        }
    }
    let sinr_dl = s / (i + noise_mw());
    let share = f32(b_load[m]) / f32(n_macro_load[d] + b_donor[d]);
    let sinr_ul = c.p_bh_ul_mw * g_bh_at(k, d) / (share * (i1_at(d) + noise_mw()));
    let w = bandwidth_hz();
    return Backhaul(
        sinr_dl,
        sinr_ul,
        P.tdd.x * w * share * spectral_efficiency(sinr_dl, 0u),
        P.tdd.z * w * share * spectral_efficiency(sinr_ul, 1u),
    );
}

// The per-cell rows of the rates (`macro_cell`, `uav_cell`, `bh_dropped`), after the loads,
// the UL sums and the backhaul are known. A cell without users gets finite values nobody
// reads.
fn cell_rows() {
    let n0 = noise_mw();
    for (var c = 0u; c < MAX_MACRO; c++) {
        let share1 = 1.0 / f32(max(n_macro_load[c] + b_donor[c], 1u));
        let share2 = 1.0 / f32(max(n_macro_load[c], 1u));
        macro_cell[c] = vec4<f32>(share1, share2, 1.0 / (share1 * (i1_at(c) + n0)), 1.0 / (share2 * (i2_at(c) + n0)));
    }
    bh_dropped = vec2<u32>(0u, 0u);
    for (var m = 0u; m < UAVS; m++) {
        let b = bh[m];
        let per_user = f32(max(b_load[m], 1u));
        bh_dropped.x |= select(0u, 1u << m, b.sinr_dl < drop_sinr());
        bh_dropped.y |= select(0u, 1u << m, b.sinr_ul < drop_sinr());
        for (var s = 0u; s < SECTORS; s++) {
            let j = SECTORS * m + s;
            let share = 1.0 / f32(max(n_uav_load[j], 1u));
            uav_cell[j] = vec4<f32>(share, 1.0 / (share * (i2_uav[j] + n0)), b.rate_dl / per_user, b.rate_ul / per_user);
        }
    }
}

// DL power at user `u` from the macro cells on air [mW], for the three slots link.rs asks
// `macro_dl_power` for: x = DL1 without the best macro (cells silent in the backhaul slots
// removed), y = DL2 without the best macro, z = DL2 with it (cells without users removed).
// `usr` is the user's `rates` row.
fn macro_dl_power(u: u32, usr: vec4<f32>, best_macro: u32) -> vec3<f32> {
    var silent_bh = 0.0;
    var silent_acc = 0.0;
    var best_silent = 0.0;
    for (var t = 0u; t < n_silent_access; t++) {
        let c = silent_access[t];
        let p = p_macro_mw() * g_mu_at(c, u);
        if c == best_macro {
            best_silent = p;
        } else {
            silent_acc += p;
        }
    }
    for (var t = 0u; t < n_silent_backhaul; t++) {
        let c = silent_backhaul[t];
        if c != best_macro {
            silent_bh += p_macro_mw() * g_mu_at(c, u);
        }
    }
    let other = usr.y;
    return vec3<f32>(other - silent_bh, other - silent_acc, other + usr.x - silent_acc - best_silent);
}

// Needs load_cand_users(u) first; `own` is a UAV cell index or UAV_CELLS for none.
fn uav_dl_power(own: u32) -> f32 {
    var p = 0.0;
    for (var m = 0u; m < UAVS; m++) {
        for (var s = 0u; s < SECTORS; s++) {
            let j = SECTORS * m + s;
            if j != own && n_uav_load[j] > 0u {
                p += p_uav_mw() * cu[m][s];
            }
        }
    }
    return p;
}

// SINRs [linear] of a user on its best macro cell `c` in DL1, DL2, UL1, UL2; `usr` is its
// `rates` row, `pm` = macro_dl_power, `pu` = uav_dl_power(none).
fn macro_user_sinrs(usr: vec4<f32>, c: u32, pm: vec3<f32>, pu: f32) -> vec4<f32> {
    let n0 = noise_mw();
    let k = macro_cell[c];
    return vec4<f32>(usr.x / (pm.x + n0), usr.x / (pm.y + pu + n0), usr.z * k.z, usr.z * k.w);
}

// DL2 and UL2 SINRs [linear] of a user on UAV cell `j` (3m + s); needs load_cand_users(u)
// first; `pm` = macro_dl_power(u), `pu` = uav_dl_power(j).
fn uav_user_sinrs(j: u32, p_ul: f32, pm: vec3<f32>, pu: f32) -> vec2<f32> {
    let gain = cu[j / SECTORS][j % SECTORS];
    return vec2<f32>(p_uav_mw() * gain / (pm.z + pu + noise_mw()), p_ul * gain * uav_cell[j].y);
}

// `spectral_efficiency` of the four slots' SINRs (DL1, DL2, UL1, UL2).
fn spectral_efficiencies(x: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(
        spectral_efficiency(x.x, 0u),
        spectral_efficiency(x.y, 0u),
        spectral_efficiency(x.z, 1u),
        spectral_efficiency(x.w, 1u),
    );
}

// (DL, UL) rate [bit/s] of a user on its best macro cell `c` from its four SINRs `x` and
// their spectral efficiencies `se`, DROPPED when dropped.
fn macro_user_rates(c: u32, x: vec4<f32>, se: vec4<f32>) -> vec2<f32> {
    let w = bandwidth_hz();
    let k = macro_cell[c];
    let dl = w * (P.tdd.x * k.x * se.x + P.tdd.y * k.y * se.y);
    let ul = w * (P.tdd.z * k.x * se.z + P.tdd.w * k.y * se.w);
    return vec2<f32>(
        select(DROPPED, dl, min(x.x, x.y) >= drop_sinr()),
        select(DROPPED, ul, min(x.z, x.w) >= drop_sinr()),
    );
}

// (DL, UL) rate [bit/s] of a user on UAV cell `j` from its DL2 and UL2 SINRs `x` and their
// spectral efficiencies `se`: min(access, backhaul per user), DROPPED when dropped.
fn uav_user_rates(j: u32, x: vec2<f32>, se: vec2<f32>) -> vec2<f32> {
    let w = bandwidth_hz();
    let c = uav_cell[j];
    let dl = min(P.tdd.y * w * c.x * se.x, c.z);
    let ul = min(P.tdd.w * w * c.x * se.y, c.w);
    let bit = 1u << (j / SECTORS);
    return vec2<f32>(
        select(DROPPED, dl, x.x >= drop_sinr() && (bh_dropped.x & bit) == 0u),
        select(DROPPED, ul, x.y >= drop_sinr() && (bh_dropped.y & bit) == 0u),
    );
}

// (DL, UL) rate [Mbps] of a user some candidate can take: either cell kind. One log2 per
// slot the user is served in, not one per formula: a UAV user's DL2 and UL2 take the slots
// of a macro user's.
fn user_rates(u: u32) -> vec2<f32> {
    let nc = P.n_macro;
    let row = users[u].rates;
    let usr = bitcast<vec4<f32>>(row);
    let best_macro = row.w;
    load_cand_users(u);
    // A macro user's UL power is not needed here: its received power is in `usr`.
    let a = associate(u, usr.x, 0.0, best_macro);
    let on_uav = a.cell >= nc;
    let j = min(a.cell - nc, UAV_CELLS - 1u);
    let pm = macro_dl_power(u, usr, best_macro);
    let pu = uav_dl_power(select(UAV_CELLS, j, on_uav));
    let xm = macro_user_sinrs(usr, best_macro, pm, pu);
    let xu = uav_user_sinrs(j, a.p_ul, pm, pu);
    let x = select(xm, vec4<f32>(xm.x, xu.x, xm.z, xu.y), on_uav);
    let se = spectral_efficiencies(x);
    let rates = select(macro_user_rates(best_macro, x, se), uav_user_rates(j, x.yw, se.yw), on_uav);
    return rates / 1e6;
}

// `user_rates` of a user no candidate can take: always on its best macro cell.
fn macro_only_user_rates(u: u32) -> vec2<f32> {
    let row = users[u].rates;
    let usr = bitcast<vec4<f32>>(row);
    let best_macro = row.w;
    load_cand_users(u);
    let pm = macro_dl_power(u, usr, best_macro);
    let x = macro_user_sinrs(usr, best_macro, pm, uav_dl_power(UAV_CELLS));
    return macro_user_rates(best_macro, x, spectral_efficiencies(x)) / 1e6;
}

// The value of rank `k` (0-based, ascending) of the rates at base + lo .. base + hi, hi
// inclusive, left at base + k with nothing greater before it and nothing smaller after it:
// Wirth's selection (Hoare's partition around the value at k). It touches each value about
// three times against a sort's n log n, which matters where every buffer access is a load
// lane by lane; and it needs no recursion. Signed indices: j runs to lo - 1. It ends (the
// host turns naga's loop counters off, `runtime_checks` in gpu.rs): each partition moves i
// past l or j below r, and the inner scans stop at x's own slot at the latest, since
// neither x < x nor a comparison with NaN holds.
fn select_rank(base: u32, lo: u32, hi: u32, k: u32) -> f32 {
    var l = i32(lo);
    var r = i32(hi);
    let kk = i32(k);
    while l < r {
        let x = rate_at(base + k);
        var i = l;
        var j = r;
        loop {
            while rate_at(base + u32(i)) < x {
                i += 1;
            }
            while x < rate_at(base + u32(j)) {
                j -= 1;
            }
            if i <= j {
                let t = rate_at(base + u32(i));
                set_rate(base + u32(i), rate_at(base + u32(j)));
                set_rate(base + u32(j), t);
                i += 1;
                j -= 1;
            }
            if i > j {
                break;
            }
        }
        if j < kk {
            l = i;
        }
        if kk < i {
            r = j;
        }
    }
    return rate_at(base + k);
}

// The smallest of the rates at base + lo .. base + hi, hi inclusive.
fn min_of(base: u32, lo: u32, hi: u32) -> f32 {
    var m = rate_at(base + lo);
    for (var t = lo + 1u; t <= hi; t++) {
        m = min(m, rate_at(base + t));
    }
    return m;
}

// Rank and fraction of numpy's linear percentile `p` [%] over n sorted values, in integers
// so that f32 cannot move the rank: pos = p (n - 1) / 100.
struct Rank {
    lo: u32,
    hi: u32,
    frac: f32,
}

fn percentile_rank(n: u32, p: u32) -> Rank {
    let num = p * (n - 1u);
    let lo = num / 100u;
    return Rank(lo, min(lo + 1u, n - 1u), f32(num % 100u) / 100.0);
}

// `kpi::percentile` from the values at its two ranks.
fn percentile(r: Rank, at_lo: f32, at_hi: f32) -> f32 {
    return at_lo + r.frac * (at_hi - at_lo);
}

// (5th, 50th) percentile of the rates at base .. base + n, reordering them: the median's
// rank is selected first, then the 5th's among the values below it. A rank's successor is
// the smallest value after it (below the median's rank for the 5th, whose successor is at
// most the median).
fn percentiles(base: u32, n: u32) -> vec2<f32> {
    if n == 0u {
        return vec2<f32>(0.0, 0.0);
    }
    let r50 = percentile_rank(n, 50u);
    let r5 = percentile_rank(n, 5u);
    let a50 = select_rank(base, 0u, n - 1u, r50.lo);
    var b50 = a50;
    if r50.hi > r50.lo {
        b50 = min_of(base, r50.hi, n - 1u);
    }
    var a5 = a50;
    var b5 = b50;
    if r5.lo < r50.lo {
        a5 = select_rank(base, 0u, r50.lo - 1u, r5.lo);
        b5 = min_of(base, r5.hi, r50.lo);
    }
    return vec2<f32>(percentile(r5, a5, b5), percentile(r50, a50, b50));
}

// Kahan summation: mean_dl_all sums thousands of rates of very different sizes.
struct Kahan {
    sum: f32,
    c: f32,
}

fn kahan_add(k: Kahan, x: f32) -> Kahan {
    let y = x - k.c;
    let t = k.sum + y;
    return Kahan(t, (t - k.sum) - y);
}

// 1 if every loop of the invocation ran to its end. Software adapters may cut loops short:
// llvmpipe/lavapipe share one budget of 65 535 iterations between all loops of an invocation
// and then break out of every loop. The budget only shrinks, so a loop with a bound the
// compiler cannot see (a uniform) that still runs twice at the very end proves that nothing
// was cut; the host refuses the results otherwise.
fn canary() -> u32 {
    var n = 0u;
    for (var t = 0u; t < P.canary_len; t++) {
        n += 1u;
    }
    return select(0u, 1u, n == P.canary_len);
}

// The loops inside the per-user passes have constant trip counts (MAX_MACRO, UAVS, SECTORS,
// guarded by `< P.n_macro`) so that compilers unroll them and they cost no loop budget; the
// silent-cell lists are the exception, and they are empty unless a macro cell has no users.
@compute @workgroup_size(64)
fn evaluate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= P.n_placements {
        return;
    }
    let index = P.first + i;
    let n1 = P.counts.y;
    let n2 = P.counts.z;
    cand[0] = P.offsets.x + index / (n1 * n2);
    cand[1] = P.offsets.y + (index / n2) % n1;
    cand[2] = P.offsets.z + index % n2;

    ul_interference();
    for (var m = 0u; m < UAVS; m++) {
        bh[m] = backhaul(m);
    }
    silent_cells();
    cell_rows();

    let base_dl = rates_base(i);
    let base_ul = base_dl + ul_offset();
    var o: GpuKpis;
    // Served MC users' rates are kept without gaps, region after region, so that
    // together they are the MC users' values.
    var n_dl = 0u;
    var n_ul = 0u;
    var dropped = vec2<u32>(0u, 0u);
    var sum_dl = Kahan(0.0, 0.0);
    var sum_ul = Kahan(0.0, 0.0);
    for (var r = 0u; r < 3u; r++) {
        let start = P.seg_start[r];
        let first = vec2<u32>(n_dl, n_ul);
        for (var u = start; u < start + P.seg_len[r]; u++) {
            let rates = user_rates(u);
            sum_dl = kahan_add(sum_dl, max(rates.x, 0.0));
            sum_ul = kahan_add(sum_ul, max(rates.y, 0.0));
            if rates.x >= 0.0 {
                set_rate(base_dl + n_dl, rates.x);
                n_dl += 1u;
            }
            if rates.y >= 0.0 {
                set_rate(base_ul + n_ul, rates.y);
                n_ul += 1u;
            }
        }
        let n = P.seg_len[r];
        let served = vec2<u32>(n_dl, n_ul) - first;
        dropped += vec2<u32>(n) - served;
        let nf = f32(max(n, 1u));
        let dl = percentiles(base_dl + first.x, served.x);
        let ul = percentiles(base_ul + first.y, served.y);
        o.region[r][0] = f32(n - served.x) / nf;
        o.region[r][1] = f32(n - served.y) / nf;
        o.region[r][2] = dl.x;
        o.region[r][3] = ul.x;
        o.region[r][4] = dl.y;
        o.region[r][5] = ul.y;
    }
    for (var u = P.n_mc; u < P.n_takeable; u++) {
        let rates = user_rates(u);
        sum_dl = kahan_add(sum_dl, max(rates.x, 0.0));
        sum_ul = kahan_add(sum_ul, max(rates.y, 0.0));
    }
    for (var u = P.n_takeable; u < P.n_users; u++) {
        let rates = macro_only_user_rates(u);
        sum_dl = kahan_add(sum_dl, max(rates.x, 0.0));
        sum_ul = kahan_add(sum_ul, max(rates.y, 0.0));
    }

    let n_mc = f32(max(P.n_mc, 1u));
    let dl = percentiles(base_dl, n_dl);
    let ul = percentiles(base_ul, n_ul);
    o.mc[0] = f32(dropped.x) / n_mc;
    o.mc[1] = f32(dropped.y) / n_mc;
    o.mc[2] = dl.x;
    o.mc[3] = ul.x;
    o.mc[4] = dl.y;
    o.mc[5] = ul.y;
    for (var m = 0u; m < UAVS; m++) {
        o.bh_dl[m] = bh[m].rate_dl / 1e6;
        o.bh_ul[m] = bh[m].rate_ul / 1e6;
        let d = cands[cand[m]].donor;
        o.donor[m] = P.macro_ids[d / 4u][d % 4u];
    }
    o.mean_dl_all = sum_dl.sum / f32(P.n_users);
    o.mean_ul_all = sum_ul.sum / f32(P.n_users);
    o.complete = canary();
    out[i] = o;
}
