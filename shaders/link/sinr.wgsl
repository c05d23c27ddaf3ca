// DL powers and SINRs of a user (SPEC.md 7): the macro cells and UAV sectors on air, and
// the user's SINRs in the slots it is served in. Twin of src/link/sinr.rs.

// DL power at user `u` from the macro cells on air [mW], for the three slots src/link/sinr.rs asks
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
