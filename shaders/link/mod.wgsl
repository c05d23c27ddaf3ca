// One placement per invocation (SPEC.md 6-8). Twin of src/link/: the same stages in files of
// the same stems (associate, cells, ul, sinr, rates; this file is mod.rs's `evaluate`), the
// same steps in the same order, the same function names; f32 where the CPU has f64.
// Placement-independent data come from src/phase/gains.rs, cast to f32 on the host after
// their totals were summed in f64, so the per-placement work stays "subtract what changed"
// exactly as on the CPU. WGSL has no #include: the host joins the generated constants,
// types.wgsl, one of rates_private.wgsl / rates_scratch.wgsl, this file, the stages and
// kpi.wgsl into one module (src/backend/gpu/shaders.rs).
//
// Deviations from the CPU, and why:
// - The CPU keeps each user's serving cell and UL power in a per-thread buffer; here that
//   would be 2 words per user per invocation, so `associate` is recomputed in each pass
//   over the users from the (candidate, user) rows the pass loads anyway.
// - The host orders the users: the MC users region by region, then the other users some
//   candidate can take, then the users no candidate can take (`n_takeable` on). Those last
//   never change cell, so the rate passes give them the macro-user formulas only; each MC
//   region's users are one loop, whose region is known.
// - Storage loads are the expensive instruction on software adapters (Mesa's llvmpipe loads
//   lane by lane, in branches not taken too), so what a pass needs of a user or of a
//   (candidate, user) pair is one 16-byte row, the per-cell terms of the rates are tables in
//   private memory, and the silent cells are lists (usually empty) rather than a test per
//   cell and user.
// - The percentiles come from selecting ranks (`select_rank` in kpi.wgsl), not from
//   sorting: about 3n buffer accesses where a sort needs n log n.
// - Every loop must end by itself: naga's loop counters are off (`runtime_checks` in
//   src/backend/gpu/device.rs), since they cost a sizeable share of a table on lavapipe.
//
// Not a deviation: the cell counts and UL sums (`ul_interference`) start from sums per
// candidate, as if it were the only UAV (`GpuCand`, `GpuPair`: f32 copies of
// src/phase/cand_sums.rs), and visit only the users two or more of the placement's
// candidates can take, as on the CPU.

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> users: array<GpuUser>;
// g_mu of user u and macro cell c at [u * MACRO_ROWS + c / 4][c % 4].
@group(0) @binding(2) var<storage, read> g_um: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> cand_users: array<GpuCandUser>;
@group(0) @binding(4) var<storage, read> cands: array<GpuCand>;
@group(0) @binding(5) var<storage, read> pairs: array<GpuPair>;
@group(0) @binding(6) var<storage, read_write> out: array<GpuKpis>;
// Binding 7 and the served MC users' rates: rates_scratch.wgsl or rates_private.wgsl.
// The users two candidates of different UAVs can both take, pair after pair (`GpuPair`).
@group(0) @binding(8) var<storage, read> overlap: array<u32>;

// Per-invocation state of the stages, private rather than passed by value so that no
// function copies the arrays: `Load` (cells), `UlInterference` (ul) and `Silent` (cells) of
// src/link/.
var<private> cand: array<u32, UAVS>;
var<private> n_macro_load: array<u32, MAX_MACRO>;
var<private> n_uav_load: array<u32, UAV_CELLS>;
var<private> b_load: array<u32, UAVS>;
var<private> b_donor: array<u32, MAX_MACRO>;
// UL1 and UL2 interference at macro cell c: [c / 4][c % 4] (rows of four for `undo_moves`).
var<private> i1: array<vec4<f32>, MACRO_ROWS>;
var<private> i2: array<vec4<f32>, MACRO_ROWS>;
var<private> i2_uav: array<f32, UAV_CELLS>;
var<private> silent_access: array<u32, MAX_MACRO>;
var<private> n_silent_access: u32;
var<private> silent_backhaul: array<u32, MAX_MACRO>;
var<private> n_silent_backhaul: u32;
// The current user's row (g_au of sectors 0..2, biased RSRP) of each UAV's candidate
// (`load_cand_users`).
var<private> cu: array<vec4<f32>, UAVS>;
var<private> bh: array<Backhaul, UAVS>;
// What a user's rates need of its cell, one row per cell so that a user reads one
// (`cell_rows`). Macro cell: share1, share2, 1 / (share1 (I1 + N)), 1 / (share2 (I2 + N)).
var<private> macro_cell: array<vec4<f32>, MAX_MACRO>;
// UAV cell: share, 1 / (share (I2 + N)), DL and UL backhaul rate per user of its UAV.
var<private> uav_cell: array<vec4<f32>, UAV_CELLS>;
// Bit m: UAV m's DL (UL) backhaul SINR is below the drop threshold.
var<private> bh_dropped: vec2<u32>;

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

// The loops inside the per-user passes have constant trip counts (MAX_MACRO, UAVS — the
// module's UAV count, src/backend/gpu/shaders.rs —, SECTORS,
// guarded by `< P.n_macro`) so that compilers unroll them and they cost no loop budget; the
// silent-cell lists are the exception, and they are empty unless a macro cell has no users.
@compute @workgroup_size(WORKGROUP_SIZE)
fn evaluate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= P.n_placements {
        return;
    }
    // The index's digits, the last UAV's fastest (src/placement.rs).
    var rest = P.first + i;
    for (var k = UAVS; k > 0u; k--) {
        let m = k - 1u;
        let n = P.counts[m / 4u][m % 4u];
        cand[m] = P.offsets[m / 4u][m % 4u] + rest % n;
        rest /= n;
    }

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
    // The MC regions R1..R3.
    for (var r = 0u; r < REGIONS; r++) {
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
