// The cell counts and UL interference sums at the macro cells and UAV sectors (SPEC.md 7).
// Twin of src/link/ul.rs.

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

// User `u` of the overlap list of UAVs a and b: each candidate that can take it booked it
// in the sums `ul_interference` starts from, but it is on the one `associate` picks. Takes
// it back out of the others' (the losers'): their sector counts, the count of the macro
// cell it left, the UL moves at the macro cells and the UL2 changes at every UAV sector.
fn undo_losers(u: u32, a: u32, b: u32) {
    let row = users[u].on_macro;
    let usr = bitcast<vec4<f32>>(row);
    let best_macro = row.z;
    let pm = usr.y;
    load_cand_users(u);
    var takes: array<bool, UAVS>;
    for (var m = 0u; m < UAVS; m++) {
        takes[m] = cu[m].w > usr.x;
    }
    // A user several UAVs can take is in the list of each pair of them; the first pair in
    // pair order undoes it: (a, b) skips it when a UAV before b other than a takes it.
    for (var m = 0u; m < b; m++) {
        if m != a && takes[m] {
            return;
        }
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

// The `GpuPair` of UAV m's candidate and UAV o's (o != m): the row of m's candidate, and
// o's candidate among the candidates of the UAVs other than m (`cand_sums::PairIndex`).
fn pair_of(m: u32, o: u32) -> u32 {
    let n_m = P.counts[m / 4u][m % 4u];
    let k = cand[m] - P.offsets[m / 4u][m % 4u];
    let row = P.pair_rows[m / 4u][m % 4u] + k * (P.n_cand - n_m);
    return row + select(cand[o], cand[o] - n_m, o > m);
}

// The cell counts and both UL sums of `ul_interference`: the macro receivers (the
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
                undo_losers(overlap[t], a, b);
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
