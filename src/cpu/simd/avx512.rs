//! 512-bit vectors through AVX-512F intrinsics: 16 f32 or 8 f64 lanes.
//!
//! As in `avx2.rs`, the methods are inlined into the `#[target_feature]` entries below and do
//! what the portable vectors do, bit for bit. The [`Lanes`] masks are vectors of all-ones
//! lanes; the comparisons' k-masks are widened into them, and `select` narrows them back.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use super::{run, Pair};
use crate::model::lanes::Lanes;
use crate::model::{Params, SummaryRecord};

macro_rules! avx512_lanes {
    (
        $name:ident, $scalar:ty, $reg:ty, $count:ty, $width:expr, $all:expr, $shift:expr,
        $kmask:ty, $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident,
        $mul:ident, $div:ident, $cmp:ident, $blend:ident, $min:ident, $max:ident,
        $round:ident, $to_int:ident, $from_int:ident, $slli:ident, $test:ident,
        $maskz_set1:ident
    ) => {
        #[derive(Clone, Copy, Debug)]
        #[repr(transparent)]
        pub struct $name($reg);

        impl Default for $name {
            #[inline(always)]
            fn default() -> Self {
                Self::splat(0.0)
            }
        }

        macro_rules! op {
            ($op:ident, $f:ident, $intr:ident) => {
                impl $op for $name {
                    type Output = Self;
                    #[inline(always)]
                    fn $f(self, r: Self) -> Self {
                        // SAFETY: only reached on a processor with AVX-512F (see `SimdPath`).
                        $name(unsafe { $intr(self.0, r.0) })
                    }
                }
            };
        }
        op!(Add, add, $add);
        op!(Sub, sub, $sub);
        op!(Mul, mul, $mul);
        op!(Div, div, $div);

        // SAFETY (every `unsafe` below): only reached on a processor with AVX-512F.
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
            const WIDTH: usize = $width;

            #[inline(always)]
            fn splat(x: $scalar) -> Self {
                $name(unsafe { $set1(x) })
            }
            fn from_lanes(values: &[$scalar]) -> Self {
                assert_eq!(values.len(), $width);
                $name(unsafe { $loadu(values.as_ptr()) })
            }
            #[inline(always)]
            fn lane(self, i: usize) -> $scalar {
                let mut a = [0.0; $width];
                unsafe { $storeu(a.as_mut_ptr(), self.0) };
                a[i]
            }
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
                mask.k() == $all
            }
            #[inline(always)]
            fn finite(self) -> Self {
                // x − x is +0 for a finite x and NaN for ±∞ and NaN.
                Self::widen((self - self).cmp::<_CMP_EQ_OQ>(Self::splat(0.0)))
            }
            fn mask_from(flags: &[bool]) -> Self {
                let lanes: Vec<$scalar> = flags
                    .iter()
                    .map(|&f| if f { <$scalar>::from_bits(!0) } else { 0.0 })
                    .collect();
                Self::from_lanes(&lanes)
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
            #[inline(always)]
            fn abs(self) -> Self {
                self & Self::splat(<$scalar>::from_bits(!0 >> 1))
            }
            #[inline(always)]
            fn floor(self) -> Self {
                $name(unsafe { $round::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0) })
            }
            #[inline(always)]
            fn pow2n(self) -> Self {
                let (magic, _) = <$scalar as crate::model::exp::ExpConstants>::POW2N;
                let biased = unsafe { $to_int((self + Self::splat(magic)).0) };
                $name(unsafe { $from_int($slli::<$shift>(biased)) })
            }
            #[inline(always)]
            fn count(counter: &mut $count, mask: Self) {
                // A true lane is all ones, i.e. −1 as an integer.
                // SAFETY: both are 64 bytes of plain lanes.
                *counter -= unsafe { std::mem::transmute::<$reg, $count>(mask.0) };
            }
            fn count_lane(counter: $count, i: usize) -> u64 {
                counter.to_array()[i] as u64
            }
        }
    };
}

avx512_lanes!(
    F32x16,
    f32,
    __m512,
    wide::i32x16,
    16,
    0xFFFF,
    23,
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
    8,
    0xFF,
    52,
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
