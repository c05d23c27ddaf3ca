// LOS probability and average path loss of one link (SPEC.md 4, 4.1). Twin of
// src/propagation.rs: same function names and branches, in f32. The evaluator's gains are
// computed on the host in f64 (src/phase/gains.rs); these serve the `links` kernel, tested
// against the Rust twins. SPEED_OF_LIGHT, LOS_DISTANCE_M, UMA_MIN_D2D_M, MIN_D3D_M,
// UMA_AV_*_HEIGHT_M and the PROFILE_*, LINK_* and ACCESS_* codes are generated from the Rust
// constants (src/backend/gpu/shaders.rs).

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

// The path-loss settings `link_loss` needs: PathModel of src/propagation.rs, with the a2g
// environment as its parameters (a, b, eta_los_db, eta_nlos_db).
struct PathModel {
    profile: u32,
    uav_access: u32,
    fc_ghz: f32,
    a2g: vec4<f32>,
}

// Model of src/propagation.rs: `model` is MODEL_UMA (with bs, ut), MODEL_UMA_AV (with h)
// or MODEL_A2G.
struct Model {
    model: u32,
    bs: vec3<f32>,
    ut: vec3<f32>,
    h: f32,
}

fn model_of(m: PathModel, kind: u32, a: vec3<f32>, b: vec3<f32>) -> Model {
    var bs = b;
    var ut = a;
    if a.z >= b.z {
        bs = a;
        ut = b;
    }
    if kind == LINK_ACCESS {
        if m.uav_access == ACCESS_A2G {
            return Model(MODEL_A2G, a, b, a.z);
        }
        if a.z > UMA_AV_MIN_HEIGHT_M {
            return Model(MODEL_UMA_AV, a, b, a.z);
        }
    }
    if kind == LINK_BACKHAUL {
        if b.z > UMA_AV_MIN_HEIGHT_M {
            return Model(MODEL_UMA_AV, a, b, b.z);
        }
        return Model(MODEL_UMA, a, b, b.z);
    }
    return Model(MODEL_UMA, bs, ut, ut.z);
}

fn uma_av_los_probability(d2d: f32, h: f32) -> f32 {
    if h > UMA_AV_LOS_HEIGHT_M {
        return 1.0;
    }
    let p1 = 4300.0 * log10(h) - 3800.0;
    let d1 = max(460.0 * log10(h) - 700.0, LOS_DISTANCE_M);
    if d2d <= d1 {
        return 1.0;
    }
    return d1 / d2d + exp(-d2d / p1) * (1.0 - d1 / d2d);
}

fn uma_av_path_loss_nlos(d3d: f32, fc_ghz: f32, h: f32) -> f32 {
    return -17.5 + (46.0 - 7.0 * log10(h)) * log10(d3d)
        + 20.0 * log10(40.0 * PI * fc_ghz / 3.0);
}

// (LOS, NLOS) [dB].
fn uma_av_sigmas_db(h: f32) -> vec2<f32> {
    return vec2<f32>(4.64 * exp(-0.0066 * h), 6.0);
}

fn free_space_db(d3d: f32, fc_ghz: f32) -> f32 {
    // 4 pi 1e9 / c folded into one constant so that the product stays in f32 range.
    return 20.0 * log10(4.0 * PI * (1e9 / SPEED_OF_LIGHT) * fc_ghz * d3d);
}

fn a2g_los_probability(env: vec4<f32>, theta_deg: f32) -> f32 {
    return 1.0 / (1.0 + env.x * exp(-env.y * (theta_deg - env.x)));
}

fn link_loss(m: PathModel, kind: u32, a: vec3<f32>, b: vec3<f32>) -> LinkLoss {
    let model = model_of(m, kind, a, b);
    if model.model == MODEL_UMA_AV {
        return uma_av_loss(m, a, b, model.h);
    }
    if model.model == MODEL_A2G {
        return a2g_loss(m, a, b);
    }
    return uma_loss(m.profile, m.fc_ghz, model.bs, model.ut);
}

// (d2d, d3d) [m], d2d clamped to the UMa minimum under profile `38901`.
fn distances(profile: u32, a: vec3<f32>, b: vec3<f32>) -> vec2<f32> {
    var d2d = distance(a.xy, b.xy);
    if profile == PROFILE_38901 {
        d2d = max(d2d, UMA_MIN_D2D_M);
    }
    let dz = a.z - b.z;
    return vec2<f32>(d2d, max(sqrt(d2d * d2d + dz * dz), MIN_D3D_M));
}

fn combined(d: vec2<f32>, p_los: f32, pl_los_db: f32, pl_nlos_db: f32) -> LinkLoss {
    let pl_db = p_los * pl_los_db + (1.0 - p_los) * pl_nlos_db;
    return LinkLoss(d.x, d.y, p_los, pl_los_db, pl_nlos_db, pl_db);
}

fn uma_av_loss(m: PathModel, a: vec3<f32>, b: vec3<f32>, h: f32) -> LinkLoss {
    let d = distances(m.profile, a, b);
    let los = path_loss_los(d.y, m.fc_ghz);
    var nlos = uma_av_path_loss_nlos(d.y, m.fc_ghz, h);
    if m.profile == PROFILE_38901 {
        nlos = max(nlos, los);
    }
    return combined(d, uma_av_los_probability(d.x, h), los, nlos);
}

fn a2g_loss(m: PathModel, a: vec3<f32>, b: vec3<f32>) -> LinkLoss {
    let d = distances(PROFILE_PAPER, a, b);
    let theta_deg = degrees(atan2(a.z - b.z, d.x));
    let fspl = free_space_db(d.y, m.fc_ghz);
    let p_los = a2g_los_probability(m.a2g, theta_deg);
    return combined(d, p_los, fspl + m.a2g.z, fspl + m.a2g.w);
}

fn uma_loss(profile: u32, fc_ghz: f32, bs: vec3<f32>, ut: vec3<f32>) -> LinkLoss {
    let d = distances(profile, bs, ut);
    let p_los = los_probability(d.x, ut.z);
    var pl_los_db = path_loss_los(d.y, fc_ghz);
    var pl_nlos_db = path_loss_nlos(d.y, fc_ghz, ut.z);
    if profile == PROFILE_38901 {
        pl_los_db = path_loss_los_38901(d.x, d.y, fc_ghz, bs.z, ut.z);
        pl_nlos_db = max(pl_los_db, pl_nlos_db);
    }
    return combined(d, p_los, pl_los_db, pl_nlos_db);
}

fn shadow_sigma_db(p_los: f32, sigma_los_db: f32, sigma_nlos_db: f32) -> f32 {
    return p_los * sigma_los_db + (1.0 - p_los) * sigma_nlos_db;
}
