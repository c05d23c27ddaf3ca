// Cell loads and activity (SPEC.md 6-7): users per cell, the UAVs' users booked on their
// donors, and the macro cells silent in the access and backhaul slots. Twin of
// src/link/cells.rs (`Load`, `Silent`).

fn active_access(c: u32) -> bool {
    return n_macro_load[c] > 0u;
}

fn active_backhaul(c: u32) -> bool {
    return n_macro_load[c] > 0u || b_donor[c] > 0u;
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
