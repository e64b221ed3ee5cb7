//! e^x on lanes, the one transcendental of the step (the flash pulse, eq. 16).
//!
//! Built from the operations every SIMD path does alike (add, multiply, floor, the exponent
//! field), with no fused multiply-add, so that AVX-512, AVX2, SSE2 and NEON give the same bits:
//! Cody–Waite reduction x = r·ln 2 + y with |y| ≤ ln 2/2, a Taylor polynomial of e^y in
//! Horner form, and 2^r written into the exponent. Within 1 ulp of the correctly rounded e^x
//! (tested below) for x in the normal range; the pulse needs x = −2φ ∈ (−2, 0].

use super::exp_constants::ExpConstants;
use super::lanes::Lanes;

/// k! for k = 0..=13, exact in f64.
const FACTORIAL: [f64; 14] = [
    1.0,
    1.0,
    2.0,
    6.0,
    24.0,
    120.0,
    720.0,
    5040.0,
    40320.0,
    362_880.0,
    3_628_800.0,
    39_916_800.0,
    479_001_600.0,
    6_227_020_800.0,
];

/// e^x in every lane. NaN gives NaN; x far outside the normal range gives a finite wrong value
/// (its r is clamped), which no caller keeps: the step masks the lanes outside the arc.
#[inline(always)]
pub fn exp<V: Lanes>(x: V) -> V {
    let (r_min, r_max) = V::Scalar::R_RANGE;
    let r = (x * V::lit(std::f64::consts::LOG2_E) + V::lit(0.5))
        .floor()
        .max(V::lit(r_min))
        .min(V::lit(r_max));
    let y = (x - r * V::lit(V::Scalar::LN2_HI)) - r * V::lit(V::Scalar::LN2_LO);
    let degree = V::Scalar::DEGREE;
    let mut p = V::lit(1.0 / FACTORIAL[degree]);
    for k in (0..degree).rev() {
        p = p * y + V::lit(1.0 / FACTORIAL[k]);
    }
    p * r.pow2n()
}

#[cfg(test)]
mod tests {
    use super::*;
    use wide::{f32x8, f64x4};

    /// Distance in ulps of `got` from `want` (both finite, same sign).
    fn ulps_f64(got: f64, want: f64) -> u64 {
        (got.to_bits() as i64 - want.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn f64_exp_is_within_one_ulp_over_the_pulse_range_and_beyond() {
        let mut worst = 0;
        for i in 0..=200_000 {
            let x = -40.0 + 80.0 * i as f64 / 200_000.0;
            let got = exp(f64x4::splat(x)).lane(0);
            worst = worst.max(ulps_f64(got, x.exp()));
        }
        assert!(worst <= 1, "worst error {worst} ulp");
    }

    #[test]
    fn f32_exp_is_within_one_ulp_of_the_rounded_exact_value() {
        let mut worst = 0;
        for i in 0..=200_000 {
            let x = (-20.0 + 40.0 * i as f64 / 200_000.0) as f32;
            let got = exp(f32x8::splat(x)).lane(0);
            let want = (x as f64).exp() as f32;
            worst = worst.max((got.to_bits() as i64 - want.to_bits() as i64).unsigned_abs());
        }
        assert!(worst <= 1, "worst error {worst} ulp");
    }

    #[test]
    fn exact_points_and_nan() {
        assert_eq!(exp(f64x4::splat(0.0)).lane(0), 1.0);
        assert_eq!(exp(f32x8::splat(0.0)).lane(0), 1.0);
        assert!(exp(f64x4::splat(f64::NAN)).lane(0).is_nan());
        assert!(exp(f32x8::splat(f32::NAN)).lane(0).is_nan());
    }
}
