// LOS probability and average path loss of one link (SPEC.md 4). Twin of src/propagation.rs:
// same function names and branches, in f32. The evaluator's gains are computed on the host
// in f64 (src/phase/gains.rs); these serve the `links` kernel, tested against the Rust twins.
// SPEED_OF_LIGHT, LOS_DISTANCE_M, UMA_MIN_D2D_M, MIN_D3D_M and the PROFILE_* codes are
// generated from the Rust constants (src/backend/gpu/shaders.rs).

// WGSL has log2 only.
fn log10(x: f32) -> f32 {
    return log2(x) * 0.30102999566;
}

struct LinkLoss {
    d2d: f32,
    d3d: f32,
    p_los: f32,
    pl_los_db: f32,
    pl_nlos_db: f32,
    pl_db: f32,
}

fn c_prime(h_ut: f32) -> f32 {
    if h_ut <= 13.0 {
        return 0.0;
    }
    return pow((h_ut - 13.0) / 10.0, 1.5);
}

fn los_probability(d2d: f32, h_ut: f32) -> f32 {
    if d2d <= LOS_DISTANCE_M {
        return 1.0;
    }
    let base = LOS_DISTANCE_M / d2d + exp(-d2d / 63.0) * (1.0 - LOS_DISTANCE_M / d2d);
    let r = d2d / 100.0;
    let height = 1.0 + c_prime(h_ut) * 1.25 * r * r * r * exp(-d2d / 150.0);
    return min(base * height, 1.0);
}

fn path_loss_los(d3d: f32, fc_ghz: f32) -> f32 {
    return 28.0 + 22.0 * log10(d3d) + 20.0 * log10(fc_ghz);
}

fn path_loss_nlos(d3d: f32, fc_ghz: f32, h_ut: f32) -> f32 {
    return 13.54 + 39.08 * log10(d3d) + 20.0 * log10(fc_ghz) - 0.6 * (h_ut - 1.5);
}

fn path_loss_los_38901(d2d: f32, d3d: f32, fc_ghz: f32, h_bs: f32, h_ut: f32) -> f32 {
    // fc in GHz times 1e9 / c, folded so that the product stays in f32 range and precision.
    let d_bp = 4.0 * (h_bs - 1.0) * (h_ut - 1.0) * fc_ghz * (1e9 / SPEED_OF_LIGHT);
    if d2d <= d_bp {
        return path_loss_los(d3d, fc_ghz);
    }
    return 28.0 + 40.0 * log10(d3d) + 20.0 * log10(fc_ghz)
        - 9.0 * log10(d_bp * d_bp + (h_bs - h_ut) * (h_bs - h_ut));
}

fn link_loss(profile: u32, fc_ghz: f32, a: vec3<f32>, b: vec3<f32>) -> LinkLoss {
    var bs = b;
    var ut = a;
    if a.z >= b.z {
        bs = a;
        ut = b;
    }
    let h_bs = bs.z;
    let h_ut = ut.z;
    var d2d = distance(bs.xy, ut.xy);
    if profile == PROFILE_38901 {
        d2d = max(d2d, UMA_MIN_D2D_M);
    }
    let d3d = max(sqrt(d2d * d2d + (h_bs - h_ut) * (h_bs - h_ut)), MIN_D3D_M);
    let p_los = los_probability(d2d, h_ut);
    var pl_los_db = path_loss_los(d3d, fc_ghz);
    var pl_nlos_db = path_loss_nlos(d3d, fc_ghz, h_ut);
    if profile == PROFILE_38901 {
        pl_los_db = path_loss_los_38901(d2d, d3d, fc_ghz, h_bs, h_ut);
        pl_nlos_db = max(pl_los_db, pl_nlos_db);
    }
    let pl_db = p_los * pl_los_db + (1.0 - p_los) * pl_nlos_db;
    return LinkLoss(d2d, d3d, p_los, pl_los_db, pl_nlos_db, pl_db);
}

fn shadow_sigma_db(p_los: f32, sigma_los_db: f32, sigma_nlos_db: f32) -> f32 {
    return p_los * sigma_los_db + (1.0 - p_los) * sigma_nlos_db;
}
