//! log2(1 + SINR) for the spectral efficiencies (eq. 7), in bulk.
//!
//! A table needs about 38 million of them (every user's rate in every placement), and the
//! C library's `log2` is a call per value that cannot be vectorised — it was a quarter of
//! the CPU path's time. This is musl's `log2` (from FreeBSD's e_log2.c, < 1 ulp), written
//! without branches for the inputs a spectral efficiency sees (normal, finite, ≥ 1) so that
//! the compiler turns a loop of it into SIMD code; anything else goes to `f64::log2`. It uses
//! no fused multiply-add, so the SIMD and the scalar builds round identically: same table on
//! every x86-64 machine.

use crate::simd::Simd;

// musl's constants, as the bit patterns its source gives.
const IVLN2HI: f64 = f64::from_bits(0x3ff7_1547_6520_0000);
const IVLN2LO: f64 = f64::from_bits(0x3de7_05fc_2eef_a200);
const LG1: f64 = f64::from_bits(0x3fe5_5555_5555_5593);
const LG2: f64 = f64::from_bits(0x3fd9_9999_9997_fa04);
const LG3: f64 = f64::from_bits(0x3fd2_4924_9422_9359);
const LG4: f64 = f64::from_bits(0x3fcc_71c5_1d8e_78af);
const LG5: f64 = f64::from_bits(0x3fc7_4664_96cb_03de);
const LG6: f64 = f64::from_bits(0x3fc3_9a09_d078_c69f);
const LG7: f64 = f64::from_bits(0x3fc2_f112_df3e_5244);

/// log2(x) for normal finite x > 0, branch-free [-].
#[inline(always)]
fn log2_normal(x: f64) -> f64 {
    let bits = x.to_bits();
    // Reduce x to 2^k · m with m in [√2/2, √2): shift the exponent field so that mantissas
    // above √2 carry into it.
    let hx = (bits >> 32) + (0x3ff0_0000 - 0x3fe6_a09e);
    let e = hx >> 20;
    let m = f64::from_bits((((hx & 0x000f_ffff) + 0x3fe6_a09e) << 32) | (bits & 0xffff_ffff));
    // k = e - 1023 as f64 through the 2^52 trick (integer → float without a conversion
    // instruction that SIMD units lack for 64-bit lanes).
    let k = f64::from_bits(0x4330_0000_0000_0000 | e) - (4_503_599_627_370_496.0 + 1023.0);

    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;

    // hi + lo = log(m) with hi exact to 32 bits, so that hi · IVLN2HI is exact.
    let hi = f64::from_bits((f - hfsq).to_bits() & 0xffff_ffff_0000_0000);
    let lo = f - hi - hfsq + s * (hfsq + r);
    let val_hi = hi * IVLN2HI;
    let val_lo = (lo + hi) * IVLN2LO + lo * IVLN2HI;
    let sum = k + val_hi;
    (val_lo + ((k - sum) + val_hi)) + sum
}

/// Whether `log2_normal` is exact to < 1 ulp for x.
#[inline(always)]
fn in_domain(x: f64) -> bool {
    (f64::MIN_POSITIVE..f64::INFINITY).contains(&x)
}

/// log2(1 + x) of one value [-] (same bits as one element of `log2_1p_into`).
#[inline]
pub fn log2_1p(x: f64) -> f64 {
    let y = 1.0 + x;
    if in_domain(y) {
        log2_normal(y)
    } else {
        y.log2()
    }
}

/// The branch-free pass over everything, checking the domain on the way; redone value by
/// value (the same bits where the pass was exact) if anything was outside it.
#[inline(always)]
fn bulk(xs: &[f64], out: &mut [f64]) {
    assert_eq!(xs.len(), out.len());
    let mut ok = true;
    for (o, &x) in out.iter_mut().zip(xs) {
        let y = 1.0 + x;
        ok &= in_domain(y);
        *o = log2_normal(y);
    }
    if !ok {
        out.iter_mut().zip(xs).for_each(|(o, &x)| *o = log2_1p(x));
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn bulk_avx2(xs: &[f64], out: &mut [f64]) {
    bulk(xs, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn bulk_avx512(xs: &[f64], out: &mut [f64]) {
    bulk(xs, out)
}

/// out[i] = log2(1 + xs[i]) [-], on the widest SIMD the CPU has (same bits on each).
pub fn log2_1p_into(xs: &[f64], out: &mut [f64]) {
    match Simd::detect() {
        // SAFETY: `detect` has checked the CPU for the build's instruction set.
        #[cfg(target_arch = "x86_64")]
        Simd::Avx512 => unsafe { bulk_avx512(xs, out) },
        #[cfg(target_arch = "x86_64")]
        Simd::Avx2 => unsafe { bulk_avx2(xs, out) },
        _ => bulk(xs, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn matches_the_c_library_within_one_ulp() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|_| 10f64.powf(rng.random_range(-12.0..12.0)))
            .collect();
        // Around 1 + x = √2 (the reduction's switch point), at 0 and at powers of two.
        xs.extend([
            0.0,
            1e-300,
            0.414_213_562_373_095,
            0.414_213_562_373_096,
            1.0,
            3.0,
            7.0,
        ]);
        let mut worst = 0;
        for &x in &xs {
            let want = (1.0 + x).log2();
            let got = log2_1p(x);
            if want != 0.0 {
                worst = worst.max(ulps(got, want));
            } else {
                assert_eq!(got, 0.0);
            }
        }
        eprintln!(
            "log2_1p vs the C library: worst error {worst} ulp over {} values",
            xs.len()
        );
        assert!(worst <= 1, "worst error {worst} ulp");
    }

    #[test]
    fn bulk_equals_scalar_and_handles_values_outside_the_domain() {
        let mut xs = vec![0.5, 1e9, -1.0, f64::INFINITY, f64::NAN, -2.0, 3.0];
        let want: Vec<f64> = xs.iter().map(|&x| (1.0 + x).log2()).collect();
        let scalar: Vec<f64> = xs.iter().map(|&x| log2_1p(x)).collect();
        let input = std::mem::take(&mut xs);
        xs.resize(input.len(), 0.0);
        log2_1p_into(&input, &mut xs);
        for ((g, s), w) in xs.iter().zip(&scalar).zip(&want) {
            assert_eq!(g.to_bits(), s.to_bits());
            assert!(g.is_nan() && w.is_nan() || ulps(*g, *w) <= 1, "{g} vs {w}");
        }
        assert_eq!(xs[2], f64::NEG_INFINITY);
        assert_eq!(xs[3], f64::INFINITY);
    }
}
