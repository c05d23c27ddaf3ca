// Where the kernel keeps the served MC users' rates (`rate_at`, `set_rate`, `rates_base`,
// `ul_offset`) when a phase has at most PRIVATE_MC MC users (`paper` has 109): private
// memory. On Mesa's llvmpipe a storage access is a loop over the SIMD lanes with a bounds
// check each, and the percentiles' selection touches every value several times, so private
// memory is faster there. The host joins this file or rates_scratch.wgsl into the module
// (`shaders::evaluate_module`), by the phase's MC users.

// Served MC users' DL rates region after region without gaps, then (from PRIVATE_MC on)
// their UL rates.
var<private> rates_mc: array<f32, 2u * PRIVATE_MC>;

fn rate_at(i: u32) -> f32 {
    return rates_mc[i];
}

fn set_rate(i: u32, x: f32) {
    rates_mc[i] = x;
}

fn rates_base(i: u32) -> u32 {
    return 0u;
}

fn ul_offset() -> u32 {
    return PRIVATE_MC;
}
