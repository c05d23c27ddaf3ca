//! UAVs above 22.5 m (SPEC.md 4.1): TR 36.777 UMa-AV and the air-to-ground model against
//! hand-computed values, through the whole gain stage, and the heights a scenario refuses.

use glam::DVec3;
use skyhaul::antenna::{sector_gain_dbi, Sector};
use skyhaul::layout::{macro_cells, SECTORS};
use skyhaul::mobility::phase_users;
use skyhaul::phase::gains::PhaseGains;
use skyhaul::placement::Placements;
use skyhaul::propagation::{
    free_space_db, link_loss, uma_av_sigmas_db, LinkKind, LinkLoss, PathModel,
};
use skyhaul::scenario::{A2gEnvironment, Profile, UavAccess};
use skyhaul::Scenario;

fn model(profile: Profile, uav_access: UavAccess, a2g: A2gEnvironment) -> PathModel {
    PathModel {
        profile,
        fc_ghz: 3.5,
        uav_access,
        a2g,
    }
}

fn assert_loss(l: &LinkLoss, want: [f64; 4], ctx: &str) {
    let got = [l.p_los, l.pl_los_db, l.pl_nlos_db, l.pl_db];
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() < 1e-9, "{ctx} column {i}: {g} vs {w}");
    }
}

// Expected values evaluated separately (Python's math module, straight from the formulas of
// SPEC.md 4.1 at fc = 3.5 GHz), columns p_los, pl_los_db, pl_nlos_db, pl_db: the UAV at
// (0, 0, h), the user at (d2D, 0, 1.5). Heights on both sides of 22.5 m and of 100 m; d2D
// inside and beyond d1 (18 m up to h = 40 m, 218 m at 99 m).
const UMA_AV_ACCESS: [(f64, f64, [f64; 4]); 7] = [
    (
        22.6,
        30.0,
        [
            0.9941110172419407,
            73.29805184516914,
            82.95678136203985,
            73.35493193675875,
        ],
    ),
    (
        22.6,
        500.0,
        [
            0.7888701959793635,
            98.26720091496904,
            124.40697722088424,
            103.78608676358019,
        ],
    ),
    (
        50.0,
        100.0,
        [
            0.9948046142533703,
            83.89056768852609,
            95.60215429790716,
            83.95141389866689,
        ],
    ),
    (
        50.0,
        1000.0,
        [
            0.772051870462364,
            104.89258495241643,
            128.16216396180158,
            110.19684196273401,
        ],
    ),
    (
        99.0,
        2000.0,
        [
            0.695422115939,
            111.51536072968449,
            131.5734616135147,
            117.62461465516357,
        ],
    ),
    (
        100.5,
        800.0,
        [
            1.0,
            102.8219450159595,
            118.78355113436027,
            102.8219450159595,
        ],
    ),
    (
        300.0,
        3000.0,
        [
            1.0,
            115.42509176764179,
            125.53926497075906,
            115.42509176764179,
        ],
    ),
];

// The same formulas on backhaul links: the macro at (d2D, 0, 32), the UAV at (0, 0, h),
// below the macro (22.6 m) and above it.
const UMA_AV_BACKHAUL: [(f64, f64, [f64; 4]); 3] = [
    (
        22.6,
        250.0,
        [
            0.8921050982986815,
            91.64279017794385,
            113.41008174272665,
            93.99136996163003,
        ],
    ),
    (
        40.0,
        600.0,
        [
            0.8343263881882595,
            100.00153760694928,
            122.46407855559949,
            103.72298789638128,
        ],
    ),
    (
        150.0,
        1200.0,
        [
            1.0,
            106.6693196478399,
            120.62570631385557,
            106.6693196478399,
        ],
    ),
];

// `a2g` urban (a = 9.61, b = 0.16, η = 1 / 20 dB): θ = atan((h − 1.5)/d2D), free space at
// 3.5 GHz; the UAV straight above its user (θ = 90°) first.
const A2G_URBAN: [(f64, f64, [f64; 4]); 6] = [
    (
        10.0,
        0.0,
        [
            0.999975074537903,
            62.91752262317473,
            81.91752262317473,
            62.91799620695458,
        ],
    ),
    (
        10.0,
        200.0,
        [
            0.03195260777895048,
            90.35758139025373,
            109.35758139025373,
            108.75048184245367,
        ],
    ),
    (
        22.6,
        50.0,
        [
            0.46514535888658814,
            79.02030677275057,
            98.02030677275057,
            89.18254495390539,
        ],
    ),
    (
        50.0,
        300.0,
        [
            0.08858253681737034,
            93.98361891614589,
            112.98361891614589,
            111.30055071661585,
        ],
    ),
    (
        120.0,
        1000.0,
        [
            0.06185458963578491,
            104.38970461112638,
            123.38970461112638,
            122.21446740804646,
        ],
    ),
    (
        300.0,
        100.0,
        [
            0.9995175693492933,
            94.28997925631396,
            113.28997925631396,
            94.29914543867739,
        ],
    ),
];

// The other three environments at h = 80 m, d2D = 150 m.
const A2G_OTHERS: [(A2gEnvironment, [f64; 4]); 3] = [
    (
        A2gEnvironment::Suburban,
        [
            0.9997240503970046,
            88.00224690607905,
            108.90224690607906,
            88.00801425278165,
        ],
    ),
    (
        A2gEnvironment::DenseUrban,
        [
            0.3139645107677394,
            89.50224690607905,
            110.90224690607906,
            104.18340637564944,
        ],
    ),
    (
        A2gEnvironment::HighriseUrban,
        [
            0.03651779406143732,
            90.20224690607905,
            121.90224690607906,
            120.7446328343315,
        ],
    ),
];

#[test]
fn uma_av_matches_hand_values_on_access_and_backhaul_links() {
    let m = model(Profile::Paper, UavAccess::Tr36777, A2gEnvironment::Urban);
    for (h, d2d, want) in UMA_AV_ACCESS {
        let uav = DVec3::new(0.0, 0.0, h);
        let l = link_loss(&m, LinkKind::Access, uav, DVec3::new(d2d, 0.0, 1.5));
        assert_loss(&l, want, &format!("access h = {h}, d2D = {d2d}"));
    }
    for (h, d2d, want) in UMA_AV_BACKHAUL {
        let uav = DVec3::new(0.0, 0.0, h);
        let l = link_loss(&m, LinkKind::Backhaul, DVec3::new(d2d, 0.0, 32.0), uav);
        assert_loss(&l, want, &format!("backhaul h = {h}, d2D = {d2d}"));
    }
}

#[test]
fn a2g_matches_hand_values_in_every_environment() {
    let urban = model(Profile::Paper, UavAccess::A2g, A2gEnvironment::Urban);
    for (h, d2d, want) in A2G_URBAN {
        let uav = DVec3::new(0.0, 0.0, h);
        let l = link_loss(&urban, LinkKind::Access, uav, DVec3::new(0.0, d2d, 1.5));
        assert_loss(&l, want, &format!("a2g urban h = {h}, d2D = {d2d}"));
    }
    for (env, want) in A2G_OTHERS {
        let m = model(Profile::Paper, UavAccess::A2g, env);
        let (uav, user) = (DVec3::new(10.0, 20.0, 80.0), DVec3::new(100.0, 140.0, 1.5));
        let l = link_loss(&m, LinkKind::Access, uav, user);
        assert_loss(&l, want, &format!("a2g {env:?}"));
    }
}

#[test]
fn a2g_straight_down_tends_to_free_space_plus_eta_los() {
    // Suburban: P_LOS(90°) = 1/(1 + 4.88 e^(−0.43·85.12)) = 1 − 7e−16. Free space over the
    // 98.5 m at 3.5 GHz is 83.1979 dB; + η_LOS = 0.1 dB (hand value below).
    let m = model(Profile::Paper, UavAccess::A2g, A2gEnvironment::Suburban);
    let l = link_loss(
        &m,
        LinkKind::Access,
        DVec3::new(5.0, 5.0, 100.0),
        DVec3::new(5.0, 5.0, 1.5),
    );
    assert!((l.pl_db - 83.29786871884112).abs() < 1e-9, "{l:?}");
    assert!((l.pl_los_db - 83.29786871884112).abs() < 1e-9, "{l:?}");
    // And far from the UAV every environment's P_LOS falls (θ → 0).
    for env in [
        A2gEnvironment::Suburban,
        A2gEnvironment::Urban,
        A2gEnvironment::DenseUrban,
        A2gEnvironment::HighriseUrban,
    ] {
        let m = model(Profile::Paper, UavAccess::A2g, env);
        let near = link_loss(
            &m,
            LinkKind::Access,
            DVec3::new(0.0, 0.0, 100.0),
            DVec3::new(10.0, 0.0, 1.5),
        );
        let far = link_loss(
            &m,
            LinkKind::Access,
            DVec3::new(0.0, 0.0, 100.0),
            DVec3::new(3000.0, 0.0, 1.5),
        );
        assert!(
            near.p_los > far.p_los && far.p_los < 0.1,
            "{env:?}: {near:?} {far:?}"
        );
    }
    // Free space itself: 20 log10(4π f d / c), 1 km at 3.5 GHz = 103.3291 dB by hand.
    assert!((free_space_db(1000.0, 3.5) - 103.32914410888888).abs() < 1e-9);
}

#[test]
fn uma_av_sigma_of_shadow_fading_follows_the_height() {
    // 4.64·e^(−0.0066·50) = 3.33581 dB (hand value below); NLOS 6 dB.
    let (los, nlos) = uma_av_sigmas_db(50.0);
    assert!((los - 3.3358061231241374).abs() < 1e-12 && nlos == 6.0);
}

#[test]
fn the_model_steps_at_22_5_m_and_is_unchanged_below() {
    let m = model(Profile::Paper, UavAccess::Tr36777, A2gEnvironment::Urban);
    let user = DVec3::new(300.0, 0.0, 1.5);
    let at = |h: f64| link_loss(&m, LinkKind::Access, DVec3::new(0.0, 0.0, h), user);
    // At 22.5 m the access link is eqs. 1-5 with the user as UT (C'(1.5) = 0):
    // P_LOS = 18/300 + e^(−300/63)(1 − 18/300) = 0.068036 (hand value below).
    assert!((at(22.5).p_los - 0.06803635091090489).abs() < 1e-12);
    // A hair above it, UMa-AV: d1 = 18, p1 = 4300 log10(22.6) − 3800 = 2022.7 m,
    // P_LOS = 18/300 + e^(−300/2022.7)(1 − 18/300) = 0.870427.
    assert!((at(22.6).p_los - 0.8704266170760637).abs() < 1e-12);
    // Backhaul below the macro at 20 m: eqs. 1-5 with the UAV as UT, as before SPEC.md 4.1;
    // the ground rule gives the same link.
    let macro_ = DVec3::new(400.0, 0.0, 32.0);
    let uav = DVec3::new(0.0, 0.0, 20.0);
    let bh = link_loss(&m, LinkKind::Backhaul, macro_, uav);
    let ground = link_loss(&m, LinkKind::Ground, macro_, uav);
    assert_eq!(bh, ground);
}

/// SPEC.md 4.1 evaluated directly for a UAV at `h` and a ground end at `g`, paper profile
/// (UMa-AV; `a2g` urban when `a2g`): the average path loss [dB].
fn direct_pl_db(h: DVec3, g: DVec3, a2g: bool) -> f64 {
    let d2 = ((h.x - g.x).powi(2) + (h.y - g.y).powi(2)).sqrt();
    let d3 = (d2 * d2 + (h.z - g.z).powi(2)).sqrt();
    if a2g {
        let theta = ((h.z - g.z) / d2).atan().to_degrees();
        let p = 1.0 / (1.0 + 9.61 * (-0.16 * (theta - 9.61)).exp());
        let fs = 20.0 * (4.0 * std::f64::consts::PI * 3.5e9 * d3 / 299_792_458.0).log10();
        return p * (fs + 1.0) + (1.0 - p) * (fs + 20.0);
    }
    let z = h.z;
    let d1 = (460.0 * z.log10() - 700.0).max(18.0);
    let p1 = 4300.0 * z.log10() - 3800.0;
    let p = if z > 100.0 || d2 <= d1 {
        1.0
    } else {
        d1 / d2 + (-d2 / p1).exp() * (1.0 - d1 / d2)
    };
    let los = 28.0 + 22.0 * d3.log10() + 20.0 * 3.5f64.log10();
    let nlos = -17.5
        + (46.0 - 7.0 * z.log10()) * d3.log10()
        + 20.0 * (40.0 * std::f64::consts::PI * 3.5 / 3.0).log10();
    p * los + (1.0 - p) * nlos
}

/// The gain stage of a one-UAV scenario at `z` m: every backhaul and access gain of its
/// candidates against 10^((G_tx + G_rx − PL)/10) with PL evaluated directly.
fn check_stage(extra: &str, z: f64, a2g: bool) {
    let s = Scenario::from_toml(&format!("[candidates]\nuavs = 1\nz_m = [{z:?}]\n{extra}"))
        .expect("scenario");
    let users = phase_users(&s, 0);
    let p = Placements::new(&s);
    let g = PhaseGains::new(&s, 0, &users, false, Some(&p));
    let cells = macro_cells(&s, false);
    let mech = s.mechanical_tilt();
    let sector = |az: f64, tilt: f64| Sector {
        azimuth_deg: az,
        downtilt_deg: tilt,
    };
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b;
    for (k, cand) in p.all().iter().enumerate().step_by(3) {
        // Access: every sector to every fifth user.
        for (sec, az) in s.layout.sector_azimuths_deg.iter().enumerate() {
            for (u, user) in users.iter().enumerate().step_by(5) {
                let tx = sector_gain_dbi(
                    &s.antenna,
                    sector(*az, cand.tilt_deg),
                    cand.pos,
                    user.pos,
                    mech,
                );
                let want = 10f64.powf((tx - direct_pl_db(cand.pos, user.pos, a2g)) / 10.0);
                assert!(rel(g.g_au(k, sec, u), want), "access k {k} s {sec} u {u}");
            }
        }
        // Backhaul (always UMa-AV above 22.5 m): the donor-facing sector to every cell.
        let direct = |c: usize, sec: usize| {
            let cell = &cells[c];
            let tx = sector_gain_dbi(
                &s.antenna,
                sector(cell.azimuth_deg, s.macro_bs.downtilt_deg),
                cell.pos,
                cand.pos,
                mech,
            );
            let az = s.layout.sector_azimuths_deg[sec];
            let rx = sector_gain_dbi(
                &s.antenna,
                sector(az, cand.tilt_deg),
                cand.pos,
                cell.pos,
                mech,
            );
            10f64.powf((tx + rx - direct_pl_db(cand.pos, cell.pos, false)) / 10.0)
        };
        let donor = g.donor[k] as usize;
        let dsec = (0..SECTORS)
            .max_by(|a, b| direct(donor, *a).total_cmp(&direct(donor, *b)))
            .unwrap();
        for c in 0..cells.len() {
            assert!(rel(g.g_bh(k, c), direct(c, dsec)), "backhaul k {k} c {c}");
        }
    }
}

#[test]
fn backhaul_and_access_gains_through_the_whole_stage() {
    check_stage("", 60.0, false);
    check_stage("", 150.0, false);
    check_stage("[propagation]\nuav_access = \"a2g\"\n", 120.0, true);
}

#[test]
fn heights_out_of_range_and_unknown_models_are_refused_with_the_key() {
    for (toml, key, says) in [
        (
            "[candidates]\nz_m = [10.0, 301.0]\n",
            "candidates.z_m",
            "300",
        ),
        ("[candidates]\nz_m = [1.5, 20.0]\n", "candidates.z_m", "1.5"),
        (
            "[users]\nheight_m = 12.0\n[candidates]\nz_m = [10.0, 50.0]\n",
            "candidates.z_m",
            "users.height_m",
        ),
        (
            "[propagation]\nuav_access = \"36.777\"\n",
            "propagation.uav_access",
            "a2g",
        ),
        (
            "[propagation]\na2g_environment = \"rural\"\n",
            "propagation.a2g_environment",
            "highrise_urban",
        ),
    ] {
        let e = Scenario::from_toml(toml).expect_err(toml).to_string();
        assert!(e.contains(key) && e.contains(says), "{toml:?}: {e}");
    }
    // The paper's heights, 300 m itself and a UAV above the macro sites are fine.
    for z in ["[10.0, 20.0]", "[22.6, 32.0, 50.0, 300.0]"] {
        Scenario::from_toml(&format!("[candidates]\nz_m = {z}\n")).expect(z);
    }
}
