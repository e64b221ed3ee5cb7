//! 512-bit vectors through AVX-512F intrinsics: 16 f32 or 8 f64 lanes.
//!
//! As in `avx2.rs`, the methods are inlined into the `#[target_feature]` entries below and do
//! what the portable vectors do, bit for bit. The [`Lanes`] masks are vectors of all-ones
//! lanes; the comparisons' k-masks are widened into them, and `select` narrows them back.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use super::{run, Pair};
use crate::integrate::{advance, Batch};
use fre_model::coefficients::Windows;
use fre_model::lanes::Lanes;
use fre_model::{Params, SummaryRecord};

macro_rules! avx512_lanes {
    (
        $name:ident, $scalar:ty, $reg:ty, $count:ty,
        $kmask:ty, $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident,
        $mul:ident, $div:ident, $cmp:ident, $blend:ident, $min:ident, $max:ident,
        $round:ident, $to_int:ident, $from_int:ident, $slli:ident, $test:ident,
        $maskz_set1:ident
    ) => {
        // SAFETY (every `unsafe` here): only reached on a processor with AVX-512F (`SimdPath`).
        hardware_vector!($name, $reg, $add, $sub, $mul, $div);
        impl BitAnd for $name {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, r: Self) -> Self {
                unsafe { $name($from_int(_mm512_and_si512($to_int(self.0), $to_int(r.0)))) }
            }
        }
        impl BitOr for $name {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, r: Self) -> Self {
                unsafe { $name($from_int(_mm512_or_si512($to_int(self.0), $to_int(r.0)))) }
            }
        }

        impl $name {
            /// The k-mask of the lanes whose bits are not all zero (a mask's true lanes).
            #[inline(always)]
            fn k(self) -> $kmask {
                unsafe { $test($to_int(self.0), $to_int(self.0)) }
            }
            /// The all-ones lanes where `k` is set.
            #[inline(always)]
            fn widen(k: $kmask) -> Self {
                unsafe { $name($from_int($maskz_set1(k, -1))) }
            }
            #[inline(always)]
            fn cmp<const OP: i32>(self, r: Self) -> $kmask {
                unsafe { $cmp::<OP>(self.0, r.0) }
            }
        }

        impl Lanes for $name {
            type Scalar = $scalar;
            type Count = $count;
            shared_lane_methods!(
                $name, $scalar, $reg, $set1, $loadu, $storeu, $round, $to_int, $from_int, $slli,
                u32
            );
            #[inline(always)]
            fn lt(self, r: Self) -> Self {
                Self::widen(self.cmp::<_CMP_LT_OQ>(r))
            }
            #[inline(always)]
            fn le(self, r: Self) -> Self {
                Self::widen(self.cmp::<_CMP_LE_OQ>(r))
            }
            #[inline(always)]
            fn gt(self, r: Self) -> Self {
                Self::widen(self.cmp::<_CMP_GT_OQ>(r))
            }
            #[inline(always)]
            fn ge(self, r: Self) -> Self {
                Self::widen(self.cmp::<_CMP_GE_OQ>(r))
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                $name(unsafe { $blend(mask.k(), if_false.0, if_true.0) })
            }
            #[inline(always)]
            fn any(mask: Self) -> bool {
                mask.k() != 0
            }
            #[inline(always)]
            fn all(mask: Self) -> bool {
                // One bit per lane, every bit of the k-mask.
                mask.k() == <$kmask>::MAX
            }
            #[inline(always)]
            fn finite(self) -> Self {
                // x − x is +0 for a finite x and NaN for ±∞ and NaN.
                Self::widen((self - self).cmp::<_CMP_EQ_OQ>(Self::splat(0.0)))
            }
            #[inline(always)]
            fn min(self, r: Self) -> Self {
                // As in `avx2.rs`: a NaN `r` gives `self`.
                let nan = r.cmp::<_CMP_UNORD_Q>(r);
                $name(unsafe { $blend(nan, $min(self.0, r.0), self.0) })
            }
            #[inline(always)]
            fn max(self, r: Self) -> Self {
                let nan = r.cmp::<_CMP_UNORD_Q>(r);
                $name(unsafe { $blend(nan, $max(self.0, r.0), self.0) })
            }
        }
    };
}

avx512_lanes!(
    F32x16,
    f32,
    __m512,
    wide::i32x16,
    __mmask16,
    _mm512_set1_ps,
    _mm512_loadu_ps,
    _mm512_storeu_ps,
    _mm512_add_ps,
    _mm512_sub_ps,
    _mm512_mul_ps,
    _mm512_div_ps,
    _mm512_cmp_ps_mask,
    _mm512_mask_blend_ps,
    _mm512_min_ps,
    _mm512_max_ps,
    _mm512_roundscale_ps,
    _mm512_castps_si512,
    _mm512_castsi512_ps,
    _mm512_slli_epi32,
    _mm512_test_epi32_mask,
    _mm512_maskz_set1_epi32
);
avx512_lanes!(
    F64x8,
    f64,
    __m512d,
    wide::i64x8,
    __mmask8,
    _mm512_set1_pd,
    _mm512_loadu_pd,
    _mm512_storeu_pd,
    _mm512_add_pd,
    _mm512_sub_pd,
    _mm512_mul_pd,
    _mm512_div_pd,
    _mm512_cmp_pd_mask,
    _mm512_mask_blend_pd,
    _mm512_min_pd,
    _mm512_max_pd,
    _mm512_roundscale_pd,
    _mm512_castpd_si512,
    _mm512_castsi512_pd,
    _mm512_slli_epi64,
    _mm512_test_epi64_mask,
    _mm512_maskz_set1_epi64
);

/// One f32 batch (up to 32 instances: two vectors side by side).
///
/// # Safety
/// The processor must have AVX-512F.
#[target_feature(enable = "avx512f")]
pub unsafe fn integrate_f32(params: &[Params]) -> Vec<SummaryRecord> {
    run::<Pair<F32x16>>(params)
}

/// One f64 batch (up to 16 instances).
///
/// # Safety
/// The processor must have AVX-512F.
#[target_feature(enable = "avx512f")]
pub unsafe fn integrate_f64(params: &[Params]) -> Vec<SummaryRecord> {
    run::<Pair<F64x8>>(params)
}

/// One round of a continued f32 batch (`integrate::advance`).
///
/// # Safety
/// The processor must have AVX-512F.
#[target_feature(enable = "avx512f")]
pub unsafe fn advance_f32(b: &mut Batch<Pair<F32x16>>, until: u32, w: &[Windows], h: usize) {
    advance(b, until, w, h)
}

/// One round of a continued f64 batch.
///
/// # Safety
/// The processor must have AVX-512F.
#[target_feature(enable = "avx512f")]
pub unsafe fn advance_f64(b: &mut Batch<Pair<F64x8>>, until: u32, w: &[Windows], h: usize) {
    advance(b, until, w, h)
}
