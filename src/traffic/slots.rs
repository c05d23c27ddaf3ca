//! The slot-by-slot simulation of one placement (docs/TRAFFIC.md §T3-T5): arrivals open
//! sessions, each slot serves the users with data left on its hop, in the slot's interference
//! case with only the active cells on air, and a session closes when its file has arrived.

use super::network::Network;
use crate::link::spectral_efficiency;
use crate::phase::PhaseTraffic;
use crate::scenario::TDD_SLOT_S;

/// The four interference cases of SPEC.md 6.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Case {
    /// Macros → users and UAV backhaul; UAVs receive.
    Dl1,
    /// Macros and UAVs → users.
    Dl2,
    /// Macro users → macros, UAVs → donors.
    Ul1,
    /// Every user → its own cell.
    Ul2,
}

impl Case {
    /// 0 for DL, 1 for UL.
    pub fn dir(self) -> usize {
        matches!(self, Case::Ul1 | Case::Ul2) as usize
    }

    /// Whether the slot carries UAV backhaul (DL1, UL1) rather than UAV access.
    pub fn backhaul(self) -> bool {
        matches!(self, Case::Dl1 | Case::Ul1)
    }

    /// Whether a UAV user's hop in this case is the first of its session (DL: the backhaul into
    /// the UAV; UL: the access into the UAV) rather than its second.
    fn first_hop(self) -> bool {
        matches!(self, Case::Dl1 | Case::Ul2)
    }
}

/// The eight slots of two DDUD periods (SPEC.md 6), slot k in case `FRAME[k % 8]`: the first
/// period carries the backhaul (DL1, DL1, UL1, DL1), the second the access (DL2, DL2, UL2,
/// DL2), giving DL1 = DL2 = 3/8 and UL1 = UL2 = 1/8 of the time (docs/TRAFFIC.md §T1).
pub const FRAME: [Case; 8] = [
    Case::Dl1,
    Case::Dl1,
    Case::Ul1,
    Case::Dl1,
    Case::Dl2,
    Case::Dl2,
    Case::Ul2,
    Case::Dl2,
];

/// One transfer of one file in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    pub user: u32,
    /// 0 = DL, 1 = UL.
    pub dir: u8,
    /// The slot it arrived in (it is served from this slot on).
    pub start: u32,
    /// The slot its last bit arrived in; None if unfinished at the end.
    pub end: Option<u32>,
    /// Bits delivered end to end [bit].
    pub delivered_bits: f64,
    /// Dropped at arrival (SPEC.md 7's rule at full load): never served.
    pub dropped: bool,
}

/// What one placement's simulation gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Every session, in the order they opened.
    pub sessions: Vec<Session>,
    /// [m][dir] bits UAV m's backhaul carried [bit].
    pub backhaul_bits: Vec<[f64; 2]>,
    /// Slots simulated.
    pub slots: usize,
}

/// No open session.
const NONE: u32 = u32::MAX;

/// [dir][u] rows of the users' transfers.
#[derive(Debug, Clone)]
struct Flows {
    /// Bits the first hop still has to carry (the whole file for a macro user).
    first: [Vec<f64>; 2],
    /// Bits waiting at the UAV for the second hop (always 0 for a macro user).
    relay: [Vec<f64>; 2],
    /// Bits of the open session delivered end to end, summed slot by slot (`file − first −
    /// relay` would lose the small slots of a large file to rounding).
    done: [Vec<f64>; 2],
    /// The index of the open session in `Outcome::sessions`, or `NONE`.
    open: [Vec<u32>; 2],
}

/// Per-slot counts and rows, reused across slots.
#[derive(Debug, Clone)]
struct SlotRows {
    /// Users served in this slot.
    active: Vec<u32>,
    /// [cell] active users attached to it (macro users in backhaul slots too).
    n_cell: Vec<u32>,
    /// [m] active users behind UAV m in a backhaul slot.
    b_uav: Vec<u32>,
    /// [c] active users behind the UAVs whose donor is c, in a backhaul slot.
    b_donor: Vec<u32>,
    /// [cell] on air (DL) or receiving (UL) in this slot.
    on: Vec<bool>,
    /// [cell] UL interference at the cell [mW].
    i_ul: Vec<f64>,
    /// [m] bits each active user behind UAV m gets over the backhaul in this slot [bit].
    bh_per_user: Vec<f64>,
}

/// Simulates placement network `net` under the phase's traffic `t` (docs/TRAFFIC.md §T3-T5).
pub fn simulate(net: &Network, t: &PhaseTraffic) -> Outcome {
    let mut out = Outcome {
        sessions: Vec::new(),
        backhaul_bits: vec![[0.0; 2]; net.uavs.len()],
        slots: t.slots,
    };
    let mut f = Flows::new(net.n_users());
    let mut r = slot_rows(net);
    let mut next = 0;
    for k in 0..t.slots {
        while next < t.arrivals.len() && t.arrivals[next].0 as usize == k {
            arrive(
                net,
                t,
                t.arrivals[next].1 as usize,
                k as u32,
                &mut f,
                &mut out,
            );
            next += 1;
        }
        let case = FRAME[k % FRAME.len()];
        serve(net, case, &mut f, &mut r, &mut out.backhaul_bits);
        close_finished(case, k as u32, &r.active, &mut f, &mut out, t.file_bits);
    }
    record_unfinished(&f, &mut out);
    out
}

impl Flows {
    /// No session open for any of `n` users.
    fn new(n: usize) -> Self {
        Flows {
            first: [vec![0.0; n], vec![0.0; n]],
            relay: [vec![0.0; n], vec![0.0; n]],
            done: [vec![0.0; n], vec![0.0; n]],
            open: [vec![NONE; n], vec![NONE; n]],
        }
    }
}

/// The bits every session still open at the end has delivered.
fn record_unfinished(f: &Flows, out: &mut Outcome) {
    for dir in 0..2 {
        for (u, &i) in f.open[dir].iter().enumerate() {
            if let Some(s) = session_mut(out, i) {
                s.delivered_bits = f.done[dir][u];
            }
        }
    }
}

/// Empty per-slot rows for `net`.
fn slot_rows(net: &Network) -> SlotRows {
    let (cells, m) = (net.n_cells(), net.uavs.len());
    SlotRows {
        active: Vec::with_capacity(net.n_users()),
        n_cell: vec![0; cells],
        b_uav: vec![0; m],
        b_donor: vec![0; net.n_macro],
        on: vec![false; cells],
        i_ul: vec![0.0; cells],
        bh_per_user: vec![0.0; m],
    }
}

/// The session at `i`, None for `NONE`.
fn session_mut(out: &mut Outcome, i: u32) -> Option<&mut Session> {
    (i != NONE).then(|| &mut out.sessions[i as usize])
}

/// An arrival of user `u` in slot `k` (docs/TRAFFIC.md §T2): ignored while the user has an
/// open session in either direction; else a DL and a UL session, each dropped at once where
/// the user is dropped in that direction.
fn arrive(net: &Network, t: &PhaseTraffic, u: usize, k: u32, f: &mut Flows, out: &mut Outcome) {
    if f.open[0][u] != NONE || f.open[1][u] != NONE {
        return;
    }
    for dir in 0..2 {
        let dropped = net.dropped[dir][u];
        if !dropped {
            f.open[dir][u] = out.sessions.len() as u32;
            f.first[dir][u] = t.file_bits[dir];
            f.done[dir][u] = 0.0;
        }
        out.sessions.push(Session {
            user: u as u32,
            dir: dir as u8,
            start: k,
            end: dropped.then_some(k),
            delivered_bits: 0.0,
            dropped,
        });
    }
}

/// One slot in `case`: who is active, which cells are on air, every active user's SINR and
/// bits (docs/TRAFFIC.md §T3-T4).
fn serve(net: &Network, case: Case, f: &mut Flows, r: &mut SlotRows, bh: &mut [[f64; 2]]) {
    count_active(net, case, f, r);
    match case {
        Case::Dl1 => dl1(net, f, r, bh),
        Case::Dl2 => dl2(net, f, r),
        Case::Ul1 => ul1(net, f, r, bh),
        Case::Ul2 => ul2(net, f, r),
    }
}

/// The active users of the slot (an open session in its direction) and their counts per cell; in a backhaul slot a UAV's
/// users count on the UAV and on its donor instead of on their sectors.
fn count_active(net: &Network, case: Case, f: &Flows, r: &mut SlotRows) {
    r.active.clear();
    r.n_cell.fill(0);
    r.b_uav.fill(0);
    r.b_donor.fill(0);
    for u in 0..net.n_users() {
        // Active while its session in the slot's direction is open, whatever its hop has
        // to carry in this slot (docs/TRAFFIC.md §T3).
        if f.open[case.dir()][u] == NONE {
            continue;
        }
        r.active.push(u as u32);
        let c = net.cell[u] as usize;
        match net.uav_of(c).filter(|_| case.backhaul()) {
            Some(m) => {
                r.b_uav[m] += 1;
                r.b_donor[net.uavs[m].donor] += 1;
            }
            None => r.n_cell[c] += 1,
        }
    }
}

/// Bits of a slot at `sinr` over the band share `share` in direction `dir` [bit]:
/// W · T · share · efficiency (eq. 7, or truncated Shannon).
#[inline]
fn slot_bits(net: &Network, share: f64, sinr: f64, dir: usize) -> f64 {
    let kc = &net.consts;
    kc.bandwidth_hz * TDD_SLOT_S * share * spectral_efficiency(kc, sinr, dir)
}

/// DL SINR of user `u` on `cell` with the cells `on` transmitting [linear].
#[inline]
fn dl_sinr(net: &Network, on: &[bool], cell: usize, u: usize) -> f64 {
    let i: f64 = (0..net.n_cells())
        .filter(|&j| on[j] && j != cell)
        .map(|j| net.p_tx_mw[j] * net.g(j, u))
        .sum();
    net.p_tx_mw[cell] * net.g(cell, u) / (i + net.consts.noise_mw)
}

/// A macro cell's band share in a backhaul slot: 1 / (n(c) + b(c)) over active users.
#[inline]
fn backhaul_share(r: &SlotRows, c: usize) -> f64 {
    1.0 / (r.n_cell[c] + r.b_donor[c]) as f64
}

/// Moves up to `bits` of user `u`'s hop in `case`: off the first hop into the UAV (`relay`)
/// or off the relay to the far end; returns the bits moved.
fn deliver(net: &Network, case: Case, f: &mut Flows, u: usize, bits: f64) -> f64 {
    let dir = case.dir();
    let on_uav = net.cell[u] as usize >= net.n_macro;
    let from = if !on_uav || case.first_hop() {
        &mut f.first[dir][u]
    } else {
        &mut f.relay[dir][u]
    };
    let moved = bits.min(*from);
    *from -= moved;
    if on_uav && case.first_hop() {
        f.relay[dir][u] += moved;
    } else {
        f.done[dir][u] += moved;
    }
    moved
}

/// DL1: macro cells with active users or active backhaul users behind them transmit; macro
/// users and the UAVs' backhaul are served, UAV users' bits go into their UAV.
fn dl1(net: &Network, f: &mut Flows, r: &mut SlotRows, bh: &mut [[f64; 2]]) {
    let nc = net.n_macro;
    for c in 0..net.n_cells() {
        r.on[c] = c < nc && (r.n_cell[c] > 0 || r.b_donor[c] > 0);
    }
    for (m, b) in net.uavs.iter().enumerate() {
        r.bh_per_user[m] = 0.0;
        if r.b_uav[m] == 0 {
            continue;
        }
        let i: f64 = (0..nc)
            .filter(|&j| r.on[j] && j != b.donor)
            .map(|j| net.p_tx_mw[j] * b.g_bh[j])
            .sum();
        let sinr = net.p_tx_mw[b.donor] * b.g_bh[b.donor] / (i + net.consts.noise_mw);
        r.bh_per_user[m] = slot_bits(net, backhaul_share(r, b.donor), sinr, 0);
    }
    for i in 0..r.active.len() {
        let u = r.active[i] as usize;
        let c = net.cell[u] as usize;
        match net.uav_of(c) {
            Some(m) => bh[m][0] += deliver(net, Case::Dl1, f, u, r.bh_per_user[m]),
            None => {
                let bits = slot_bits(net, backhaul_share(r, c), dl_sinr(net, &r.on, c, u), 0);
                deliver(net, Case::Dl1, f, u, bits);
            }
        }
    }
}

/// DL2: every cell with an active user transmits; each active user gets 1/n of its cell.
fn dl2(net: &Network, f: &mut Flows, r: &mut SlotRows) {
    for c in 0..net.n_cells() {
        r.on[c] = r.n_cell[c] > 0;
    }
    for i in 0..r.active.len() {
        let u = r.active[i] as usize;
        let c = net.cell[u] as usize;
        let share = 1.0 / r.n_cell[c] as f64;
        let bits = slot_bits(net, share, dl_sinr(net, &r.on, c, u), 0);
        deliver(net, Case::Dl2, f, u, bits);
    }
}

/// UL1: active macro users and the UAVs with active backhaul users transmit to the macro
/// cells; I at macro v = their power through their gain to v, from outside cell v.
fn ul1(net: &Network, f: &mut Flows, r: &mut SlotRows, bh: &mut [[f64; 2]]) {
    let (nc, noise) = (net.n_macro, net.consts.noise_mw);
    for v in 0..nc {
        let users: f64 = r
            .active
            .iter()
            .map(|&u| u as usize)
            .filter(|&u| net.cell[u] as usize != v && net.uav_of(net.cell[u] as usize).is_none())
            .map(|u| net.p_ul_mw[u] * net.g(v, u))
            .sum();
        let uavs: f64 = (net.uavs.iter().enumerate())
            .filter(|(m, b)| r.b_uav[*m] > 0 && b.donor != v)
            .map(|(_, b)| b.p_ul_mw * b.g_bh[v])
            .sum();
        r.i_ul[v] = users + uavs;
    }
    for (m, b) in net.uavs.iter().enumerate() {
        r.bh_per_user[m] = 0.0;
        if r.b_uav[m] == 0 {
            continue;
        }
        let d = b.donor;
        let share = r.b_uav[m] as f64 * backhaul_share(r, d);
        let sinr = b.p_ul_mw * b.g_bh[d] / (share * (r.i_ul[d] + noise));
        r.bh_per_user[m] = slot_bits(net, share, sinr, 1) / r.b_uav[m] as f64;
    }
    for i in 0..r.active.len() {
        let u = r.active[i] as usize;
        let c = net.cell[u] as usize;
        match net.uav_of(c) {
            Some(m) => bh[m][1] += deliver(net, Case::Ul1, f, u, r.bh_per_user[m]),
            None => {
                let share = backhaul_share(r, c);
                let sinr = net.p_ul_mw[u] * net.g(c, u) / (share * (r.i_ul[c] + noise));
                deliver(net, Case::Ul1, f, u, slot_bits(net, share, sinr, 1));
            }
        }
    }
}

/// UL2: every active user transmits to its own cell; I at a cell = the active users outside
/// it through their gain to it.
fn ul2(net: &Network, f: &mut Flows, r: &mut SlotRows) {
    let noise = net.consts.noise_mw;
    for v in 0..net.n_cells() {
        r.on[v] = r.n_cell[v] > 0;
        r.i_ul[v] = if r.on[v] {
            r.active
                .iter()
                .map(|&u| u as usize)
                .filter(|&u| net.cell[u] as usize != v)
                .map(|u| net.p_ul_mw[u] * net.g(v, u))
                .sum()
        } else {
            0.0
        };
    }
    for i in 0..r.active.len() {
        let u = r.active[i] as usize;
        let c = net.cell[u] as usize;
        let share = 1.0 / r.n_cell[c] as f64;
        let sinr = net.p_ul_mw[u] * net.g(c, u) / (share * (r.i_ul[c] + noise));
        deliver(net, Case::Ul2, f, u, slot_bits(net, share, sinr, 1));
    }
}

/// Closes the sessions of `case`'s direction whose last bit arrived in slot `k`.
fn close_finished(
    case: Case,
    k: u32,
    active: &[u32],
    f: &mut Flows,
    out: &mut Outcome,
    file_bits: [f64; 2],
) {
    let dir = case.dir();
    for &u in active {
        let u = u as usize;
        if f.first[dir][u] <= 0.0 && f.relay[dir][u] <= 0.0 {
            if let Some(s) = session_mut(out, f.open[dir][u]) {
                s.end = Some(k);
                s.delivered_bits = file_bits[dir];
            }
            f.open[dir][u] = NONE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_gives_spec_fractions_and_ddud_periods() {
        // SPEC.md 6: DL1 = DL2 = 3/8, UL1 = UL2 = 1/8; each 2 ms period reads D D U D.
        let count = |c: Case| FRAME.iter().filter(|&&x| x == c).count();
        assert_eq!(
            [Case::Dl1, Case::Dl2, Case::Ul1, Case::Ul2].map(count),
            [3, 3, 1, 1]
        );
        for period in FRAME.chunks(4) {
            let dirs: Vec<usize> = period.iter().map(|c| c.dir()).collect();
            assert_eq!(dirs, [0, 0, 1, 0]);
        }
        assert!(FRAME[..4].iter().all(|c| c.backhaul()));
        assert!(FRAME[4..].iter().all(|c| !c.backhaul()));
        assert_eq!(TDD_SLOT_S, 0.5e-3);
    }
}
