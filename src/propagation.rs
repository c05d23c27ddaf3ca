//! LOS probability and average path loss of one link (SPEC.md 4, 4.1): profile `paper` (eqs.
//! 1-5 of the paper, 38.901 UMa without breakpoint) and profile `38901` (TR 38.901 Table
//! 7.4.1-1 UMa in full) for the ground links and the UAVs up to 22.5 m; TR 36.777 Annex B
//! UMa-AV for a UAV above; Al-Hourani's air-to-ground model (`a2g`) as the alternative for
//! the UAV ↔ user links. Twin: `shaders/propagation.wgsl` (same function names).

use glam::DVec3;

use crate::scenario::{A2gEnvironment, Profile, Scenario, UavAccess};

/// Speed of light [m/s].
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;
/// 2-D distance below which a link is LOS [m] (eq. 1).
pub const LOS_DISTANCE_M: f64 = 18.0;
/// Profile `38901`: minimum 2-D distance of the UMa model [m].
pub const UMA_MIN_D2D_M: f64 = 10.0;
/// Distances are floored here so that co-located ends never give log10(0) [m].
pub const MIN_D3D_M: f64 = 1.0;
/// A UAV above this height takes TR 36.777's UMa-AV (SPEC.md 4.1) [m].
pub const UMA_AV_MIN_HEIGHT_M: f64 = 22.5;
/// Above this height UMa-AV's LOS probability is 1 (TR 36.777 Table B-1) [m].
pub const UMA_AV_LOS_HEIGHT_M: f64 = 100.0;

/// What the ends of a link are (SPEC.md 4, 4.1): the model and its heights follow from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkKind {
    /// Neither end is a UAV (macro ↔ user): the higher end is the BS end.
    Ground,
    /// UAV ↔ user: the first end is the UAV.
    Access,
    /// Macro ↔ UAV: the second end is the UAV.
    Backhaul,
}

/// The scenario's path-loss settings, what `link_loss` needs (SPEC.md 4, 4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathModel {
    pub profile: Profile,
    /// Carrier frequency [GHz].
    pub fc_ghz: f64,
    pub uav_access: UavAccess,
    pub a2g: A2gEnvironment,
}

impl PathModel {
    /// The path-loss settings of a scenario.
    pub fn new(s: &Scenario) -> Self {
        PathModel {
            profile: s.propagation.profile,
            fc_ghz: s.layout.carrier_ghz,
            uav_access: s.propagation.uav_access,
            a2g: s.propagation.a2g_environment,
        }
    }
}

/// The model that applies to a link (SPEC.md 4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    /// The profile's UMa formulas with this BS end and UT end.
    Uma { bs: DVec3, ut: DVec3 },
    /// UMa-AV with the UAV at `h` [m].
    UmaAv { h: f64 },
    /// The air-to-ground model (access links only).
    A2g,
}

/// Which model a link of `kind` between `a` and `b` takes: a link with a UAV end takes the
/// UAV's height whichever end is higher; up to 22.5 m nothing changes from SPEC.md 4.
pub fn model_of(m: &PathModel, kind: LinkKind, a: DVec3, b: DVec3) -> Model {
    let higher_is_bs = || {
        let (bs, ut) = if a.z >= b.z { (a, b) } else { (b, a) };
        Model::Uma { bs, ut }
    };
    match kind {
        LinkKind::Ground => higher_is_bs(),
        LinkKind::Access if m.uav_access == UavAccess::A2g => Model::A2g,
        LinkKind::Access if a.z > UMA_AV_MIN_HEIGHT_M => Model::UmaAv { h: a.z },
        LinkKind::Access => higher_is_bs(),
        LinkKind::Backhaul if b.z > UMA_AV_MIN_HEIGHT_M => Model::UmaAv { h: b.z },
        LinkKind::Backhaul => Model::Uma { bs: a, ut: b },
    }
}

/// Geometry and results of one link, as `skyhaul links` prints them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkLoss {
    /// 2-D distance [m] (after the profile's clamp).
    pub d2d: f64,
    /// 3-D distance [m].
    pub d3d: f64,
    /// LOS probability [-].
    pub p_los: f64,
    /// LOS / NLOS path loss [dB].
    pub pl_los_db: f64,
    pub pl_nlos_db: f64,
    /// Average path loss P·PL_LOS + (1-P)·PL_NLOS [dB] (eq. 5).
    pub pl_db: f64,
}

/// C'(h_UT) of eq. 2 [-].
pub fn c_prime(h_ut: f64) -> f64 {
    if h_ut <= 13.0 {
        0.0
    } else {
        ((h_ut - 13.0) / 10.0).powf(1.5)
    }
}

/// LOS probability of eq. 1 [-], clipped to 1 (the unclipped formula exceeds 1 just above
/// 18 m when h_UT > 13 m).
pub fn los_probability(d2d: f64, h_ut: f64) -> f64 {
    if d2d <= LOS_DISTANCE_M {
        return 1.0;
    }
    let base = LOS_DISTANCE_M / d2d + (-d2d / 63.0).exp() * (1.0 - LOS_DISTANCE_M / d2d);
    let height = 1.0 + c_prime(h_ut) * 1.25 * (d2d / 100.0).powi(3) * (-d2d / 150.0).exp();
    (base * height).min(1.0)
}

/// LOS path loss of eq. 3 [dB]; `fc` in GHz.
pub fn path_loss_los(d3d: f64, fc_ghz: f64) -> f64 {
    28.0 + 22.0 * d3d.log10() + 20.0 * fc_ghz.log10()
}

/// NLOS path loss of eq. 4 [dB] (38.901's PL'_UMa-NLOS).
pub fn path_loss_nlos(d3d: f64, fc_ghz: f64, h_ut: f64) -> f64 {
    13.54 + 39.08 * d3d.log10() + 20.0 * fc_ghz.log10() - 0.6 * (h_ut - 1.5)
}

/// 38.901 UMa LOS path loss with the breakpoint (Table 7.4.1-1, h_E = 1 m) [dB].
pub fn path_loss_los_38901(d2d: f64, d3d: f64, fc_ghz: f64, h_bs: f64, h_ut: f64) -> f64 {
    let d_bp = 4.0 * (h_bs - 1.0) * (h_ut - 1.0) * fc_ghz * 1e9 / SPEED_OF_LIGHT;
    if d2d <= d_bp {
        path_loss_los(d3d, fc_ghz)
    } else {
        28.0 + 40.0 * d3d.log10() + 20.0 * fc_ghz.log10()
            - 9.0 * (d_bp * d_bp + (h_bs - h_ut) * (h_bs - h_ut)).log10()
    }
}

/// UMa-AV LOS probability (TR 36.777 Table B-1) of a UAV at `h` [m], 22.5 < h ≤ 300 [-].
pub fn uma_av_los_probability(d2d: f64, h: f64) -> f64 {
    if h > UMA_AV_LOS_HEIGHT_M {
        return 1.0;
    }
    let p1 = 4300.0 * h.log10() - 3800.0;
    let d1 = (460.0 * h.log10() - 700.0).max(LOS_DISTANCE_M);
    if d2d <= d1 {
        return 1.0;
    }
    d1 / d2d + (-d2d / p1).exp() * (1.0 - d1 / d2d)
}

/// UMa-AV NLOS path loss (TR 36.777 Table B-2) [dB]; `fc` in GHz. Its LOS path loss is
/// `path_loss_los`'s formula.
pub fn uma_av_path_loss_nlos(d3d: f64, fc_ghz: f64, h: f64) -> f64 {
    -17.5
        + (46.0 - 7.0 * h.log10()) * d3d.log10()
        + 20.0 * (40.0 * std::f64::consts::PI * fc_ghz / 3.0).log10()
}

/// UMa-AV shadow-fading standard deviations (LOS, NLOS) of a UAV at `h` [dB] (Table B-2).
pub fn uma_av_sigmas_db(h: f64) -> (f64, f64) {
    (4.64 * (-0.0066 * h).exp(), 6.0)
}

/// Free-space path loss 20 log10(4π f d / c) [dB]; `fc` in GHz.
pub fn free_space_db(d3d: f64, fc_ghz: f64) -> f64 {
    20.0 * (4.0 * std::f64::consts::PI * fc_ghz * 1e9 * d3d / SPEED_OF_LIGHT).log10()
}

/// Air-to-ground LOS probability at elevation `theta_deg` (Al-Hourani 2014) [-].
pub fn a2g_los_probability(env: A2gEnvironment, theta_deg: f64) -> f64 {
    let [a, b, _, _] = env.params();
    1.0 / (1.0 + a * (-b * (theta_deg - a)).exp())
}

/// Path loss between two antenna positions [m] of a link of `kind` (SPEC.md 4, 4.1).
pub fn link_loss(m: &PathModel, kind: LinkKind, a: DVec3, b: DVec3) -> LinkLoss {
    match model_of(m, kind, a, b) {
        Model::Uma { bs, ut } => uma_loss(m.profile, m.fc_ghz, bs, ut),
        Model::UmaAv { h } => uma_av_loss(m, a, b, h),
        Model::A2g => a2g_loss(m, a, b),
    }
}

/// 2-D and 3-D distance of a link, the 2-D one clamped to the UMa minimum under profile
/// `38901` [m].
fn distances(profile: Profile, a: DVec3, b: DVec3) -> (f64, f64) {
    let mut d2d = a.truncate().distance(b.truncate());
    if profile == Profile::Tr38901 {
        d2d = d2d.max(UMA_MIN_D2D_M);
    }
    let dz = a.z - b.z;
    (d2d, (d2d * d2d + dz * dz).sqrt().max(MIN_D3D_M))
}

/// Combines LOS and NLOS as eq. 5 does.
fn combined(d2d: f64, d3d: f64, p_los: f64, pl_los_db: f64, pl_nlos_db: f64) -> LinkLoss {
    LinkLoss {
        d2d,
        d3d,
        p_los,
        pl_los_db,
        pl_nlos_db,
        pl_db: p_los * pl_los_db + (1.0 - p_los) * pl_nlos_db,
    }
}

/// UMa-AV of a UAV at `h` (SPEC.md 4.1), combined as the profile combines UMa: profile
/// `38901` floors NLOS at LOS and clamps d2D, as it does below 22.5 m.
fn uma_av_loss(m: &PathModel, a: DVec3, b: DVec3, h: f64) -> LinkLoss {
    let (d2d, d3d) = distances(m.profile, a, b);
    let los = path_loss_los(d3d, m.fc_ghz);
    let mut nlos = uma_av_path_loss_nlos(d3d, m.fc_ghz, h);
    if m.profile == Profile::Tr38901 {
        nlos = nlos.max(los);
    }
    combined(d2d, d3d, uma_av_los_probability(d2d, h), los, nlos)
}

/// The air-to-ground model of a UAV at `a` serving a user at `b` (SPEC.md 4.1): free space
/// plus the environment's excess loss, averaged by the LOS probability at the elevation
/// angle. No 2-D minimum: straight below the UAV θ = 90°.
fn a2g_loss(m: &PathModel, a: DVec3, b: DVec3) -> LinkLoss {
    let (d2d, d3d) = distances(Profile::Paper, a, b);
    let theta_deg = (a.z - b.z).atan2(d2d).to_degrees();
    let [_, _, eta_los, eta_nlos] = m.a2g.params();
    let fspl = free_space_db(d3d, m.fc_ghz);
    let p_los = a2g_los_probability(m.a2g, theta_deg);
    combined(d2d, d3d, p_los, fspl + eta_los, fspl + eta_nlos)
}

/// Shadow-fading standard deviations (LOS, NLOS) of a link [dB]: UMa-AV's own above 22.5 m,
/// the scenario's `sigma_*` otherwise (`a2g` included).
pub fn shadow_sigmas_db(
    m: &PathModel,
    kind: LinkKind,
    a: DVec3,
    b: DVec3,
    scenario_db: (f64, f64),
) -> (f64, f64) {
    match model_of(m, kind, a, b) {
        Model::UmaAv { h } => uma_av_sigmas_db(h),
        _ => scenario_db,
    }
}

/// The profile's UMa formulas (SPEC.md 4) with `bs` the BS end and `ut` the UT end.
fn uma_loss(profile: Profile, fc_ghz: f64, bs: DVec3, ut: DVec3) -> LinkLoss {
    let (h_bs, h_ut) = (bs.z, ut.z);
    let (d2d, d3d) = distances(profile, bs, ut);
    let (pl_los_db, pl_nlos_db) = match profile {
        Profile::Paper => (
            path_loss_los(d3d, fc_ghz),
            path_loss_nlos(d3d, fc_ghz, h_ut),
        ),
        Profile::Tr38901 => {
            let los = path_loss_los_38901(d2d, d3d, fc_ghz, h_bs, h_ut);
            (los, los.max(path_loss_nlos(d3d, fc_ghz, h_ut)))
        }
    };
    combined(d2d, d3d, los_probability(d2d, h_ut), pl_los_db, pl_nlos_db)
}

/// Shadow-fading standard deviation of a link with LOS probability `p_los` [dB]: the LOS and
/// NLOS values blended like the path loss itself (eq. 5).
pub fn shadow_sigma_db(p_los: f64, sigma_los_db: f64, sigma_nlos_db: f64) -> f64 {
    p_los * sigma_los_db + (1.0 - p_los) * sigma_nlos_db
}
