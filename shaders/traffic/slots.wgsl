// The slot-by-slot simulation of one placement per workgroup (docs/TRAFFIC.md §T3-T5). Twin
// of src/traffic/slots.rs: the same steps in the same order (arrivals, the active users'
// counts, the slot's case, close), the same function names; f32 where the CPU has f64. The
// host joins the generated constants, types.wgsl, traffic/network.wgsl and this file
// (src/backend/gpu/shaders.rs).
//
// Layout, and why:
// - One placement per workgroup, user u owned by invocation u % WORKGROUP_SIZE, which keeps
//   its transfers (`Flows` of the CPU) in private memory, USER_ROWS users each: a slot
//   touches only a user's own state, so the users' work needs no communication but the
//   counts.
// - The per-cell counts are workgroup atomics; the cells' on-air powers, the UL interference
//   and the backhaul bits per user are workgroup arrays one invocation per cell (or UAV)
//   fills.
//   `workgroupBarrier` separates the count, interference and serve steps.
// - UL interference: WGSL has no float atomics, so each invocation sums its own active
//   users' power at every cell into its row of `partial`, and one invocation per cell sums
//   the rows. Each loop's trip count is then known before the dispatch (no loop over however
//   many users happen to be active), which the host needs to cut the slots into dispatches.
// - Slots in dispatches: software adapters (llvmpipe/lavapipe) share one budget of 65 535
//   loop iterations between all loops of an invocation; the host runs slots k0..k1 per
//   dispatch (`slot_batches` in src/backend/gpu/traffic.rs) and the users' transfers and the
//   backhaul bits wait in storage between dispatches (`flows`, `backhaul_bits`). The canary at
//   the end proves that no loop was cut short.
// - The full-load association and drops come from the host (traffic/network.wgsl).
// - Same numbers, less work: a user's DL SINR of a case changes only when a cell goes on or
//   off air in that case (`on_version`), and everything of a UL case (interference, shares,
//   bits) only when a UL session opens or closes (`ul_changed`); the kernel keeps them and
//   recomputes them only then, where the CPU recomputes them in every slot. Reloading the
//   active users' gains for the UL interference is what bounds the kernel by its op count
//   (docs/PERFORMANCE.md).
//
// Deviations from the CPU: the UL interference at a cell is summed invocation by
// invocation, not in user order; the backhaul bits likewise.

@group(0) @binding(4) var<storage, read_write> flows: array<GpuFlow>;
// [placement][m][dir] bits UAV m's backhaul carried, DL then UL [bit] (MAX_UAVS per
// placement).
@group(0) @binding(5) var<storage, read_write> backhaul_bits: array<f32>;
// [placement][arrival][dir]: end slot, or SESSION_OPEN / SESSION_IGNORED / SESSION_DROPPED;
// delivered bits (f32 bits) of a session still open at the end.
@group(0) @binding(6) var<storage, read_write> sessions: array<vec2<u32>>;
// [placement] 1 while every loop of every dispatch ran to its end.
@group(0) @binding(7) var<storage, read_write> complete: array<u32>;

// Room for the per-UAV arrays: WGSL has no empty arrays, and a hand-made network may have no
// UAV.
const UAV_ROOM: u32 = max(UAVS, 1u);

// The cases of `traffic::Case`, in its order.
const CASE_DL1: u32 = 0u;
const CASE_DL2: u32 = 1u;
const CASE_UL1: u32 = 2u;
const CASE_UL2: u32 = 3u;

// [cell] active users attached to it (macro users in backhaul slots too).
var<workgroup> n_cell: array<atomic<u32>, MAX_CELLS>;
// [m] active users behind UAV m in a backhaul slot.
var<workgroup> b_uav: array<atomic<u32>, UAV_ROOM>;
// [c] active users behind the UAVs whose donor is c, in a backhaul slot.
var<workgroup> b_donor: array<atomic<u32>, MAX_MACRO>;
// [DL1, DL2][padded cell] its DL power when on air in the last slot of the case, else 0
// [mW] (`dl_sinr`).
var<workgroup> on_power: array<array<f32, CELL_ROW>, 2>;
// [DL1, DL2] bumped whenever a cell's `on_power` changes: a user's DL SINR in a case changes
// only then (its cell and gains are the placement's), so it is recomputed only then
// (`cached_dl_sinr`).
var<workgroup> on_version: array<atomic<u32>, 2>;
// [UL1, UL2][cell] UL interference at the cell in the last slot of the case [mW].
var<workgroup> i_ul: array<array<f32, MAX_CELLS>, 2>;
// [UL1, UL2] set when a UL session opens or closes: the interference, shares and bits of a
// UL case change only then, so they are recomputed only then.
var<workgroup> ul_changed: array<atomic<u32>, 2>;
// `ul_changed` of the slot's case, as invocation 0 read it.
var<workgroup> ul_changed_now: u32;
// [m] bits each active user behind UAV m gets over the backhaul in a DL1 slot, and in the
// last UL1 slot [bit].
var<workgroup> bh_per_user: array<f32, UAV_ROOM>;
var<workgroup> bh_ul_per_user: array<f32, UAV_ROOM>;
// [invocation][padded cell] its users' UL power at the cell [mW]; at the end, its users'
// backhaul bits per UAV and direction. Padded cells (`padded`), so that the private sums are
// indexed by constants.
var<workgroup> partial: array<array<f32, CELL_ROW>, WORKGROUP_SIZE>;
// Nonzero once some invocation found a loop cut short.
var<workgroup> cut: atomic<u32>;

// This invocation's users tid + j·WORKGROUP_SIZE, j < USER_ROWS: `Flows` of the CPU.
var<private> first: array<vec2<f32>, USER_ROWS>;
var<private> relay: array<vec2<f32>, USER_ROWS>;
var<private> done: array<vec2<f32>, USER_ROWS>;
var<private> open: array<vec2<u32>, USER_ROWS>;
// Each user's cell and drop flags (`user_word`).
var<private> words: array<u32, USER_ROWS>;
// Each user's DL1 and DL2 SINR and the `on_version` it was computed at (NO_SESSION: never).
var<private> dl_cache: array<vec2<f32>, USER_ROWS>;
var<private> dl_seen: array<vec2<u32>, USER_ROWS>;
// Each user's bits in the last UL1 and UL2 slot (`ul_bits`).
var<private> ul_cache: array<vec2<f32>, USER_ROWS>;
// This invocation's users' backhaul bits per UAV in this dispatch, DL and UL [bit].
var<private> bh_bits: array<vec2<f32>, UAV_ROOM>;
var<private> tid: u32;
var<private> placement: u32;

// Branch-free, as `spectral_efficiency` of link/rates.wgsl (twin of src/link/rates.rs).
fn spectral_efficiency(sinr: f32, dir: u32) -> f32 {
    let shannon = log2(1.0 + sinr);
    let truncated = select(min(TP.trunc_att_min[dir] * shannon, TP.trunc_max[dir]), 0.0,
                           sinr < TP.trunc_att_min[2u + dir]);
    return select(truncated, shannon, TP.truncated == 0u);
}

// The case of slot k: `FRAME[k % 8]`, two bits per slot of the generated FRAME_CASES.
fn case_of(k: u32) -> u32 {
    return (FRAME_CASES >> (2u * (k % 8u))) & 3u;
}

// 0 for DL, 1 for UL (`Case::dir`).
fn dir(kind: u32) -> u32 {
    return select(0u, 1u, kind >= CASE_UL1);
}

// Whether the slot carries UAV backhaul (`Case::backhaul`).
fn backhaul(kind: u32) -> bool {
    return kind == CASE_DL1 || kind == CASE_UL1;
}

// Whether a UAV user's hop in this case is the first of its session (`Case::first_hop`).
fn first_hop(kind: u32) -> bool {
    return kind == CASE_DL1 || kind == CASE_UL2;
}

// The user of row j of this invocation.
fn user(j: u32) -> u32 {
    return tid + j * WORKGROUP_SIZE;
}

fn is_active(j: u32, d: u32) -> bool {
    return open[j][d] != NO_SESSION;
}

// Where session (arrival `a`, direction `d`) is written.
fn session_at(a: u32, d: u32) -> u32 {
    return (placement * TP.n_arrivals + a) * 2u + d;
}

fn record(a: u32, d: u32, code: u32, bits: f32) {
    sessions[session_at(a, d)] = vec2<u32>(code, bitcast<u32>(bits));
}


// Simulates slots TP.k0..TP.k1 of placement `workgroup_id.x` of the dispatch.
@compute @workgroup_size(WORKGROUP_SIZE)
fn simulate(@builtin(workgroup_id) wg: vec3<u32>,
            @builtin(local_invocation_index) li: u32) {
    if wg.x >= TP.n_placements {
        return;
    }
    placement = wg.x;
    tid = li;
    base_f = placement * TP.stride_f;
    base_u = placement * TP.stride_u;
    if tid == 0u {
        atomicStore(&cut, 0u);
    }
    if tid < CELL_ROW {
        on_power[0][tid] = 0.0;
        on_power[1][tid] = 0.0;
    }
    if tid < 2u {
        atomicStore(&on_version[tid], 0u);
        // Nothing is known of the last UL slots in a new dispatch.
        atomicStore(&ul_changed[tid], 1u);
    }
    load_flows();
    var next = TP.first_arrival;
    for (var k = TP.k0; k < TP.k1; k++) {
        reset_counts();
        workgroupBarrier();
        next = arrive_all(k, next);
        let kind = case_of(k);
        count_active(kind);
        workgroupBarrier();
        serve(kind, k);
        workgroupBarrier();
    }
    if TP.k1 == TP.slots {
        record_unfinished();
    }
    store_flows();
    store_backhaul();
    canary();
}

// This invocation's users' transfers: none open in the first dispatch, else the last
// dispatch's.
fn load_flows() {
    for (var m = 0u; m < UAVS; m++) {
        bh_bits[m] = vec2<f32>(0.0);
    }
    for (var j = 0u; j < USER_ROWS; j++) {
        let u = user(j);
        var f = GpuFlow(vec4<f32>(0.0), vec2<f32>(0.0), vec2<u32>(NO_SESSION));
        words[j] = 0u;
        dl_seen[j] = vec2<u32>(NO_SESSION);
        if u < n_users() {
            words[j] = user_word(u);
            if TP.k0 > 0u {
                f = flows[placement * TP.n_users + u];
            }
        }
        first[j] = f.hops.xy;
        relay[j] = f.hops.zw;
        done[j] = f.done;
        open[j] = f.open;
    }
}

fn store_flows() {
    for (var j = 0u; j < USER_ROWS; j++) {
        let u = user(j);
        if u < n_users() {
            let hops = vec4<f32>(first[j], relay[j]);
            flows[placement * TP.n_users + u] = GpuFlow(hops, done[j], open[j]);
        }
    }
}

// Zero counts before a slot's count.
fn reset_counts() {
    if tid < MAX_CELLS {
        atomicStore(&n_cell[tid], 0u);
    }
    if tid < UAVS {
        atomicStore(&b_uav[tid], 0u);
    }
    if tid < MAX_MACRO {
        atomicStore(&b_donor[tid], 0u);
    }
}

// The arrivals of slot k from index `start` on, each by the invocation owning its user;
// returns the index of the first arrival after slot k.
fn arrive_all(k: u32, start: u32) -> u32 {
    var a = start;
    loop {
        if a >= TP.n_arrivals {
            break;
        }
        let x = arrivals[a];
        if x.x != k {
            break;
        }
        if x.y % WORKGROUP_SIZE == tid {
            arrive(x.y / WORKGROUP_SIZE, a);
        }
        a++;
    }
    return a;
}

// Arrival `a` of the user of row j (docs/TRAFFIC.md §T2): ignored while the user has an open
// session in either direction; else a DL and a UL session, each dropped at once where the
// user is dropped in that direction (§T5).
fn arrive(j: u32, a: u32) {
    if is_active(j, 0u) || is_active(j, 1u) {
        record(a, 0u, SESSION_IGNORED, 0.0);
        record(a, 1u, SESSION_IGNORED, 0.0);
        return;
    }
    for (var d = 0u; d < 2u; d++) {
        if dropped(words[j], d) {
            record(a, d, SESSION_DROPPED, 0.0);
        } else {
            open[j][d] = a;
            first[j][d] = TP.file_bits[d];
            done[j][d] = 0.0;
            if d == 1u {
                mark_ul_changed();
            }
        }
    }
}

// The slot's active users counted per cell; in a backhaul slot a UAV's users count on the
// UAV and on its donor instead of on their sectors (§T3).
fn count_active(kind: u32) {
    let d = dir(kind);
    for (var j = 0u; j < USER_ROWS; j++) {
        if !is_active(j, d) {
            continue;
        }
        let c = cell_of(words[j]);
        if backhaul(kind) && on_uav(c) {
            let m = uav_of(c);
            atomicAdd(&b_uav[m], 1u);
            atomicAdd(&b_donor[donor(m)], 1u);
        } else {
            atomicAdd(&n_cell[c], 1u);
        }
    }
}

// One slot in `case` (§T3-T4); every branch is workgroup-uniform.
fn serve(kind: u32, k: u32) {
    switch kind {
        case 0u: { dl1(k); }
        case 1u: { dl2(k); }
        case 2u: { ul1(k); }
        default: { ul2(k); }
    }
}

// Bits of a slot at `sinr` over the band share `share` in direction `d` [bit].
fn slot_bits(share: f32, sinr: f32, d: u32) -> f32 {
    return TP.link.y * TP.link.z * share * spectral_efficiency(sinr, d);
}

// DL SINR of user `u` on `cell` in DL case `dl` (0 DL1, 1 DL2) with the cells of `on_power`
// transmitting [linear]; the interferers in cell order, as on the CPU (the cells off air and
// the padding add zeros).
fn dl_sinr(dl: u32, cell: u32, u: u32) -> f32 {
    let pc = padded(cell);
    var i = 0.0;
    var own = 0.0;
    for (var r = 0u; r < GAIN_ROWS; r++) {
        let row = gain_row(u, r);
        for (var l = 0u; l < 4u; l++) {
            let q = 4u * r + l;
            i += select(on_power[dl][q] * row[l], 0.0, q == pc);
            own = select(own, row[l], q == pc);
        }
    }
    return p_tx_mw(cell) * own / (i + noise_mw());
}

// `dl_sinr` of row j, recomputed only when the cells on air changed since it last was: the
// same numbers, without reloading the user's gains in every DL slot.
fn cached_dl_sinr(dl: u32, j: u32) -> f32 {
    let v = atomicLoad(&on_version[dl]);
    if dl_seen[j][dl] != v {
        dl_cache[j][dl] = dl_sinr(dl, cell_of(words[j]), user(j));
        dl_seen[j][dl] = v;
    }
    return dl_cache[j][dl];
}

// Cell `tid` on air or not in DL case `dl` (`on_power`, `on_version`).
fn set_on(dl: u32, is_on: bool) {
    if tid < n_cells() {
        let q = padded(tid);
        let p = select(0.0, p_tx_mw(tid), is_on);
        if p != on_power[dl][q] {
            on_power[dl][q] = p;
            atomicAdd(&on_version[dl], 1u);
        }
    }
}

// A macro cell's band share in a backhaul slot: 1 / (n(c) + b(c)) over active users.
fn backhaul_share(c: u32) -> f32 {
    return 1.0 / f32(atomicLoad(&n_cell[c]) + atomicLoad(&b_donor[c]));
}

fn access_share(c: u32) -> f32 {
    return 1.0 / f32(atomicLoad(&n_cell[c]));
}

// Moves up to `bits` of row j's hop in `case`: off the first hop into the UAV (`relay`) or
// off the relay to the far end; returns the bits moved.
fn deliver(kind: u32, j: u32, bits: f32) -> f32 {
    let d = dir(kind);
    let uav = on_uav(cell_of(words[j]));
    var moved: f32;
    if !uav || first_hop(kind) {
        moved = min(bits, first[j][d]);
        first[j][d] -= moved;
    } else {
        moved = min(bits, relay[j][d]);
        relay[j][d] -= moved;
    }
    if uav && first_hop(kind) {
        relay[j][d] += moved;
    } else {
        done[j][d] += moved;
    }
    return moved;
}

// Closes row j's session in direction `d` if its last bit arrived in slot k (§T5).
fn close_finished(j: u32, d: u32, k: u32) {
    if first[j][d] <= 0.0 && relay[j][d] <= 0.0 {
        record(open[j][d], d, k, TP.file_bits[d]);
        open[j][d] = NO_SESSION;
        if d == 1u {
            mark_ul_changed();
        }
    }
}

// Whether macro cell c transmits in DL1: it has active users or active backhaul users.
fn dl1_on(c: u32) -> bool {
    return atomicLoad(&n_cell[c]) + atomicLoad(&b_donor[c]) > 0u;
}

// DL1 backhaul bits per active user of UAV m, the macro cells `dl1_on` transmitting.
fn dl1_backhaul(m: u32) -> f32 {
    if atomicLoad(&b_uav[m]) == 0u {
        return 0.0;
    }
    let d = donor(m);
    var i = 0.0;
    for (var j = 0u; j < MAX_MACRO; j++) {
        if j < TP.n_macro && j != d && dl1_on(j) {
            i += p_tx_mw(j) * g_bh(m, j);
        }
    }
    let sinr = p_tx_mw(d) * g_bh(m, d) / (i + noise_mw());
    return slot_bits(backhaul_share(d), sinr, 0u);
}

// DL1: macro cells with active users or active backhaul users behind them transmit; macro
// users and the UAVs' backhaul are served, UAV users' bits go into their UAV.
fn dl1(k: u32) {
    set_on(0u, tid < TP.n_macro && dl1_on(tid));
    if tid < UAVS {
        bh_per_user[tid] = dl1_backhaul(tid);
    }
    workgroupBarrier();
    for (var j = 0u; j < USER_ROWS; j++) {
        if !is_active(j, 0u) {
            continue;
        }
        let c = cell_of(words[j]);
        if on_uav(c) {
            let m = uav_of(c);
            bh_bits[m].x += deliver(CASE_DL1, j, bh_per_user[m]);
        } else {
            let bits = slot_bits(backhaul_share(c), cached_dl_sinr(0u, j), 0u);
            deliver(CASE_DL1, j, bits);
        }
        close_finished(j, 0u, k);
    }
}

// DL2: every cell with an active user transmits; each active user gets 1/n of its cell.
fn dl2(k: u32) {
    set_on(1u, tid < n_cells() && atomicLoad(&n_cell[tid]) > 0u);
    workgroupBarrier();
    for (var j = 0u; j < USER_ROWS; j++) {
        if !is_active(j, 0u) {
            continue;
        }
        let c = cell_of(words[j]);
        let bits = slot_bits(access_share(c), cached_dl_sinr(1u, j), 0u);
        deliver(CASE_DL2, j, bits);
        close_finished(j, 0u, k);
    }
}

// This invocation's active UL users' power at every cell outside their own, into its row of
// `partial`: in UL1 the macro users at the macro cells, in UL2 every user at every cell.
fn ul_partials(backhaul_slot: bool) {
    var acc: array<f32, CELL_ROW>;
    for (var j = 0u; j < USER_ROWS; j++) {
        let c = cell_of(words[j]);
        if !is_active(j, 1u) || (backhaul_slot && on_uav(c)) {
            continue;
        }
        let u = user(j);
        let p = p_ul_mw(u);
        let pc = padded(c);
        for (var r = 0u; r < GAIN_ROWS; r++) {
            let row = gain_row(u, r);
            for (var l = 0u; l < 4u; l++) {
                let q = 4u * r + l;
                let counted = q != pc && (!backhaul_slot || q < MAX_MACRO);
                acc[q] += select(0.0, p * row[l], counted);
            }
        }
    }
    for (var q = 0u; q < CELL_ROW; q++) {
        partial[tid][q] = acc[q];
    }
}

// The users' UL power at cell v: the rows of `partial` summed.
fn ul_users_at(v: u32) -> f32 {
    let pv = padded(v);
    var i = 0.0;
    for (var t = 0u; t < WORKGROUP_SIZE; t++) {
        i += partial[t][pv];
    }
    return i;
}

// UL1 backhaul bits per active user of UAV m (after `i_ul`).
fn ul1_backhaul(m: u32) -> f32 {
    let b = atomicLoad(&b_uav[m]);
    if b == 0u {
        return 0.0;
    }
    let d = donor(m);
    let share = f32(b) * backhaul_share(d);
    let sinr = p_bh_ul_mw(m) * g_bh(m, d) / (share * (i_ul[0][d] + noise_mw()));
    return slot_bits(share, sinr, 1u) / f32(b);
}

// Whether the UL users changed since the last slot of UL case `ul` (0 UL1, 1 UL2), cleared
// for the next slot of the case. Uniform (`workgroupUniformLoad`), so that an adapter skips
// the recomputation rather than running it masked.
fn ul_changed_since(ul: u32) -> bool {
    if tid == 0u {
        ul_changed_now = atomicExchange(&ul_changed[ul], 0u);
    }
    return workgroupUniformLoad(&ul_changed_now) != 0u;
}

// A UL session opened or closed: both UL cases must recompute.
fn mark_ul_changed() {
    atomicStore(&ul_changed[0], 1u);
    atomicStore(&ul_changed[1], 1u);
}

// Row j's bits in UL case `ul` from `fresh` when the UL users changed, else those of the last
// slot of the case (the same interference, shares and SINR).
fn ul_bits(ul: u32, j: u32, changed: bool, fresh: f32) -> f32 {
    if changed {
        ul_cache[j][ul] = fresh;
    }
    return ul_cache[j][ul];
}

// UL1: active macro users and the UAVs with active backhaul users transmit to the macro
// cells; I at macro v = their power through their gain to v, from outside cell v. Only when
// the UL users changed since the last UL1 slot: else the interference, the backhaul bits and
// every user's bits are the last UL1 slot's.
fn ul1(k: u32) {
    let changed = ul_changed_since(0u);
    if changed {
        ul_partials(true);
    }
    workgroupBarrier();
    if changed && tid < TP.n_macro {
        var uavs = 0.0;
        for (var m = 0u; m < UAVS; m++) {
            if atomicLoad(&b_uav[m]) > 0u && donor(m) != tid {
                uavs += p_bh_ul_mw(m) * g_bh(m, tid);
            }
        }
        i_ul[0][tid] = ul_users_at(tid) + uavs;
    }
    workgroupBarrier();
    if changed && tid < UAVS {
        bh_ul_per_user[tid] = ul1_backhaul(tid);
    }
    workgroupBarrier();
    for (var j = 0u; j < USER_ROWS; j++) {
        if !is_active(j, 1u) {
            continue;
        }
        let c = cell_of(words[j]);
        if on_uav(c) {
            let m = uav_of(c);
            bh_bits[m].y += deliver(CASE_UL1, j, bh_ul_per_user[m]);
        } else {
            var fresh = 0.0;
            if changed {
                let u = user(j);
                let share = backhaul_share(c);
                let sinr = p_ul_mw(u) * g(c, u) / (share * (i_ul[0][c] + noise_mw()));
                fresh = slot_bits(share, sinr, 1u);
            }
            deliver(CASE_UL1, j, ul_bits(0u, j, changed, fresh));
        }
        close_finished(j, 1u, k);
    }
}

// UL2: every active user transmits to its own cell; I at a cell = the active users outside
// it through their gain to it. Only when the UL users changed, as in `ul1`.
fn ul2(k: u32) {
    let changed = ul_changed_since(1u);
    if changed {
        ul_partials(false);
    }
    workgroupBarrier();
    if changed && tid < n_cells() {
        i_ul[1][tid] = select(0.0, ul_users_at(tid), atomicLoad(&n_cell[tid]) > 0u);
    }
    workgroupBarrier();
    for (var j = 0u; j < USER_ROWS; j++) {
        if !is_active(j, 1u) {
            continue;
        }
        var fresh = 0.0;
        if changed {
            let c = cell_of(words[j]);
            let u = user(j);
            let share = access_share(c);
            let sinr = p_ul_mw(u) * g(c, u) / (share * (i_ul[1][c] + noise_mw()));
            fresh = slot_bits(share, sinr, 1u);
        }
        deliver(CASE_UL2, j, ul_bits(1u, j, changed, fresh));
        close_finished(j, 1u, k);
    }
}

// The bits every session still open at the end has delivered.
fn record_unfinished() {
    for (var j = 0u; j < USER_ROWS; j++) {
        for (var d = 0u; d < 2u; d++) {
            if is_active(j, d) {
                record(open[j][d], d, SESSION_OPEN, done[j][d]);
            }
        }
    }
}

// This dispatch's backhaul bits, summed over the invocations, added to the placement's.
fn store_backhaul() {
    workgroupBarrier();
    for (var m = 0u; m < UAVS; m++) {
        partial[tid][2u * m] = bh_bits[m].x;
        partial[tid][2u * m + 1u] = bh_bits[m].y;
    }
    workgroupBarrier();
    if tid < 2u * UAVS {
        var bits = 0.0;
        for (var t = 0u; t < WORKGROUP_SIZE; t++) {
            bits += partial[t][tid];
        }
        let at = placement * 2u * MAX_UAVS + tid;
        backhaul_bits[at] = select(backhaul_bits[at], 0.0, TP.k0 == 0u) + bits;
    }
}

// Clears the placement's `complete` unless every loop of every invocation ran to its end.
// Software adapters may cut loops short: llvmpipe/lavapipe share one budget of 65 535
// iterations between all loops of an invocation and then break out of every loop. The
// budget only shrinks, so a loop with a bound the compiler cannot see (a uniform) that
// still runs twice at the very end proves that nothing was cut.
fn canary() {
    var n = 0u;
    for (var t = 0u; t < TP.canary_len; t++) {
        n += 1u;
    }
    if n != TP.canary_len {
        atomicStore(&cut, 1u);
    }
    workgroupBarrier();
    if tid == 0u {
        let was = select(complete[placement], 1u, TP.k0 == 0u);
        complete[placement] = select(was, 0u, atomicLoad(&cut) != 0u);
    }
}
