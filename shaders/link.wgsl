// One placement per invocation (SPEC.md 6-8). Twin of src/link.rs: same steps, same order,
// same function names; f32 where the CPU has f64. Placement-independent data come from
// src/gains.rs, cast to f32 on the host after their totals were summed in f64, so the
// per-placement work stays "subtract what changed" exactly as on the CPU.
//
// Deviation from the CPU, and why: the CPU keeps each user's serving cell and UL power in a
// per-thread buffer; here that would be 2 words per user per invocation (75 MB for `paper`),
// so `associate` is recomputed in each pass over the users — it is three loads of the
// (candidate, user) records the pass needs anyway.

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> users: array<GpuUser>;
@group(0) @binding(2) var<storage, read> g_mu: array<f32>;
@group(0) @binding(3) var<storage, read> cand_users: array<GpuCandUser>;
@group(0) @binding(4) var<storage, read> cands: array<GpuCand>;
@group(0) @binding(5) var<storage, read> g_bh: array<f32>;
@group(0) @binding(6) var<storage, read_write> out: array<GpuKpis>;
// Per invocation: served MC users' DL rates grouped by region, then their UL rates.
@group(0) @binding(7) var<storage, read_write> scratch: array<f32>;

// Rate of a dropped user (rates are never negative).
const DROPPED: f32 = -1.0;

// Per-invocation state, private rather than passed by value so that no function copies the
// arrays. `Load` and `UlInterference` of link.rs.
var<private> cand: array<u32, 3>;
var<private> n_macro_load: array<u32, 21>;
var<private> n_uav_load: array<u32, 9>;
var<private> b_load: array<u32, 3>;
var<private> b_donor: array<u32, 21>;
var<private> i1: array<f32, 21>;
var<private> i2: array<f32, 21>;
var<private> i2_uav: array<f32, 9>;
// The current user's three (candidate, user) records.
var<private> cu: array<GpuCandUser, 3>;

struct Backhaul {
    sinr_dl: f32,
    sinr_ul: f32,
    rate_dl: f32,
    rate_ul: f32,
}
var<private> bh: array<Backhaul, 3>;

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
    return g_mu[c * P.n_users + u];
}

fn g_bh_at(k: u32, c: u32) -> f32 {
    return g_bh[k * P.n_macro + c];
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

fn load_cand_users(u: u32) {
    for (var m = 0u; m < UAVS; m++) {
        cu[m] = cand_users[cand[m] * P.n_users + u];
    }
}

fn spectral_efficiency(sinr: f32, dir: u32) -> f32 {
    let shannon = log2(1.0 + sinr);
    if P.truncated == 0u {
        return shannon;
    }
    if sinr < P.trunc_att_min[2u + dir] {
        return 0.0;
    }
    return min(P.trunc_att_min[dir] * shannon, P.trunc_max[dir]);
}

// Needs load_cand_users(u) first.
fn associate(usr: GpuUser) -> Assoc {
    var best = usr.rsrp_macro_mw;
    var a = Assoc(usr.best_macro, usr.p_ul_macro_mw);
    for (var m = 0u; m < UAVS; m++) {
        let x = cu[m];
        if x.rsrp_uav_mw > best {
            best = x.rsrp_uav_mw;
            a = Assoc(P.n_macro + SECTORS * m + x.best_sector, x.p_ul_uav_mw);
        }
    }
    return a;
}

// Users per cell were counted by the pass over the users in `ul_interference`; this books
// each UAV's users on its donor (b_m, b(d)).
fn cell_load() {
    for (var c = 0u; c < MAX_MACRO; c++) {
        b_donor[c] = 0u;
    }
    for (var m = 0u; m < UAVS; m++) {
        b_load[m] = n_uav_load[SECTORS * m] + n_uav_load[SECTORS * m + 1u] + n_uav_load[SECTORS * m + 2u];
        b_donor[cands[cand[m]].donor] += b_load[m];
    }
}

// One pass over the users does the cell counts of `cell_load` and both UL sums of link.rs:
// the macro receivers (start from the host's totals, move the UAV users) and the UAV sectors
// (every user outside the sector). Neither per-user sum needs the loads, only the final
// backhaul terms and the activity mask do, so the CPU's two passes become one here.
fn ul_interference() {
    let nc = P.n_macro;
    for (var v = 0u; v < MAX_MACRO; v++) {
        i1[v] = select(0.0, ul_macro_users_mw(v), v < nc);
        i2[v] = i1[v];
        n_macro_load[v] = 0u;
    }
    for (var j = 0u; j < UAV_CELLS; j++) {
        i2_uav[j] = 0.0;
        n_uav_load[j] = 0u;
    }
    for (var u = 0u; u < P.n_users; u++) {
        let usr = users[u];
        load_cand_users(u);
        let a = associate(usr);
        if a.cell < nc {
            n_macro_load[a.cell] += 1u;
        } else {
            n_uav_load[a.cell - nc] += 1u;
        }
        if a.cell >= nc {
            for (var v = 0u; v < MAX_MACRO; v++) {
                if v < nc {
                    let gv = g_mu_at(v, u);
                    if usr.best_macro != v {
                        let t = usr.p_ul_macro_mw * gv;
                        i1[v] -= t;
                        i2[v] -= t;
                    }
                    i2[v] += a.p_ul * gv;
                }
            }
        }
        for (var m = 0u; m < UAVS; m++) {
            for (var s = 0u; s < SECTORS; s++) {
                if nc + SECTORS * m + s != a.cell {
                    i2_uav[SECTORS * m + s] += a.p_ul * cu[m].g_au[s];
                }
            }
        }
    }
    cell_load();
    for (var m = 0u; m < UAVS; m++) {
        if b_load[m] == 0u {
            continue;
        }
        let k = cand[m];
        let c = cands[k];
        for (var v = 0u; v < nc; v++) {
            if v != c.donor {
                i1[v] += c.p_bh_ul_mw * g_bh_at(k, v);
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
    let sinr_ul = c.p_bh_ul_mw * g_bh_at(k, d) / (share * (i1[d] + noise_mw()));
    let w = bandwidth_hz();
    return Backhaul(
        sinr_dl,
        sinr_ul,
        P.tdd.x * w * share * spectral_efficiency(sinr_dl, 0u),
        P.tdd.z * w * share * spectral_efficiency(sinr_ul, 1u),
    );
}

// DL power at user `u` from the macro cells on air [mW], for the three slots link.rs asks
// `macro_dl_power` for, in one pass over the cells (three passes cost three times the loads):
// x = DL1 without the best macro (cells silent in the backhaul slots removed), y = DL2
// without the best macro, z = DL2 with it (cells without users removed).
fn macro_dl_power(u: u32, usr: GpuUser) -> vec3<f32> {
    var silent_bh = 0.0;
    var silent_acc = 0.0;
    var best_silent = 0.0;
    for (var c = 0u; c < MAX_MACRO; c++) {
        if c < P.n_macro {
            let acc = !active_access(c);
            let bh = !active_backhaul(c);
            if acc || bh {
                let p = p_macro_mw() * g_mu_at(c, u);
                if c == usr.best_macro {
                    best_silent = select(0.0, p, acc);
                } else {
                    silent_bh += select(0.0, p, bh);
                    silent_acc += select(0.0, p, acc);
                }
            }
        }
    }
    let other = usr.dl_other_macro_mw;
    return vec3<f32>(other - silent_bh, other - silent_acc, other + usr.rsrp_macro_mw - silent_acc - best_silent);
}

// Needs load_cand_users(u) first; `own` is a UAV cell index or UAV_CELLS for none.
fn uav_dl_power(own: u32) -> f32 {
    var p = 0.0;
    for (var m = 0u; m < UAVS; m++) {
        for (var s = 0u; s < SECTORS; s++) {
            let j = SECTORS * m + s;
            if j != own && n_uav_load[j] > 0u {
                p += p_uav_mw() * cu[m].g_au[s];
            }
        }
    }
    return p;
}

// (DL, UL) rate [bit/s], DROPPED when dropped.
// `pm` = macro_dl_power(u), `pu` = uav_dl_power(none): computed once before the branch,
// since a SIMD lane group runs both branches whenever its placements disagree.
fn macro_user_rates(u: u32, usr: GpuUser, c: u32, p_ul: f32, pm: vec3<f32>, pu: f32) -> vec2<f32> {
    let w = bandwidth_hz();
    let n0 = noise_mw();
    let s = usr.rsrp_macro_mw;
    let i_dl1 = pm.x;
    let i_dl2 = pm.y + pu;
    let sinr1 = s / (i_dl1 + n0);
    let sinr2 = s / (i_dl2 + n0);
    let share1 = 1.0 / f32(n_macro_load[c] + b_donor[c]);
    let share2 = 1.0 / f32(n_macro_load[c]);
    var r = vec2<f32>(DROPPED, DROPPED);
    if min(sinr1, sinr2) >= drop_sinr() {
        r.x = w * (P.tdd.x * share1 * spectral_efficiency(sinr1, 0u) + P.tdd.y * share2 * spectral_efficiency(sinr2, 0u));
    }
    let rx = p_ul * g_mu_at(c, u);
    let ul1 = rx / (share1 * (i1[c] + n0));
    let ul2 = rx / (share2 * (i2[c] + n0));
    if min(ul1, ul2) >= drop_sinr() {
        r.y = w * (P.tdd.z * share1 * spectral_efficiency(ul1, 1u) + P.tdd.w * share2 * spectral_efficiency(ul2, 1u));
    }
    return r;
}

// Needs load_cand_users(u) first; `j` the UAV cell (3m + s); `pm` = macro_dl_power(u),
// `pu` = uav_dl_power(j).
fn uav_user_rates(u: u32, usr: GpuUser, j: u32, p_ul: f32, pm: vec3<f32>, pu: f32) -> vec2<f32> {
    let w = bandwidth_hz();
    let n0 = noise_mw();
    let m = j / SECTORS;
    let s = j % SECTORS;
    let gain = cu[m].g_au[s];
    let b = bh[m];
    let i_dl = pm.z + pu;
    let sinr_dl = p_uav_mw() * gain / (i_dl + n0);
    let share = 1.0 / f32(n_uav_load[j]);
    let per_user = f32(b_load[m]);
    var r = vec2<f32>(DROPPED, DROPPED);
    if sinr_dl >= drop_sinr() && b.sinr_dl >= drop_sinr() {
        r.x = min(P.tdd.y * w * share * spectral_efficiency(sinr_dl, 0u), b.rate_dl / per_user);
    }
    let sinr_ul = p_ul * gain / (share * (i2_uav[j] + n0));
    if sinr_ul >= drop_sinr() && b.sinr_ul >= drop_sinr() {
        r.y = min(P.tdd.w * w * share * spectral_efficiency(sinr_ul, 1u), b.rate_ul / per_user);
    }
    return r;
}

// Heapsort of scratch[base .. base + n], ascending: in place, no recursion, O(n log n) for
// the 10x-users scenarios where insertion sort would be quadratic.
fn sift_down(base: u32, root: u32, end: u32) {
    var r = root;
    loop {
        var child = 2u * r + 1u;
        if child >= end {
            break;
        }
        if child + 1u < end && scratch[base + child] < scratch[base + child + 1u] {
            child += 1u;
        }
        if scratch[base + r] >= scratch[base + child] {
            break;
        }
        let t = scratch[base + r];
        scratch[base + r] = scratch[base + child];
        scratch[base + child] = t;
        r = child;
    }
}

fn sort_segment(base: u32, n: u32) {
    if n < 2u {
        return;
    }
    var start = n / 2u;
    while start > 0u {
        start -= 1u;
        sift_down(base, start, n);
    }
    var end = n;
    while end > 1u {
        end -= 1u;
        let t = scratch[base];
        scratch[base] = scratch[base + end];
        scratch[base + end] = t;
        sift_down(base, 0u, end);
    }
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

// `kpi::percentile` of one sorted segment.
fn percentile(base: u32, n: u32, p: u32) -> f32 {
    if n == 0u {
        return 0.0;
    }
    let r = percentile_rank(n, p);
    let a = scratch[base + r.lo];
    return a + r.frac * (scratch[base + r.hi] - a);
}

// The value at `rank` of the union of the three sorted region segments starting at `base +
// seg_start[r]` with `len[r]` values: a three-way merge walked up to that rank.
fn merged_at(base: u32, len: array<u32, 3>, rank: u32) -> f32 {
    var pos = array<u32, 3>(0u, 0u, 0u);
    var v = 0.0;
    for (var t = 0u; t <= rank; t++) {
        var pick = 3u;
        for (var r = 0u; r < 3u; r++) {
            if pos[r] < len[r] {
                let x = scratch[base + P.seg_start[r] + pos[r]];
                if pick == 3u || x < v {
                    pick = r;
                    v = x;
                }
            }
        }
        pos[pick] += 1u;
    }
    return v;
}

fn merged_percentile(base: u32, len: array<u32, 3>, p: u32) -> f32 {
    let n = len[0] + len[1] + len[2];
    if n == 0u {
        return 0.0;
    }
    let r = percentile_rank(n, p);
    let a = merged_at(base, len, r.lo);
    return a + r.frac * (merged_at(base, len, r.hi) - a);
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
// guarded by `< P.n_macro`) so that compilers unroll them and they cost no loop budget.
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

    let nc = P.n_macro;
    let base_dl = i * P.scratch_stride;
    let base_ul = base_dl + P.n_mc;
    // Per region R1..R3 (index r - 1): users, dropped DL / UL, served DL / UL.
    var n_users_r = array<u32, 3>(0u, 0u, 0u);
    var dropped_dl = array<u32, 3>(0u, 0u, 0u);
    var dropped_ul = array<u32, 3>(0u, 0u, 0u);
    var served_dl = array<u32, 3>(0u, 0u, 0u);
    var served_ul = array<u32, 3>(0u, 0u, 0u);
    var sum_dl = Kahan(0.0, 0.0);
    var sum_ul = Kahan(0.0, 0.0);
    for (var u = 0u; u < P.n_users; u++) {
        let usr = users[u];
        load_cand_users(u);
        let a = associate(usr);
        let on_uav = a.cell >= nc;
        let pm = macro_dl_power(u, usr);
        let pu = uav_dl_power(select(UAV_CELLS, a.cell - nc, on_uav));
        var rates: vec2<f32>;
        if on_uav {
            rates = uav_user_rates(u, usr, a.cell - nc, a.p_ul, pm, pu);
        } else {
            rates = macro_user_rates(u, usr, a.cell, a.p_ul, pm, pu);
        }
        let dl = rates.x / 1e6;
        let ul = rates.y / 1e6;
        sum_dl = kahan_add(sum_dl, max(dl, 0.0));
        sum_ul = kahan_add(sum_ul, max(ul, 0.0));
        if usr.region > 0u {
            let r = usr.region - 1u;
            n_users_r[r] += 1u;
            if rates.x < 0.0 {
                dropped_dl[r] += 1u;
            } else {
                scratch[base_dl + P.seg_start[r] + served_dl[r]] = dl;
                served_dl[r] += 1u;
            }
            if rates.y < 0.0 {
                dropped_ul[r] += 1u;
            } else {
                scratch[base_ul + P.seg_start[r] + served_ul[r]] = ul;
                served_ul[r] += 1u;
            }
        }
    }

    var o: GpuKpis;
    for (var r = 0u; r < 3u; r++) {
        sort_segment(base_dl + P.seg_start[r], served_dl[r]);
        sort_segment(base_ul + P.seg_start[r], served_ul[r]);
        let n = f32(max(n_users_r[r], 1u));
        o.region[r][0] = f32(dropped_dl[r]) / n;
        o.region[r][1] = f32(dropped_ul[r]) / n;
        o.region[r][2] = percentile(base_dl + P.seg_start[r], served_dl[r], 5u);
        o.region[r][3] = percentile(base_ul + P.seg_start[r], served_ul[r], 5u);
        o.region[r][4] = percentile(base_dl + P.seg_start[r], served_dl[r], 50u);
        o.region[r][5] = percentile(base_ul + P.seg_start[r], served_ul[r], 50u);
    }
    let n_mc = f32(max(n_users_r[0] + n_users_r[1] + n_users_r[2], 1u));
    o.mc[0] = f32(dropped_dl[0] + dropped_dl[1] + dropped_dl[2]) / n_mc;
    o.mc[1] = f32(dropped_ul[0] + dropped_ul[1] + dropped_ul[2]) / n_mc;
    o.mc[2] = merged_percentile(base_dl, served_dl, 5u);
    o.mc[3] = merged_percentile(base_ul, served_ul, 5u);
    o.mc[4] = merged_percentile(base_dl, served_dl, 50u);
    o.mc[5] = merged_percentile(base_ul, served_ul, 50u);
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
