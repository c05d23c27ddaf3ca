// Association (SPEC.md 6): each user attaches to the cell of the highest biased RSRP, its
// best macro cell or one of the placement's UAV candidates. Twin of src/link/associate.rs.

// A user's serving cell (macro cell index, or n_macro + 3m + s for UAV m's sector s) and
// its UL power [mW].
struct Assoc {
    cell: u32,
    p_ul: f32,
}

// Where user u's row for UAV m's candidate sits in `cand_users`.
fn cand_user(m: u32, u: u32) -> u32 {
    return cand[m] * P.n_users + u;
}

// User u's rows of the placement's candidates into `cu`, once per pass and user: the
// association, the UL sums and the DL powers all read them.
fn load_cand_users(u: u32) {
    for (var m = 0u; m < UAVS; m++) {
        cu[m] = cand_users[cand_user(m, u)].gain_rsrp;
    }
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
