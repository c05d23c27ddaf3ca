//! LOS probability and average path loss of one link (SPEC.md 4): profile `paper` (eqs. 1-5
//! of the paper, 38.901 UMa without breakpoint) and profile `38901` (TR 38.901 Table 7.4.1-1
//! UMa in full). Twin: `shaders/propagation.wgsl` (same function names).

use glam::DVec3;

use crate::scenario::Profile;

/// Speed of light [m/s].
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;
/// 2-D distance below which a link is LOS [m] (eq. 1).
pub const LOS_DISTANCE_M: f64 = 18.0;
/// Profile `38901`: minimum 2-D distance of the UMa model [m].
pub const UMA_MIN_D2D_M: f64 = 10.0;
/// Distances are floored here so that co-located ends never give log10(0) [m].
pub const MIN_D3D_M: f64 = 1.0;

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

/// Path loss between two antenna positions [m]: the higher end is the BS end (SPEC.md 4).
pub fn link_loss(profile: Profile, fc_ghz: f64, a: DVec3, b: DVec3) -> LinkLoss {
    let (bs, ut) = if a.z >= b.z { (a, b) } else { (b, a) };
    let (h_bs, h_ut) = (bs.z, ut.z);
    let mut d2d = bs.truncate().distance(ut.truncate());
    if profile == Profile::Tr38901 {
        d2d = d2d.max(UMA_MIN_D2D_M);
    }
    let d3d = (d2d * d2d + (h_bs - h_ut) * (h_bs - h_ut))
        .sqrt()
        .max(MIN_D3D_M);
    let p_los = los_probability(d2d, h_ut);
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
    let pl_db = p_los * pl_los_db + (1.0 - p_los) * pl_nlos_db;
    LinkLoss {
        d2d,
        d3d,
        p_los,
        pl_los_db,
        pl_nlos_db,
        pl_db,
    }
}

/// Shadow-fading standard deviation of a link with LOS probability `p_los` [dB]: the LOS and
/// NLOS values blended like the path loss itself (eq. 5).
pub fn shadow_sigma_db(p_los: f64, sigma_los_db: f64, sigma_nlos_db: f64) -> f64 {
    p_los * sigma_los_db + (1.0 - p_los) * sigma_nlos_db
}
