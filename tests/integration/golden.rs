//! Hand-computed cases: placement counts, propagation and antenna formulas, a two-cell
//! three-user link budget worked out in the comments, and the reward.

use glam::DVec3;
use skyhaul::antenna::{sector_gain_dbi, Sector};
use skyhaul::kpi::{Kpis, PlacementKpis};
use skyhaul::link::{evaluate, Scratch};
use skyhaul::mobility::McGroups;
use skyhaul::phase::gains::{LinkConsts, PhaseGains};
use skyhaul::phase::Phase;
use skyhaul::placement::Placements;
use skyhaul::propagation::{link_loss, los_probability, LinkKind, PathModel};
use skyhaul::reward::{agent_reward, rewards, weighted, Bounds, Normalisation};
use skyhaul::scenario::{Antenna, Profile, RewardWeights};
use skyhaul::Scenario;

// Expected values below were evaluated separately (Python, straight from SPEC.md 4-5 and
// TR 38.901 Table 7.4.1-1), columns d2d, d3d, p_los, pl_los_db, pl_nlos_db, pl_db. Cases:
// d2D = 18 m exactly; a UAV directly above a user (d2D = 0, clamped to 10 m in 38901);
// macro → UAV backhaul at h_UT = 20 m and 10 m; d2D = 20 m at h_UT = 20 m where the LOS
// clip to 1 is active; 1118 m and 2000 m (beyond the 38901 breakpoint of ~724 m); 100 m;
// UAV → user; h_UT = 15 m (C' between 0 and 1); d2D = 7 m (below the 38901 minimum).
const PAPER: [([f64; 3], [f64; 3], [f64; 6]); 11] = [
    (
        [0.0, 0.0, 32.0],
        [18.0, 0.0, 1.5],
        [
            18.0,
            35.415392133929565,
            1.0,
            72.96358609370319,
            84.96378639053938,
            72.96358609370319,
        ],
    ),
    (
        [100.0, 50.0, 10.0],
        [100.0, 50.0, 1.5],
        [
            0.0,
            8.5,
            1.0,
            59.32857725271995,
            60.74305250392007,
            59.32857725271995,
        ],
    ),
    (
        [750.0, 0.0, 32.0],
        [428.0, -342.0, 20.0],
        [
            469.7318383929282,
            469.88509233641366,
            0.16763235114066705,
            97.66517755511808,
            117.74279522290729,
            114.3771369679524,
        ],
    ),
    (
        [750.0, 0.0, 32.0],
        [600.0, -171.0, 10.0],
        [
            227.46648104720836,
            228.52789764052878,
            0.10402928276843112,
            90.77802382218132,
            111.50870577367235,
            109.35210779895829,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [20.0, 0.0, 20.0],
        [
            20.0,
            23.323807579381203,
            0.9777856971764103,
            68.9729487836855,
            66.77496338710796,
            68.9241220704841,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [1000.0, 500.0, 1.5],
        [
            1118.033988749895,
            1118.449931825292,
            0.016099708744924442,
            105.95092492933995,
            143.5612955585705,
            142.95577954565124,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [100.0, 0.0, 1.5],
        [
            100.0,
            104.54783594125705,
            0.3476708368442312,
            83.30629193617108,
            103.33619295070505,
            96.37238050307491,
        ],
    ),
    (
        [85.0, -171.0, 20.0],
        [300.0, -100.0, 1.5],
        [
            226.4199637841151,
            227.17449240616781,
            0.10480200414150867,
            90.72127134664674,
            116.5078927398591,
            113.80540313781215,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [30.0, 40.0, 15.0],
        [
            50.0,
            52.81098370604357,
            0.6559051931384301,
            76.78129454393206,
            83.64542485576413,
            79.14320613785458,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [2000.0, 0.0, 1.5],
        [
            2000.0,
            2000.2325489802429,
            0.009000000000016177,
            111.5051316691588,
            153.42758644003052,
            153.05028434709197,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [5.0, 5.0, 1.5],
        [
            7.0710678118654755,
            31.308944408906537,
            1.0,
            71.7860662477002,
            82.87208295500317,
            71.7860662477002,
        ],
    ),
];
const TR38901: [([f64; 3], [f64; 3], [f64; 6]); 11] = [
    (
        [0.0, 0.0, 32.0],
        [18.0, 0.0, 1.5],
        [
            18.0,
            35.415392133929565,
            1.0,
            72.96358609370319,
            84.96378639053938,
            72.96358609370319,
        ],
    ),
    (
        [100.0, 50.0, 10.0],
        [100.0, 50.0, 1.5],
        [
            10.0,
            13.124404748406688,
            1.0,
            63.479112423381814,
            68.11591225253214,
            63.479112423381814,
        ],
    ),
    (
        [750.0, 0.0, 32.0],
        [428.0, -342.0, 20.0],
        [
            469.7318383929282,
            469.88509233641366,
            0.16763235114066705,
            97.66517755511808,
            117.74279522290729,
            114.3771369679524,
        ],
    ),
    (
        [750.0, 0.0, 32.0],
        [600.0, -171.0, 10.0],
        [
            227.46648104720836,
            228.52789764052878,
            0.10402928276843112,
            90.77802382218132,
            111.50870577367235,
            109.35210779895829,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [20.0, 0.0, 20.0],
        [
            20.0,
            23.323807579381203,
            0.9777856971764103,
            68.9729487836855,
            68.9729487836855,
            68.9729487836855,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [1000.0, 500.0, 1.5],
        [
            1118.033988749895,
            1118.449931825292,
            0.016099708744924442,
            109.34558655544956,
            143.5612955585705,
            143.01043260911916,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [100.0, 0.0, 1.5],
        [
            100.0,
            104.54783594125705,
            0.3476708368442312,
            83.30629193617108,
            103.33619295070505,
            96.37238050307491,
        ],
    ),
    (
        [85.0, -171.0, 20.0],
        [300.0, -100.0, 1.5],
        [
            226.4199637841151,
            227.17449240616781,
            0.10480200414150867,
            90.72127134664674,
            116.5078927398591,
            113.80540313781215,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [30.0, 40.0, 15.0],
        [
            50.0,
            52.81098370604357,
            0.6559051931384301,
            76.78129454393206,
            83.64542485576413,
            79.14320613785458,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [2000.0, 0.0, 1.5],
        [
            2000.0,
            2000.2325489802429,
            0.009000000000016177,
            119.44414426421113,
            153.42758644003052,
            153.12173546044758,
        ],
    ),
    (
        [0.0, 0.0, 32.0],
        [5.0, 5.0, 1.5],
        [
            10.0,
            32.09750769140807,
            1.0,
            72.0237297421684,
            83.29425974426758,
            72.0237297421684,
        ],
    ),
];
/// A sector's gain towards a point: (azimuth [deg], downtilt [deg], BS position [m], UT
/// position [m], expected gain [dBi]).
type GainCase = (f64, f64, [f64; 3], [f64; 3], f64);

const GAINS: [GainCase; 11] = [
    (
        30.0,
        10.0,
        [0.0, 0.0, 32.0],
        [86.60254037844388, 49.99999999999999, 1.5],
        7.862346938175848,
    ),
    (
        30.0,
        10.0,
        [0.0, 0.0, 32.0],
        [-86.60254037844388, -49.99999999999999, 1.5],
        -22.0,
    ),
    (
        30.0,
        10.0,
        [0.0, 0.0, 32.0],
        [100.0, 0.0, 1.5],
        5.306133920424368,
    ),
    (
        150.0,
        10.0,
        [0.0, 0.0, 32.0],
        [0.0, 300.0, 1.5],
        -2.274831649915072,
    ),
    (
        270.0,
        10.0,
        [0.0, 0.0, 32.0],
        [10.0, -500.0, 1.5],
        7.875902676349368,
    ),
    (
        30.0,
        5.0,
        [85.0, -171.0, 20.0],
        [750.0, 0.0, 32.0],
        7.208349097008542,
    ),
    (270.0, 5.0, [100.0, 0.0, 10.0], [100.0, 0.0, 1.5], -22.0),
    (
        150.0,
        10.0,
        [0.0, 0.0, 32.0],
        [-1000.0, -10.0, 1.5],
        5.151758488595322,
    ),
    (30.0, 10.0, [0.0, 0.0, 32.0], [0.001, -1000.0, 1.5], -22.0),
    (
        270.0,
        5.0,
        [-257.0, 0.0, 20.0],
        [-375.0, -649.5, 32.0],
        7.595184864918729,
    ),
    (
        30.0,
        10.0,
        [0.0, 0.0, 32.0],
        [40.0, 20.0, 31.0],
        7.750568859461633,
    ),
];

fn check_profile(profile: Profile, cases: &[([f64; 3], [f64; 3], [f64; 6])]) {
    for (bs, ut, want) in cases {
        let m = PathModel {
            profile,
            fc_ghz: 3.5,
            uav_access: Default::default(),
            a2g: Default::default(),
        };
        let (bs, ut) = (DVec3::from_array(*bs), DVec3::from_array(*ut));
        let l = link_loss(&m, LinkKind::Ground, bs, ut);
        let got = [l.d2d, l.d3d, l.p_los, l.pl_los_db, l.pl_nlos_db, l.pl_db];
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                (g - w).abs() < 1e-9,
                "{profile:?} {bs:?}->{ut:?} column {i}: {g} vs {w}"
            );
        }
    }
}

#[test]
fn path_loss_and_los_probability_match_hand_values_paper_profile() {
    check_profile(Profile::Paper, &PAPER);
}

#[test]
fn path_loss_and_los_probability_match_hand_values_38901_profile() {
    check_profile(Profile::Tr38901, &TR38901);
}

#[test]
fn los_probability_is_clipped_just_above_18_m_for_tall_terminals() {
    // Unclipped at d = 18.5 m, h = 23 m (C' = 1):
    // [18/18.5 + e^(-18.5/63)(0.5/18.5)] · (1 + 1.25·0.185³·e^(-18.5/150)) = 0.99312 · 1.00700.
    let unclipped = (18.0 / 18.5 + (-18.5f64 / 63.0).exp() * 0.5 / 18.5)
        * (1.0 + 1.25 * 0.185f64.powi(3) * (-18.5f64 / 150.0).exp());
    assert!(unclipped > 1.0);
    assert_eq!(los_probability(18.5, 23.0), 1.0);
    // Further out the product falls below 1 and is used as is.
    let at_19 = (18.0 / 19.0 + (-19.0f64 / 63.0).exp() / 19.0)
        * (1.0 + 1.25 * 0.19f64.powi(3) * (-19.0f64 / 150.0).exp());
    assert!((los_probability(19.0, 23.0) - at_19).abs() < 1e-15 && at_19 < 1.0);
}

#[test]
fn antenna_gain_matches_hand_values() {
    // Cases: on boresight below the tilt, ±180° off boresight (-22 dBi floor), 30° off,
    // broadside, a UAV sector looking up at a macro, straight below, and just below horizon.
    let p = Antenna::default();
    for (az, tilt, from, to, want) in GAINS {
        let g = sector_gain_dbi(
            &p,
            Sector {
                azimuth_deg: az,
                downtilt_deg: tilt,
            },
            DVec3::from_array(from),
            DVec3::from_array(to),
            false,
        );
        assert!(
            (g - want).abs() < 1e-9,
            "sector {az}/{tilt} {from:?}->{to:?}: {g} vs {want}"
        );
    }
}

#[test]
fn placement_count_is_18928_and_36864_without_the_separation_rule() {
    let s = Scenario::paper();
    let p = Placements::new(&s);
    assert_eq!(p.counts(), [26, 26, 28]);
    assert_eq!(p.len(), 18_928);
    for i in 0..p.len() {
        assert_eq!(p.index(p.decode(i)), i);
    }
    let mut off = s.clone();
    off.candidates.min_site_separation_m = 0.0;
    assert_eq!(Placements::new(&off).len(), 36_864);
}

/// One macro cell (global id 4) and one UAV (candidate 0, only sector 0 reaches anyone),
/// three users; W = 1 MHz so that rates in Mbps are plain efficiencies times fractions.
fn two_cell_gains(g_bh: f64) -> Phase {
    let consts = LinkConsts {
        p_macro_mw: 100.0,
        p_uav_mw: 10.0,
        bias: 1.0,
        noise_mw: 1.0,
        drop_sinr: 10f64.powf(-0.5),
        tdd: [3.0 / 8.0, 3.0 / 8.0, 1.0 / 8.0, 1.0 / 8.0],
        bandwidth_hz: 1e6,
        truncated: false,
        trunc_att: [0.6, 0.4],
        trunc_min_sinr: [0.1, 0.1],
        trunc_max: [4.4, 2.0],
    };
    let mut g = PhaseGains {
        n_users: 3,
        macro_ids: vec![4],
        n_cand: 1,
        uav_counts: vec![1],
        consts,
        region: vec![1, 1, 0],
        mc: McGroups::new(&[1, 1, 0]),
        best_macro: vec![0, 0, 0],
        n_best_macro: Vec::new(),
        // RSRP = 100 mW · g_mu with g_mu = 0.1, 0.001, 0.002.
        rsrp_macro_mw: vec![10.0, 0.1, 0.2],
        g_best_macro: vec![0.1, 0.001, 0.002],
        // DL1 with the only macro on air: RSRP / (0 + N), N = 1 mW.
        sinr_dl1_macro: vec![10.0, 0.1, 0.2],
        shannon_dl1_macro: vec![11f64.log2(), 1.1f64.log2(), 1.2f64.log2()],
        dl_other_macro_mw: vec![0.0; 3],
        p_ul_macro_mw: vec![0.5, 2.0, 1.0],
        g_mu: vec![0.1, 0.001, 0.002],
        g_um: Vec::new(),
        // Every user's best macro is the only cell, so nobody interferes in UL at their macro power.
        ul_macro_users_mw: vec![0.0],
        g_au: vec![0.01, 0.3, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        g_ua: Vec::new(),
        g_best_sector: Vec::new(),
        best_sector: vec![0, 0, 0],
        p_ul_uav_mw: vec![5.0, 1.0, 0.5],
        // RSRP = 10 mW · g_au of sector 0.
        rsrp_uav_mw: vec![0.1, 3.0, 7.0],
        // Σ_u p_ul_macro · g_au per sector: 0.5·0.01 + 2·0.3 + 1·0.7 = 1.305; the others 0.
        ul_sector_macro_mw: vec![1.305, 0.0, 0.0],
        donor: vec![0],
        p_bh_ul_mw: vec![100.0],
        g_bh: vec![g_bh],
    };
    g.derive_user_rows();
    Phase::from_gains(g)
}

#[test]
fn two_cells_three_users_by_hand() {
    let g = two_cell_gains(0.01);
    let k = evaluate(&g, &[0], &mut Scratch::default());
    // Association: u0 macro (10 mW vs UAV 10·0.01 = 0.1 mW); u1 UAV (3 > 0.1); u2 UAV (7 > 0.2).
    // Loads: n(macro) = 1, n(UAV s0) = 2, b = 2 booked on the donor.
    // Backhaul DL1: S = 100·0.01 = 1 mW, no other macro, SINR = 1/(0+1) = 1 (0 dB, kept);
    // share = b/(n + b) = 2/3; rate = 3/8 · 1 MHz · 2/3 · log2(2) = 0.25 Mbps.
    let bh_dl = 0.25;
    // UL1 at the donor: no other transmitter outside the cell, I = 0;
    // SINR = 100·0.01 / (2/3 · (0 + 1)) = 1.5; rate = 1/8 · 2/3 · log2(2.5).
    let bh_ul = 1.0 / 12.0 * 2.5f64.log2();
    assert!((k.bh_dl[0] - bh_dl).abs() < 1e-12);
    assert!((k.bh_ul[0] - bh_ul).abs() < 1e-12);
    assert_eq!(k.donor[0], 4);
    // u0 (macro) DL1: SINR 10/(0+1) = 10, share 1/(1+2); DL2: I = UAV 10·0.01 = 0.1,
    // SINR = 10/1.1, share 1. Rate = 3/8·1/3·log2(11) + 3/8·log2(1 + 10/1.1).
    let u0_dl = 0.125 * 11f64.log2() + 0.375 * (1.0 + 10.0 / 1.1f64).log2();
    // u0 UL: received 0.5·0.1 = 0.05 mW. UL1: I = 0 → SINR = 0.05/(1/3·1) = 0.15;
    // UL2: I = UAV users 1·0.001 + 0.5·0.002 = 0.002 → SINR = 0.05/1.002 = 0.0499 < Υmin
    // (0.316): u0 is dropped in UL.
    // u1 (UAV) DL2: I = macro 0.1, SINR = 10·0.3/1.1; access = 3/8·1/2·log2(1 + 3/1.1) = 0.356,
    // backhaul per user = 0.25/2 = 0.125 → 0.125 Mbps. u2 likewise: backhaul-limited 0.125.
    let u1_dl = (0.1875 * (1.0 + 3.0 / 1.1f64).log2()).min(bh_dl / 2.0);
    assert!((u1_dl - 0.125).abs() < 1e-15);
    // u1 UL2: I at the UAV sector = u0's 0.5·0.01 = 0.005; SINR = 1·0.3/(1/2·1.005);
    // access = 1/8·1/2·log2(1 + SINR) = 0.0422 < backhaul per user 0.0551 → access-limited.
    let u1_ul = (0.0625 * (1.0 + 0.3 / 0.5025f64).log2()).min(bh_ul / 2.0);
    let u2_ul = (0.0625 * (1.0 + 0.35 / 0.5025f64).log2()).min(bh_ul / 2.0);
    assert!(u1_ul < bh_ul / 2.0);
    // MC users are u0 and u1 (region 1); u2 is not MC.
    assert_eq!(k.mc.drop_dl, 0.0);
    assert_eq!(k.mc.drop_ul, 0.5);
    // Served DL rates {0.125, u0_dl}: p5 = 0.125 + 0.05·(u0_dl - 0.125), p50 the mean.
    assert!((k.mc.dl_p5 - (0.125 + 0.05 * (u0_dl - 0.125))).abs() < 1e-12);
    assert!((k.mc.dl_p50 - (0.125 + u0_dl) / 2.0).abs() < 1e-12);
    assert!((k.mc.ul_p5 - u1_ul).abs() < 1e-12);
    assert!((k.mc.ul_p50 - u1_ul).abs() < 1e-12);
    assert_eq!(k.region[0], k.mc);
    assert_eq!(k.region[1], Kpis::default());
    assert!((k.mean_dl_all - (u0_dl + 0.25) / 3.0).abs() < 1e-12);
    assert!((k.mean_ul_all - (u1_ul + u2_ul) / 3.0).abs() < 1e-12);
}

#[test]
fn a_weak_backhaul_drops_every_uav_user() {
    // g_bh = 0.002: DL1 SINR = 0.2 < 0.316, UL1 SINR = 100·0.002/(2/3) = 0.3 < 0.316.
    let k = evaluate(&two_cell_gains(0.002), &[0], &mut Scratch::default());
    assert_eq!(k.mc.drop_dl, 0.5); // u1 dropped, u0 served
    assert_eq!(k.mc.drop_ul, 1.0); // u1 by its backhaul, u0 by its own UL2 SINR
    assert!(
        k.bh_dl[0] > 0.0,
        "the backhaul rate column still reports the link"
    );
}

#[test]
fn reward_normalises_each_column_and_applies_the_weights() {
    let mk = |d: f64, p5: f64, p50: f64| PlacementKpis {
        mc: Kpis {
            drop_dl: d,
            drop_ul: 0.2,
            dl_p5: p5,
            ul_p5: p5,
            dl_p50: p50,
            ul_p50: 3.0,
        },
        ..Default::default()
    };
    let rows = [mk(0.1, 1.0, 10.0), mk(0.3, 2.0, 30.0), mk(0.5, 3.0, 20.0)];
    let n = Normalisation::over(&rows);
    assert_eq!(n.mc.min.drop_dl, 0.1);
    assert_eq!(n.mc.max.dl_p50, 30.0);
    let w = RewardWeights::default();
    // Row 1: β_dl → 0.5, β_ul constant → 0, p5 → 0.5 both, dl_p50 → 1, ul_p50 constant → 0.
    // R = 0.5·((1-0.5)+(1-0))/2 + 0.3·(0.5+0.5)/2 + 0.2·(1+0)/2 = 0.375 + 0.15 + 0.1.
    let (r, m) = rewards(&rows[1], &n, &w);
    assert!((r - 0.625).abs() < 1e-12);
    // Regions are all-zero columns: constant, normalised to 0 → M = ω1 (no drop anywhere).
    assert!(m.iter().all(|v| (v - 0.5).abs() < 1e-12));
    let b = Bounds {
        min: Kpis::default(),
        max: Kpis::default(),
    };
    assert_eq!(b.normalise(&rows[0].mc), Kpis::default());
    let custom = RewardWeights {
        drop: 0.0,
        p5: 1.0,
        p50: 0.0,
    };
    assert!((weighted(&n.mc.normalise(&rows[2].mc), &custom) - 1.0).abs() < 1e-12);
    // Eq. 10: agent 0 with neighbours 1 and 2 averages the three.
    assert!((agent_reward(&[0.3, 0.6, 0.9], 0, &[1, 2]) - 0.6).abs() < 1e-12);
    assert!((agent_reward(&[0.3, 0.6, 0.9], 2, &[]) - 0.9).abs() < 1e-12);
}

/// A GPU backend that fails mid-run, as a lost device would (`Error::Gpu`), or with the
/// error its `fn` makes.
pub struct LostDevice(fn() -> skyhaul::Error);

struct LostPhase(fn() -> skyhaul::Error);

fn device_lost() -> skyhaul::Error {
    skyhaul::Error::Gpu("device lost".into())
}

impl skyhaul::backend::Evaluator for LostDevice {
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn adapter(&self) -> String {
        "test adapter".into()
    }
    fn prepare<'a>(
        &'a self,
        _ph: &'a Phase,
        _p: &'a Placements,
    ) -> skyhaul::Result<Box<dyn skyhaul::backend::PhaseEvaluator + 'a>> {
        Ok(Box::new(LostPhase(self.0)))
    }
}

impl skyhaul::backend::PhaseEvaluator for LostPhase {
    fn evaluate_range(
        &mut self,
        _range: std::ops::Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> skyhaul::Result<Vec<PlacementKpis>> {
        progress(1);
        Err((self.0)())
    }
}

#[test]
fn a_gpu_failure_under_auto_finishes_on_the_cpu_and_says_so() {
    let s = Scenario::from_toml(crate::util::SMALL).unwrap();
    let cpu =
        skyhaul::oracle::build_phase(&s, 0, &skyhaul::backend::cpu::CpuEvaluator, false, &|_| {})
            .unwrap();
    let t = skyhaul::oracle::build_phase(&s, 0, &LostDevice(device_lost), true, &|_| {}).unwrap();
    assert_eq!(t.meta.backend, "cpu");
    let note = t.meta.fallback.as_deref().unwrap();
    assert!(
        note.contains("test adapter") && note.contains("device lost"),
        "{note}"
    );
    assert_eq!(t.rows, cpu.rows);
    // Forced `gpu` (no fallback) reports the failure instead.
    let err =
        skyhaul::oracle::build_phase(&s, 0, &LostDevice(device_lost), false, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("device lost"));
    // An interrupt is no GPU failure: even under `auto` it stops the run, never restarts it
    // on the CPU.
    let interrupted = || skyhaul::Error::Interrupted {
        signal: "SIGINT".into(),
    };
    let err = skyhaul::oracle::build_phase(&s, 0, &LostDevice(interrupted), true, &|_| {});
    assert!(
        matches!(err, Err(skyhaul::Error::Interrupted { .. })),
        "{:?}",
        err.map(|t| t.meta.backend)
    );
}

#[test]
fn evaluate_placements_falls_back_as_build_phase_does() {
    let s = Scenario::from_toml(crate::util::SMALL).unwrap();
    let cpu =
        skyhaul::oracle::build_phase(&s, 0, &skyhaul::backend::cpu::CpuEvaluator, false, &|_| {})
            .unwrap();
    let idx = [300, 5, 5, 511, 0];
    let got =
        skyhaul::oracle::evaluate_placements(&s, 0, &idx, &LostDevice(device_lost), true).unwrap();
    for (k, i) in got.iter().zip(idx) {
        assert_eq!(*k, cpu.rows[i].kpi, "placement {i}");
    }
    assert!(
        skyhaul::oracle::evaluate_placements(&s, 0, &idx, &LostDevice(device_lost), false).is_err()
    );
}
