//! Which SIMD build of the bulk passes (`link::evaluate`, `log2::log2_1p_into`) runs on this
//! CPU. Cheap to ask on every call: the standard library caches the CPUID answer.

/// The instruction sets the passes are compiled for, widest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    Avx512,
    Avx2,
    Baseline,
}

impl Simd {
    /// The widest build this CPU can run.
    #[inline]
    pub fn detect() -> Simd {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Simd::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Simd::Avx2;
            }
        }
        Simd::Baseline
    }

    /// "AVX-512", "AVX2" or "baseline", as `skyhaul info` and the adapter string print it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Avx512 => "AVX-512",
            Simd::Avx2 => "AVX2",
            Simd::Baseline => "baseline",
        }
    }
}
