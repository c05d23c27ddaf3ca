// One invocation per link: path loss (propagation.wgsl) and sector gain (antenna.wgsl) of
// arbitrary links, so that the shader twins of src/propagation.rs and src/antenna.rs are
// exercised and parity-tested (tests/gpu/gpu.rs) even though the evaluator reads
// gains the host computed in f64.

@group(0) @binding(0) var<uniform> LP: LinkParams;
@group(0) @binding(1) var<storage, read> queries: array<GpuLinkQuery>;
@group(0) @binding(2) var<storage, read_write> results: array<GpuLinkResult>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn links(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= LP.n {
        return;
    }
    let q = queries[i];
    let tx = vec3<f32>(q.from_x, q.from_y, q.from_z);
    let rx = vec3<f32>(q.to_x, q.to_y, q.to_z);
    let m = PathModel(LP.profile, LP.uav_access, LP.fc_ghz, LP.a2g);
    let l = link_loss(m, q.kind, tx, rx);
    let p = AntennaPattern(LP.max_gain_dbi, LP.beamwidth_deg, LP.max_attenuation_db);
    let g = sector_gain_dbi(p, q.azimuth_deg, q.downtilt_deg, tx, rx, LP.mechanical != 0u);
    results[i] = GpuLinkResult(l.d2d, l.d3d, l.p_los, l.pl_los_db, l.pl_nlos_db, l.pl_db, g, 0.0);
}
