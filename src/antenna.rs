//! The BS sector element pattern of 38.901 Table 7.3-1 with electrical downtilt
//! (SPEC.md 5). Twin: `shaders/antenna.wgsl` (same function names).

use glam::DVec3;

use crate::scenario::Antenna;

/// One BS sector: its boresight and tilt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector {
    /// Boresight azimuth [deg].
    pub azimuth_deg: f64,
    /// Downtilt [deg], positive below the horizon.
    pub downtilt_deg: f64,
}

/// Wraps an angle to (-180, 180] [deg].
pub fn wrap_deg(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 {
        180.0
    } else {
        w
    }
}

/// Zenith angle θ from `from` towards `to` [deg]: 90 at the horizon, above 90 looking down.
pub fn zenith_deg(from: DVec3, to: DVec3) -> f64 {
    let d2d = from.truncate().distance(to.truncate());
    90.0 - (to.z - from.z).atan2(d2d).to_degrees()
}

/// Azimuth φ from `from` towards `to` [deg], counter-clockwise from +x.
pub fn azimuth_deg(from: DVec3, to: DVec3) -> f64 {
    let d = to - from;
    d.y.atan2(d.x).to_degrees()
}

/// Element gain G = G_max + A(θ, φ) [dBi] with θ, φ in the sector's frame: θ_tilt = 90° +
/// downtilt, φ off boresight.
pub fn element_gain_dbi(p: &Antenna, theta_deg: f64, phi_deg: f64, downtilt_deg: f64) -> f64 {
    let bw = p.beamwidth_deg;
    let cap = p.max_attenuation_db;
    let tv = (theta_deg - (90.0 + downtilt_deg)) / bw;
    let a_v = -(12.0 * tv * tv).min(cap);
    let ph = phi_deg / bw;
    let a_h = -(12.0 * ph * ph).min(cap);
    p.max_gain_dbi - (-(a_v + a_h)).min(cap)
}

/// Gain of `sector` located at `from` towards a receiver at `to` [dBi].
///
/// With `mechanical` (profile `38901` option), the panel is rotated by the downtilt (38.901
/// eq. 7.1-7/8) and the pattern evaluated untilted in the rotated frame; otherwise the tilt is
/// electrical (TR 36.873 form).
pub fn sector_gain_dbi(
    p: &Antenna,
    sector: Sector,
    from: DVec3,
    to: DVec3,
    mechanical: bool,
) -> f64 {
    let theta = zenith_deg(from, to);
    let phi = wrap_deg(azimuth_deg(from, to) - sector.azimuth_deg);
    if !mechanical {
        return element_gain_dbi(p, theta, phi, sector.downtilt_deg);
    }
    let (tl, pl) = rotate_mechanical(theta, phi, sector.downtilt_deg);
    element_gain_dbi(p, tl, pl, 0.0)
}

/// 38.901 eq. 7.1-7/8 with bearing α = 0 (already removed), downtilt β, slant γ = 0:
/// angles in the panel's local frame [deg].
pub fn rotate_mechanical(theta_deg: f64, phi_deg: f64, downtilt_deg: f64) -> (f64, f64) {
    let (t, f, b) = (
        theta_deg.to_radians(),
        phi_deg.to_radians(),
        downtilt_deg.to_radians(),
    );
    let cos_t = (b.cos() * t.cos() + b.sin() * f.cos() * t.sin()).clamp(-1.0, 1.0);
    let local_phi = (f.sin() * t.sin()).atan2(b.cos() * f.cos() * t.sin() - b.sin() * t.cos());
    (cos_t.acos().to_degrees(), local_phi.to_degrees())
}
