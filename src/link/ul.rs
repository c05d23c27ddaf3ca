//! UL interference (SPEC.md 7) at every receiver: UL1 at the macro cells (their users and
//! the UAVs' backhaul), UL2 at the macro cells and at the UAV sectors on air (every user
//! outside the cell). From the candidates' sums with the cell counts when the candidates
//! differ (`ul_interference`), else user by user (`ul_interference_per_user`).

use super::cells::{book_on_donors, empty_load, Load, Silent};
use crate::layout::{MAX_MACRO, MAX_UAVS, SECTORS, UAV_CELLS};
use crate::phase::gains::{PhaseGains, MACRO_ROW, UAV_ROW};
use crate::phase::CandidateSums;

/// UL interference at every receiver [mW] (SPEC.md 7), for up to `J` UAV cells (as `Load`).
#[derive(Debug, Clone, Copy)]
pub struct UlInterference<const J: usize = UAV_CELLS> {
    /// UL1 at macro c: users of other macro cells and UAVs of other donors.
    pub i1: [f64; MAX_MACRO],
    /// UL2 at macro c: every user outside c.
    pub i2: [f64; MAX_MACRO],
    /// UL2 at UAV sector (m, s): every user outside it.
    pub i2_uav: [f64; J],
}

/// UL interference at every receiver, user by user: the reference `ul_interference` is
/// checked against, and the path for placements that repeat a candidate. Starts from all
/// users at their macro power (the phase's totals), then moves the UAV users — they leave
/// UL1, change power in UL2, and at their own UAV sector are no interference at all — and
/// adds the UAVs' UL1 backhaul. The totals are f64 sums, so taking a sector's own (strong)
/// users back out of them loses nothing that matters.
#[inline(always)]
pub fn ul_interference_per_user<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load<J>,
    q: &Silent<J>,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> UlInterference<J> {
    let nc = g.n_macro();
    let [mut i1, mut i2] = [[0.0; MACRO_ROW]; 2];
    i1[..nc].copy_from_slice(&g.ul_macro_users_mw);
    i2[..nc].copy_from_slice(&g.ul_macro_users_mw);
    for &u in uav_users {
        let u = u as usize;
        // u leaves UL1 and changes from its macro to its UAV power in UL2, except at its
        // own best macro cell, whose totals never held it: there it only appears in UL2.
        // A fixed-width row with the exception as a lane mask, so the loop vectorises.
        let (pm, pu, b) = (g.p_ul_macro_mw[u], p_ul[u], g.best_macro[u] as usize);
        let gains: &[f64; MACRO_ROW] = g.g_um[u * MACRO_ROW..][..MACRO_ROW].try_into().unwrap();
        for c in 0..MACRO_ROW {
            let (w1, w2) = if c == b { (0.0, pu) } else { (pm, pu - pm) };
            i1[c] -= w1 * gains[c];
            i2[c] += w2 * gains[c];
        }
    }
    let mut ui = UlInterference {
        i1: i1[..MAX_MACRO].try_into().unwrap(),
        i2: i2[..MAX_MACRO].try_into().unwrap(),
        i2_uav: [0.0; J],
    };
    if !cand.is_empty() {
        ui.i2_uav = ul_uav_sectors(g, cand, q, uav_users, cell, p_ul);
    }
    add_backhaul_ul1(g, cand, load, &mut ui.i1);
    ui
}

/// The UAVs' UL1 backhaul at the macro cells other than their donor [mW], for the UAVs
/// with users.
#[inline(always)]
fn add_backhaul_ul1<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    load: &Load<J>,
    i1: &mut [f64; MAX_MACRO],
) {
    for (m, &k) in cand.iter().enumerate() {
        if load.b[m] == 0 {
            continue;
        }
        let d = g.donor[k] as usize;
        for v in (0..g.n_macro()).filter(|v| *v != d) {
            i1[v] += g.p_bh_ul_mw[k] * g.g_bh(k, v);
        }
    }
}

/// Cell loads and UL interference of a placement (SPEC.md 6-7) from the candidates' sums
/// (`CandidateSums`): each candidate's counts and UL moves as if it were the only UAV on air,
/// what its users change at the other candidates' sectors, and then the users two or three
/// of them can take, handed back by the candidates that lost them (`undo_losers`). It visits
/// only those users where `cell_load` and `ul_interference_per_user` visit every UAV user,
/// and gives their numbers to rounding. Twin of `ul_interference` in shaders/link/ul.wgsl.
/// The candidates must differ (`distinct`). `J` UAV cells and `L` sector lanes
/// (`UAV_ROW` per UAV) hold the placement's UAVs.
#[inline(always)]
pub fn ul_interference<const J: usize, const L: usize>(
    g: &PhaseGains,
    cs: &CandidateSums,
    cand: &[usize],
    cell: &[u32],
) -> (Load<J>, UlInterference<J>) {
    let mut acc = candidates_alone::<J, L>(g, cs, cand);
    undo_overlaps(g, cs, cand, cell, &mut acc);
    let mut load = acc.load;
    book_on_donors(g, cand, &mut load);
    let mut ui = UlInterference {
        i1: acc.i1[..MAX_MACRO].try_into().unwrap(),
        i2: acc.i2[..MAX_MACRO].try_into().unwrap(),
        i2_uav: std::array::from_fn(|j| acc.i2_uav[UAV_ROW * (j / SECTORS) + j % SECTORS]),
    };
    for (i2, n) in ui.i2_uav.iter_mut().zip(&load.n_uav) {
        if *n == 0 {
            *i2 = 0.0;
        }
    }
    add_backhaul_ul1(g, cand, &load, &mut ui.i1);
    (load, ui)
}

/// The phase's totals plus each candidate's sums as if it were the only UAV, and what each
/// one's users change at the others' sectors: `ul_interference` before the overlap users.
#[inline(always)]
fn candidates_alone<const J: usize, const L: usize>(
    g: &PhaseGains,
    cs: &CandidateSums,
    cand: &[usize],
) -> UlSums<J, L> {
    let nc = g.n_macro();
    let mut acc = UlSums {
        load: empty_load(),
        i1: [0.0; MACRO_ROW],
        i2: [0.0; MACRO_ROW],
        i2_uav: [0.0; L],
    };
    acc.load.n_macro[..nc].copy_from_slice(&g.n_best_macro);
    acc.i1[..nc].copy_from_slice(&g.ul_macro_users_mw);
    acc.i2[..nc].copy_from_slice(&g.ul_macro_users_mw);
    for (m, &k) in cand.iter().enumerate() {
        let rows = k * MACRO_ROW..(k + 1) * MACRO_ROW;
        let (ul1, ul2) = (
            &cs.ul1_moves_mw[rows.clone()],
            &cs.ul2_moves_mw[rows.clone()],
        );
        for c in 0..MACRO_ROW {
            acc.i1[c] += ul1[c];
            acc.i2[c] += ul2[c];
        }
        // A user two candidates can take is counted off its macro cell twice here and
        // given back once by `undo_losers`: wrapping arithmetic, exact in the end.
        let taken = &cs.n_alone_macro[rows][..MAX_MACRO];
        for (n, t) in acc.load.n_macro.iter_mut().zip(taken) {
            *n = n.wrapping_sub(*t);
        }
        for s in 0..SECTORS {
            acc.load.n_uav[SECTORS * m + s] = cs.n_alone[k * SECTORS + s];
            acc.i2_uav[UAV_ROW * m + s] = cs.ul_alone_mw[k * SECTORS + s];
        }
    }
    for (m, &k) in cand.iter().enumerate() {
        for (_, &o) in cand.iter().enumerate().filter(|(o, _)| *o != m) {
            for (s, d) in cs.moves_at(o, k).iter().enumerate() {
                acc.i2_uav[UAV_ROW * m + s] += d;
            }
        }
    }
    acc
}

/// What `ul_interference` adds up: the cell counts and the UL sums at the macro cells and
/// at the UAV sectors, in padded rows (`MACRO_ROW`; `UAV_ROW` per UAV, `L` lanes) [mW].
struct UlSums<const J: usize, const L: usize> {
    load: Load<J>,
    i1: [f64; MACRO_ROW],
    i2: [f64; MACRO_ROW],
    i2_uav: [f64; L],
}

/// The UAV sectors in `UAV_ROW`-padded rows, UAV after UAV.
pub(super) const UAV_LANES: usize = MAX_UAVS * UAV_ROW;

/// `undo_losers` of every user in the overlap lists of the candidates' pairs. A user
/// several candidates can take is in the list of each pair of them; the first pair of them
/// (in pair order) undoes it, the others skip it.
#[inline(always)]
fn undo_overlaps<const J: usize, const L: usize>(
    g: &PhaseGains,
    cs: &CandidateSums,
    cand: &[usize],
    cell: &[u32],
    acc: &mut UlSums<J, L>,
) {
    let slots = uav_slots(cand);
    for a in 0..cand.len() {
        for b in a + 1..cand.len() {
            // The UAVs before b other than a, as bits: any of them taking a user means an
            // earlier pair's list undoes it.
            let earlier = ((1u32 << b) - 1) & !(1u32 << a);
            for &u in cs.overlap(cand[a], cand[b]) {
                undo_losers(g, (cand, &slots), cell, (u as usize, earlier), acc);
            }
        }
    }
}

/// User u of the overlap list of two of the candidates: every candidate that can take it
/// booked it in its sums, but it is on the one `associate` picked (its `cell`). Takes it back
/// out of the others' (the losers'): their sector counts, the count of its best macro cell,
/// the UL moves at the macro cells and the UL2 changes at every UAV sector. `slots`: the
/// placement's `uav_slots`; `earlier`: the UAVs (bits) whose taking u means an earlier
/// pair's list holds it too and undoes it.
#[inline(always)]
fn undo_losers<const J: usize, const L: usize>(
    g: &PhaseGains,
    (cand, slots): (&[usize], &[usize; MAX_UAVS]),
    cell: &[u32],
    (u, mut earlier): (usize, u32),
    acc: &mut UlSums<J, L>,
) {
    let n = g.n_users;
    let takes = |m: usize| g.rsrp_uav_mw[cand[m] * n + u] > g.rsrp_macro_mw[u];
    while earlier != 0 {
        if takes(earlier.trailing_zeros() as usize) {
            return;
        }
        earlier &= earlier - 1;
    }
    let won = (cell[u] as usize - g.n_macro()) / SECTORS;
    let (b, pm) = (g.best_macro[u] as usize, g.p_ul_macro_mw[u]);
    // The sector gains as `L` lanes, the padding's gains 0, so that the loop over them
    // vectorises.
    let sector_gains: [f64; L] =
        std::array::from_fn(|l| g.g_ua_row(u, slots[l / UAV_ROW])[l % UAV_ROW]);
    let (mut n_lost, mut p_lost) = (0.0, 0.0);
    for m in (0..cand.len()).filter(|&m| m != won && takes(m)) {
        let ku = cand[m] * n + u;
        let p = g.p_ul_uav_mw[ku];
        let sector = g.best_sector[ku] as usize;
        acc.load.n_uav[SECTORS * m + sector] -= 1;
        acc.load.n_macro[b] = acc.load.n_macro[b].wrapping_add(1);
        n_lost += 1.0;
        p_lost += p;
        let own = UAV_ROW * m + sector;
        for (l, gain) in sector_gains.iter().enumerate() {
            let w = if l == own { -pm } else { p - pm };
            acc.i2_uav[l] -= w * gain;
        }
    }
    let gains: &[f64; MACRO_ROW] = g.g_um[u * MACRO_ROW..][..MACRO_ROW].try_into().unwrap();
    for (c, gain) in gains.iter().enumerate() {
        let t = if c == b { 0.0 } else { pm } * gain;
        acc.i1[c] += n_lost * t;
        acc.i2[c] -= p_lost * gain - n_lost * t;
    }
}

/// Whether no candidate appears twice (what `ul_interference` needs).
#[inline(always)]
pub(super) fn distinct(cand: &[usize]) -> bool {
    (0..cand.len()).all(|a| (a + 1..cand.len()).all(|b| cand[a] != cand[b]))
}

/// The candidate of each UAV slot; the slots beyond the placement's UAVs borrow a real
/// candidate, whose sectors are never on air.
#[inline(always)]
fn uav_slots(cand: &[usize]) -> [usize; MAX_UAVS] {
    std::array::from_fn(|m| cand.get(m).copied().unwrap_or(0))
}

/// UL2 interference at the nine UAV sectors, 0 at those without users: the phase's total
/// at macro power, with each UAV user moved to its UAV power and taken out of its own
/// sector. All nine sums in one pass over the UAV users, over each UAV's padded row of
/// sector gains (the sectors without users are computed too and dropped at the end).
#[inline(always)]
fn ul_uav_sectors<const J: usize>(
    g: &PhaseGains,
    cand: &[usize],
    q: &Silent<J>,
    uav_users: &[u32],
    cell: &[u32],
    p_ul: &[f64],
) -> [f64; J] {
    const LANES: usize = UAV_LANES;
    let nc = g.n_macro() as u32;
    let k = uav_slots(cand);
    // Lane l is UAV l / 4's sector l % 4: its UAV cell index, and none for the padding.
    let cell_of: [u32; LANES] = std::array::from_fn(|l| match l % UAV_ROW < SECTORS {
        true => (SECTORS * (l / UAV_ROW) + l % UAV_ROW) as u32,
        false => u32::MAX,
    });
    let mut i2: [f64; LANES] = std::array::from_fn(|l| match cell_of[l] {
        u32::MAX => 0.0,
        _ => g.ul_sector_macro_mw[k[l / UAV_ROW] * SECTORS + l % UAV_ROW],
    });
    for &u in uav_users {
        let u = u as usize;
        let (pm, pu, own) = (g.p_ul_macro_mw[u], p_ul[u], cell[u].wrapping_sub(nc));
        let row = g.g_ua_user(u);
        let gains: [f64; LANES] =
            std::array::from_fn(|l| row[k[l / UAV_ROW] * UAV_ROW + l % UAV_ROW]);
        for l in 0..LANES {
            // The padding lanes' gains are 0, whatever weight they get.
            let w = if cell_of[l] == own { -pm } else { pu - pm };
            i2[l] += w * gains[l];
        }
    }
    let mut out = [0.0; J];
    for &(_, j) in &q.uav_on[..q.n_uav_on] {
        out[j] = i2[UAV_ROW * (j / SECTORS) + j % SECTORS];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::associate::{associate, associate_all, uav_users_of, Association};
    use super::super::cells::silent_cells;
    use super::*;
    use crate::backend::cpu::global_candidates;
    use crate::mobility::phase_users;
    use crate::phase::Phase;
    use crate::placement::Placements;
    use crate::Scenario;

    /// Cell loads and UL interference straight from their definitions (SPEC.md 6-7), user
    /// by user with `associate`: the reference both UL paths are checked against.
    fn loads_and_ul_by_definition(g: &PhaseGains, cand: &[usize]) -> (Load, UlInterference) {
        let (n, nc) = (g.n_users, g.n_macro());
        let on: Vec<(u32, f64)> = (0..n).map(|u| associate(g, cand, u)).collect();
        let mut l = empty_load();
        for &(c, _) in &on {
            match (c as usize).checked_sub(nc) {
                Some(j) => l.n_uav[j] += 1,
                None => l.n_macro[c as usize] += 1,
            }
        }
        book_on_donors(g, cand, &mut l);
        let mut ui = UlInterference {
            i1: [0.0; MAX_MACRO],
            i2: [0.0; MAX_MACRO],
            i2_uav: [0.0; UAV_CELLS],
        };
        for (u, &(cell, p)) in on.iter().enumerate() {
            for c in (0..nc).filter(|&c| c != cell as usize) {
                ui.i2[c] += p * g.g_mu(c, u);
                // In UL1 only the macro users send (the UAV users are served in UL2).
                if (cell as usize) < nc {
                    ui.i1[c] += p * g.g_mu(c, u);
                }
            }
            for (m, &k) in cand.iter().enumerate() {
                for s in (0..SECTORS).filter(|&s| nc + SECTORS * m + s != cell as usize) {
                    ui.i2_uav[SECTORS * m + s] += p * g.g_au(k, s, u);
                }
            }
        }
        for (i2, n) in ui.i2_uav.iter_mut().zip(&l.n_uav) {
            if *n == 0 {
                *i2 = 0.0;
            }
        }
        add_backhaul_ul1(g, cand, &l, &mut ui.i1);
        (l, ui)
    }

    #[test]
    fn ul_interference_from_the_sums_is_the_definition() {
        // The candidates' sums plus the losers handed back must give every count exactly and
        // every UL sum to rounding, as must the user-by-user path; the scenarios take in
        // macro cells without users (60 users) and shadow fading.
        let scenarios = [
            "",
            "[users]\ncount = 60\n",
            "[propagation]\nprofile = \"38901\"\nshadow_fading = true\n",
            // Four UAVs, the last close to the first and the third: users three can take.
            "[candidates]\nuavs = 4\nuav4 = { x_m = [0.0, 171.0], y_m = [-85.0, 85.0] }\n",
        ];
        // Relative to interference plus noise, what a SINR divides by: a cell whose true
        // sum is ~0 may keep a residue of the cancelled terms far below the noise.
        let close = |a: &[f64], b: &[f64], noise: f64, what: &str| {
            for (x, y) in a.iter().zip(b) {
                let scale = x.abs().max(y.abs()) + noise;
                assert!((x - y).abs() <= 1e-9 * scale, "{what}: {a:?} against {b:?}");
            }
        };
        let (mut twice, mut thrice) = (0, 0);
        for toml in scenarios {
            let s = Scenario::from_toml(toml).unwrap();
            let p = Placements::new(&s);
            let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
            let g = &ph.gains;
            let (mut a, mut uav_users) = (Association::default(), Vec::new());
            let noise = g.consts.noise_mw;
            for i in (0..200).chain((200..p.len()).step_by(61)) {
                let cand = global_candidates(&p, i);
                associate_all(g, &cand, &mut a, false);
                let (load, ui) =
                    ul_interference::<UAV_CELLS, UAV_LANES>(g, &ph.sums, &cand, &a.now.cell);
                let (want, want_ui) = loads_and_ul_by_definition(g, &cand);
                let at = format!("{toml:?} placement {i}");
                assert_eq!(load.n_macro, want.n_macro, "{at}");
                assert_eq!(load.n_uav, want.n_uav, "{at}");
                assert_eq!((load.b, load.b_donor), (want.b, want.b_donor), "{at}");
                close(&ui.i1, &want_ui.i1, noise, &format!("{at} i1"));
                close(&ui.i2, &want_ui.i2, noise, &format!("{at} i2"));
                close(&ui.i2_uav, &want_ui.i2_uav, noise, &format!("{at} i2_uav"));
                uav_users_of(g.n_macro() as u32, &a.now.cell, &mut uav_users);
                let q = silent_cells(g, &cand, &load);
                let (cell, p_ul) = (&a.now.cell, &a.now.p_ul);
                let per_user =
                    ul_interference_per_user(g, &cand, &load, &q, &uav_users, cell, p_ul);
                close(
                    &per_user.i2_uav,
                    &want_ui.i2_uav,
                    noise,
                    &format!("{at} per user i2_uav"),
                );
                close(
                    &per_user.i1,
                    &want_ui.i1,
                    noise,
                    &format!("{at} per user i1"),
                );
                for u in 0..g.n_users {
                    let n = (0..cand.len())
                        .filter(|&m| g.rsrp_uav_mw[cand[m] * g.n_users + u] > g.rsrp_macro_mw[u])
                        .count();
                    twice += (n == 2) as usize;
                    thrice += (n == 3) as usize;
                }
            }
        }
        assert!(
            twice > 0 && thrice > 0,
            "users two ({twice}) and three ({thrice}) candidates can take"
        );
    }
}
