// Where the kernel keeps the served MC users' rates (`rate_at`, `set_rate`, `rates_base`,
// `ul_offset`) when a phase has more MC users than `rates_private.wgsl` holds: each
// invocation's stretch of a storage buffer, `scratch_stride` f32 from the dispatch's first.
// The host joins this file or rates_private.wgsl into the module (`shaders::evaluate_module`).

// Per invocation: served MC users' DL rates region after region without gaps, then (from
// n_mc on) their UL rates.
@group(0) @binding(7) var<storage, read_write> scratch: array<f32>;

fn rate_at(i: u32) -> f32 {
    return scratch[i];
}

fn set_rate(i: u32, x: f32) {
    scratch[i] = x;
}

// Where invocation `i`'s DL rates start.
fn rates_base(i: u32) -> u32 {
    return i * P.scratch_stride;
}

// Where its UL rates start, from its DL rates'.
fn ul_offset() -> u32 {
    return P.n_mc;
}
