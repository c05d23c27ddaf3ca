//! The dynamic traffic model (docs/TRAFFIC.md): its full-buffer limit against the full-buffer
//! evaluator, a two-cell case worked by hand slot by slot, common random numbers across
//! placements, determinism of its tables and the `[traffic]` keys' refusals. The GPU
//! backend's side (its parity, its tables through the binary) is in tests/gpu/.

use skyhaul::backend::cpu::global_candidates;
use skyhaul::link::{evaluate, Scratch};
use skyhaul::mobility::phase_users;
use skyhaul::phase::gains::LinkConsts;
use skyhaul::phase::{Phase, PhaseTraffic};
use skyhaul::placement::Placements;
use skyhaul::traffic::{simulate, throughput_mbps, Network, Session};
use skyhaul::Scenario;

use crate::util::{edited, scenario_refused, skyhaul, two_cells};

/// The paper's grids and users with 1/8 of its placements' candidates, dynamic traffic.
const SMALL: &str = "[candidates]\n\
    uav1 = { x_m = [257.0], y_m = [-342.0, -171.0] }\n\
    uav2 = { x_m = [-257.0], y_m = [-171.0] }\n\
    uav3 = { x_m = [-85.0, 85.0], y_m = [171.0] }\n\
    [traffic]\nmodel = \"dynamic\"\n";

/// Each user's DL and UL throughput [Mbps] of a simulation where every user has exactly
/// one session per direction (None: none counted, or dropped).
fn per_user(sessions: &[Session], slots: usize, n: usize) -> [Vec<Option<f64>>; 2] {
    let mut out = [vec![None; n], vec![None; n]];
    for s in sessions {
        assert!(
            out[s.dir as usize][s.user as usize].is_none(),
            "two sessions"
        );
        out[s.dir as usize][s.user as usize] = throughput_mbps(s, slots).flatten();
    }
    out
}

#[test]
fn with_every_user_always_active_dynamic_gives_the_full_buffer_rates() {
    // An unbounded arrival rate brings every user in slot 0 (and every later arrival is
    // ignored: the user is busy); 10 GB files cannot finish in 0.4 s. Then every slot after
    // the first frame is the full-buffer model's full load, and each user's throughput
    // (delivered bits / 0.4 s) is its full-buffer rate: exactly for the DL (a UAV's DL1 slots
    // fill its relay before the DL2 slots of the same frame drain it), and up to one frame
    // of 100 in the UL (a UAV forwards in UL1 what its users sent in the UL2 slot of the
    // frame before, so frame 0's UL1 carries nothing and its macro users see less load).
    // Υmin at its lowest so that nobody is dropped: the dynamic model gives a dropped user no
    // share and no interference, the full-buffer model does (SPEC.md 7).
    let s = Scenario::from_toml(
        "[link]\ndrop_threshold_db = -30.0\n[traffic]\nmodel = \"dynamic\"\n\
         arrival_rate_per_s = 1e12\nfile_dl_bytes = 10000000000\n\
         file_ul_bytes = 10000000000\nduration_s = 0.4\n",
    )
    .unwrap();
    let p = Placements::new(&s);
    let ph = Phase::new(&s, 0, &phase_users(&s, 0), false, Some(&p));
    let t = ph.traffic.as_ref().unwrap();
    let (n, frames) = (ph.gains.n_users, t.slots / 8);
    assert_eq!((t.slots, frames), (800, 100));
    let mut sc = Scratch::default();
    let mut worst = [0.0f64; 2];
    let mut uav_users = 0;
    for i in [0, 4321, 9464, 12345, p.len() - 1] {
        let cand = global_candidates(&p, i);
        evaluate(&ph, &cand, &mut sc);
        let net = Network::of_placement(&ph.gains, &cand, &sc);
        assert!(net.dropped.iter().flatten().all(|d| !d), "someone dropped");
        uav_users += net
            .cell
            .iter()
            .filter(|&&c| c as usize >= net.n_macro)
            .count();
        let out = simulate(&net, t);
        assert!(out.sessions.iter().all(|s| s.start == 0 && s.end.is_none()));
        let got = per_user(&out.sessions, t.slots, n);
        let (dl, ul) = sc.rates();
        for (dir, full) in [dl, ul].into_iter().enumerate() {
            for u in 0..n {
                let rel = (got[dir][u].unwrap() - full[u]).abs() / full[u];
                worst[dir] = worst[dir].max(rel);
            }
        }
    }
    eprintln!(
        "full-buffer limit: worst relative error DL {:.3e}, UL {:.3e} ({uav_users} UAV users)",
        worst[0], worst[1]
    );
    assert!(uav_users > 100, "the placements serve few users from UAVs");
    assert!(worst[0] < 1e-9, "DL {}", worst[0]);
    assert!(worst[1] <= 1.0 / frames as f64 + 1e-9, "UL {}", worst[1]);
}

#[test]
fn two_cells_worked_by_hand_slot_by_slot() {
    // Files: DL 375 bytes = 3000 bits, UL 250 bytes = 2000 bits; 24 slots (three frames).
    // Slots by FRAME: 0 DL1, 1 DL1, 2 UL1, 3 DL1, 4 DL2, 5 DL2, 6 UL2, 7 DL2, then again.
    // Arrivals: user 0 at 0, user 1 at 1, user 0 at 4 (busy: ignored), user 0 at 16, user 1
    // at 20. Bits left after each slot, DL (u0, u1):
    //   s0 DL1: only A on air (u1 not there): u0 1000 → (2000, –)
    //   s1 DL1: both on: 500 each → (1500, 2500)
    //   s3 DL1: 500 each → (1000, 2000)
    //   s4 DL2: → (500, 1500);  s5 DL2: → (0, 1000): u0 done in slot 5
    //   s7 DL2: A silent (u0 has nothing left), u1 alone gets 1000 → done in slot 7
    // UL (u0, u1), both sending in every UL slot: s2 UL1 (1500, 1500), s6 UL2 (1000, 1000),
    //   s10 UL1 (500, 500), s14 UL2 (0, 0): both done in slot 14.
    // Second round: u0 from slot 16: s16, s17, s19 DL1 alone: 1000 each → DL done in slot 19;
    //   s18 UL1 alone: 1000 → 1000 left. u1 from slot 20: s20, s21, s23 DL2 alone (u0's DL is
    //   done): 1000 each → done in slot 23. s22 UL2 both: 500 each → u0 500 left, u1 1500.
    //   At the end (24 slots) u0's UL has delivered 1500 bits in 8 slots (counted); u1's UL
    //   500 bits in 4 slots (younger than a frame: not counted).
    let net = two_cells();
    let t = PhaseTraffic {
        slots: 24,
        file_bits: [3000.0, 2000.0],
        arrivals: vec![(0, 0), (1, 1), (4, 0), (16, 0), (20, 1)],
    };
    let out = simulate(&net, &t);
    let s = |user, dir, start, end: Option<u32>, delivered_bits| Session {
        user,
        dir,
        start,
        end,
        delivered_bits,
        dropped: false,
    };
    assert_eq!(
        out.sessions,
        vec![
            s(0, 0, 0, Some(5), 3000.0),
            s(0, 1, 0, Some(14), 2000.0),
            s(1, 0, 1, Some(7), 3000.0),
            s(1, 1, 1, Some(14), 2000.0),
            s(0, 0, 16, Some(19), 3000.0),
            s(0, 1, 16, None, 1500.0),
            s(1, 0, 20, Some(23), 3000.0),
            s(1, 1, 20, None, 500.0),
        ]
    );
    // Throughput = bits / (slots · 0.5 ms): 3000/3 ms = 1 Mbps; 2000/7.5 ms; 3000/3.5 ms;
    // 2000/7 ms; 3000/2 ms; 1500/4 ms; 3000/2 ms; u1's last UL not counted.
    let want = [
        Some(1.0),
        Some(2000.0 / 7.5e-3 / 1e6),
        Some(3000.0 / 3.5e-3 / 1e6),
        Some(2000.0 / 7e-3 / 1e6),
        Some(1.5),
        Some(0.375),
        Some(1.5),
        None,
    ];
    for (s, w) in out.sessions.iter().zip(want) {
        let got = throughput_mbps(s, t.slots).map(|t| t.unwrap());
        match (got, w) {
            (Some(g), Some(w)) => assert!((g - w).abs() <= 1e-12 * w, "{s:?}: {g} vs {w}"),
            (g, w) => assert_eq!(g, w, "{s:?}"),
        }
    }
}

#[test]
fn a_uav_user_relays_its_file_through_the_uav_by_hand() {
    // One macro cell A (cell 0, the donor) and one UAV (cells 1..3; only sector 1 has a
    // user): user 0 on A, user 1 on the UAV's sector 1. Gains [cell][u]: A (3, 2), sector 1
    // (2, 3), backhaul A ↔ UAV 3; 1 mW transmit powers and noise, W = 1 MHz, so a slot
    // carries 500·share·log2(1 + SINR) bits. DL1: the UAV is silent, u0's SINR 3/1 = 3 and
    // the backhaul's 3/1 = 3 (2 bit/s/Hz). DL2: u0 with sector 1 on 3/(2 + 1) = 1, u1 with A
    // on 3/(2 + 1) = 1 (1 bit/s/Hz); alone 3 (2 bit/s/Hz). Files: DL 3000 bits; UL 1 bit
    // (whatever share and SINR, a slot carries it). Both users arrive in slot 0.
    //   s0, s1, s3 DL1: A serves u0 and the UAV, 1/(1 + 1) each: u0 500, the UAV 500 into
    //     u1's relay: u0 left (2500, 2000, 1500), u1 relayed (500, 1000, 1500).
    //   s2 UL1: u0's 1 bit arrives: u0's UL done in slot 2; the UAV has nothing to forward.
    //   s4, s5 DL2: u0 500 each (1500 → 500); u1 500 each off the relay (1500 → 500).
    //   s6 UL2: u1's bit reaches the UAV.
    //   s7 DL2: u0's last 500: its DL done in slot 7; u1 500 off the relay (→ 0).
    //   s8, s9 DL1: u0 idle, A serves the UAV alone (share 1): 1000, then the last 500 of
    //     u1's file into the relay (first hop done, 1500 waiting).
    //   s10 UL1: the UAV forwards u1's bit: u1's UL done in slot 10.
    //   s11 DL1: u1 still has data left (at the UAV): active, A on air, nothing to carry.
    //   s12, s13 DL2: A silent, u1 alone (SINR 3): 1000, then 500: its DL done in slot 13.
    let mut consts = LinkConsts::new(&Scenario::paper());
    consts.noise_mw = 1.0;
    consts.bandwidth_hz = 1e6;
    let net = Network {
        consts,
        n_macro: 1,
        p_tx_mw: vec![1.0; 4],
        gain: vec![3.0, 2.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0],
        cell: vec![0, 1],
        p_ul_mw: vec![0.5, 0.5],
        dropped: [vec![false; 2], vec![false; 2]],
        uavs: vec![skyhaul::traffic::UavBackhaul {
            donor: 0,
            g_bh: vec![3.0],
            p_ul_mw: 0.5,
        }],
    };
    let t = PhaseTraffic {
        slots: 16,
        file_bits: [3000.0, 1.0],
        arrivals: vec![(0, 0), (0, 1)],
    };
    let out = simulate(&net, &t);
    let ends: Vec<_> = out
        .sessions
        .iter()
        .map(|s| (s.user, s.dir, s.end))
        .collect();
    assert_eq!(
        ends,
        [
            (0, 0, Some(7)),
            (0, 1, Some(2)),
            (1, 0, Some(13)),
            (1, 1, Some(10))
        ]
    );
    assert!(out
        .sessions
        .iter()
        .all(|s| s.delivered_bits == t.file_bits[s.dir as usize]));
    assert_eq!(out.backhaul_bits, vec![[3000.0, 1.0]]);
    // 3000 bits in 8 slots (4 ms) and in 14 slots (7 ms).
    let mbps = |i: usize| throughput_mbps(&out.sessions[i], t.slots).unwrap().unwrap();
    assert!((mbps(0) - 0.75).abs() < 1e-12);
    assert!((mbps(2) - 3000.0 / 7e-3 / 1e6).abs() < 1e-12);
}

#[test]
fn a_dropped_user_gets_dropped_sessions_and_no_share() {
    // User 1 dropped in DL: its DL sessions are dropped at once and cell B never goes on
    // air in DL, so user 0 gets 1000 bits in every DL slot; its UL runs as usual.
    let mut net = two_cells();
    net.dropped[0][1] = true;
    let t = PhaseTraffic {
        slots: 8,
        file_bits: [3000.0, 2000.0],
        arrivals: vec![(0, 0), (0, 1)],
    };
    let out = simulate(&net, &t);
    let dl: Vec<_> = out.sessions.iter().filter(|s| s.dir == 0).collect();
    assert_eq!(dl.len(), 2);
    assert_eq!((dl[0].end, dl[0].delivered_bits), (Some(3), 3000.0));
    assert!(dl[1].dropped && dl[1].end == Some(0));
    assert_eq!(throughput_mbps(dl[1], t.slots), Some(None));
}

#[test]
fn every_placement_of_a_phase_sees_the_same_arrivals() {
    // Common random numbers: the arrivals belong to the phase (drawn from the seed, the
    // phase and the stream only), and the simulation of any placement opens each user's
    // first session at that user's first arrival.
    let s = Scenario::from_toml(SMALL).unwrap();
    let p = Placements::new(&s);
    let ph = Phase::new(&s, 2, &phase_users(&s, 2), false, Some(&p));
    let t = ph.traffic.as_ref().unwrap();
    let again = skyhaul::phase::arrivals::draw_arrivals(
        &s.traffic,
        s.seed,
        2,
        s.traffic.arrival_stream,
        500,
    );
    assert_eq!(t.arrivals, again);
    assert!(t.arrivals.len() > 400, "{}", t.arrivals.len());
    let first_arrival = |u: u32| t.arrivals.iter().find(|a| a.1 == u).map(|a| a.0);
    let mut sc = Scratch::default();
    let mut firsts = Vec::new();
    for i in [0, p.len() / 2, p.len() - 1] {
        let cand = global_candidates(&p, i);
        evaluate(&ph, &cand, &mut sc);
        let out = simulate(&Network::of_placement(&ph.gains, &cand, &sc), t);
        let mut first: Vec<(u32, u32)> = Vec::new();
        for ses in &out.sessions {
            assert!(t.arrivals.contains(&(ses.start, ses.user)));
            if !first.iter().any(|f| f.0 == ses.user) {
                assert_eq!(Some(ses.start), first_arrival(ses.user));
                first.push((ses.user, ses.start));
            }
        }
        first.sort();
        firsts.push(first);
    }
    assert!(firsts.windows(2).all(|w| w[0] == w[1]));
    // Another stream is another sequence.
    let mut other = s.clone();
    other.traffic.arrival_stream = 1;
    let ph1 = Phase::new(&other, 2, &phase_users(&other, 2), false, Some(&p));
    assert_ne!(ph1.traffic.unwrap().arrivals, t.arrivals);
}

#[test]
fn the_same_seed_gives_the_same_dynamic_table_and_another_seed_another() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("a.toml"), SMALL).unwrap();
    std::fs::write(t.path().join("b.toml"), format!("seed = 2\n{SMALL}")).unwrap();
    let mut csv = Vec::new();
    for (file, out) in [("a.toml", "o1"), ("a.toml", "o2"), ("b.toml", "o3")] {
        let args = ["table", "--scenario", file, "--phase", "1", "--out", out];
        let r = skyhaul(&args, t.path());
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        csv.push(std::fs::read(t.path().join(out).join("phase1.csv")).unwrap());
    }
    assert_eq!(csv[0], csv[1]);
    assert_ne!(csv[0], csv[2]);
    // The table is the dynamic model's: not the full-buffer one of the same placements.
    let full = edited(SMALL, "model = \"dynamic\"", "model = \"full_buffer\"");
    std::fs::write(t.path().join("f.toml"), full).unwrap();
    let args = [
        "table",
        "--scenario",
        "f.toml",
        "--phase",
        "1",
        "--out",
        "o4",
    ];
    assert!(skyhaul(&args, t.path()).status.success());
    assert_ne!(
        csv[0],
        std::fs::read(t.path().join("o4/phase1.csv")).unwrap()
    );
}

#[test]
fn full_buffer_by_default_keeps_the_paper_hash_and_text() {
    let paper = Scenario::paper();
    assert!(!paper.to_toml().contains("traffic"));
    let explicit = Scenario::from_toml("[traffic]\nmodel = \"full_buffer\"\n").unwrap();
    assert_eq!(explicit.model_hash(), paper.model_hash());
    let dynamic = Scenario::from_toml(SMALL).unwrap();
    assert!(dynamic.to_toml().contains("[traffic]"));
    assert_eq!(Scenario::from_toml(&dynamic.to_toml()).unwrap(), dynamic);
}

#[test]
fn traffic_values_out_of_their_range_are_refused_with_the_range() {
    let dynamic = "[traffic]\nmodel = \"dynamic\"\n";
    scenario_refused(
        &format!("{dynamic}arrival_rate_per_s = 0.0\n"),
        "traffic.arrival_rate_per_s",
        &["(0, 1e12] 1/s"],
    );
    scenario_refused(
        &format!("{dynamic}file_dl_bytes = 0\n"),
        "traffic.file_dl_bytes",
        &["integer [1, 1e10] bytes"],
    );
    scenario_refused(
        &format!("{dynamic}file_ul_bytes = -5\n"),
        "traffic.file_ul_bytes",
        &["[1, 1e10] bytes"],
    );
    scenario_refused(
        &format!("{dynamic}duration_s = 0.001\n"),
        "traffic.duration_s",
        &["[0.004, 60] s"],
    );
    scenario_refused(
        &format!("{dynamic}duration_s = 61.0\n"),
        "traffic.duration_s",
        &["[0.004, 60] s"],
    );
    scenario_refused(
        "[traffic]\nmodel = \"bursty\"\n",
        "traffic.model",
        &["full_buffer", "dynamic"],
    );
    scenario_refused(
        &format!("{dynamic}[tdd]\ndl1 = 0.5\ndl2 = 0.25\n"),
        "traffic.model",
        &["3/8, 3/8, 1/8, 1/8"],
    );
    scenario_refused(
        &format!("{dynamic}arrival_rate_per_s = 1e12\nduration_s = 60.0\n"),
        "traffic.arrival_rate_per_s",
        &["≤ 10^7"],
    );
}
