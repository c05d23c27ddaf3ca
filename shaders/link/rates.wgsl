// Spectral efficiency, backhaul and user rates (SPEC.md 7). Twin of src/link/rates.rs.

// Branch-free: both sides of a branch run on a SIMD adapter whenever its lanes disagree.
fn spectral_efficiency(sinr: f32, dir: u32) -> f32 {
    let shannon = log2(1.0 + sinr);
    let truncated = select(min(P.trunc_att_min[dir] * shannon, P.trunc_max[dir]), 0.0,
                           sinr < P.trunc_att_min[2u + dir]);
    return select(truncated, shannon, P.truncated == 0u);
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

// A UAV's backhaul to its donor: DL and UL SINR [linear] and rate [bit/s] (`Backhaul` of
// src/link/rates.rs).
struct Backhaul {
    sinr_dl: f32,
    sinr_ul: f32,
    rate_dl: f32,
    rate_ul: f32,
}

// UAV m's backhaul to its donor; zero for a UAV without users.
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
