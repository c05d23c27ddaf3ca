// BS sector element pattern of 38.901 Table 7.3-1 with downtilt (SPEC.md 5). Twin of
// src/antenna.rs: same function names, in f32; used by the `links` kernel.

struct AntennaPattern {
    max_gain_dbi: f32,
    beamwidth_deg: f32,
    max_attenuation_db: f32,
}

fn wrap_deg(a: f32) -> f32 {
    let t = a + 180.0;
    let w = t - 360.0 * floor(t / 360.0) - 180.0;
    if w == -180.0 {
        return 180.0;
    }
    return w;
}

fn zenith_deg(tx: vec3<f32>, rx: vec3<f32>) -> f32 {
    let d2d = distance(tx.xy, rx.xy);
    return 90.0 - degrees(atan2(rx.z - tx.z, d2d));
}

fn azimuth_deg(tx: vec3<f32>, rx: vec3<f32>) -> f32 {
    let d = rx - tx;
    // atan2(0, 0) is undefined in WGSL; IEEE (and the Rust twin) give 0.
    if d.x == 0.0 && d.y == 0.0 {
        return 0.0;
    }
    return degrees(atan2(d.y, d.x));
}

fn element_gain_dbi(p: AntennaPattern, theta_deg: f32, phi_deg: f32, downtilt_deg: f32) -> f32 {
    let bw = p.beamwidth_deg;
    let cap = p.max_attenuation_db;
    let tv = (theta_deg - (90.0 + downtilt_deg)) / bw;
    let a_v = -min(12.0 * tv * tv, cap);
    let ph = phi_deg / bw;
    let a_h = -min(12.0 * ph * ph, cap);
    return p.max_gain_dbi - min(-(a_v + a_h), cap);
}

// 38.901 eq. 7.1-7/8 with bearing 0 (already removed), downtilt beta, slant 0: (theta, phi)
// in the panel's local frame [deg].
fn rotate_mechanical(theta_deg: f32, phi_deg: f32, downtilt_deg: f32) -> vec2<f32> {
    let t = radians(theta_deg);
    let f = radians(phi_deg);
    let b = radians(downtilt_deg);
    let cos_t = clamp(cos(b) * cos(t) + sin(b) * cos(f) * sin(t), -1.0, 1.0);
    let local_phi = atan2(sin(f) * sin(t), cos(b) * cos(f) * sin(t) - sin(b) * cos(t));
    return vec2<f32>(degrees(acos(cos_t)), degrees(local_phi));
}

fn sector_gain_dbi(
    p: AntennaPattern,
    azimuth: f32,
    downtilt: f32,
    tx: vec3<f32>,
    rx: vec3<f32>,
    mechanical: bool,
) -> f32 {
    let theta = zenith_deg(tx, rx);
    let phi = wrap_deg(azimuth_deg(tx, rx) - azimuth);
    if !mechanical {
        return element_gain_dbi(p, theta, phi, downtilt);
    }
    let local = rotate_mechanical(theta, phi, downtilt);
    return element_gain_dbi(p, local.x, local.y, 0.0);
}
