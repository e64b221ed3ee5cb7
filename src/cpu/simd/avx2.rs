//! 256-bit vectors through AVX2 intrinsics: 8 f32 or 4 f64 lanes, masks as all-ones lanes.
//!
//! The methods are `#[inline(always)]` without a target feature of their own: they are inlined
//! into [`integrate_f32`] and [`integrate_f64`], which enable AVX2 and FMA, so the intrinsics
//! compile to single instructions there. Each method does what the portable vectors of `wide`
//! do, lane by lane and bit for bit (NaN-ignoring min and max included); FMA is enabled for
//! the path's name (x86-64-v3) but never used, so that the bits match every other path.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use super::{run, Pair};
use crate::model::lanes::Lanes;
use crate::model::{Params, SummaryRecord};

macro_rules! avx2_lanes {
    (
        $name:ident, $scalar:ty, $reg:ty, $count:ty, $width:expr, $all:expr, $shift:expr,
        $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident, $mul:ident,
        $div:ident, $and:ident, $or:ident, $cmp:ident, $blendv:ident, $movemask:ident,
        $min:ident, $max:ident, $round:ident, $to_int:ident, $from_int:ident, $slli:ident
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
                        // SAFETY: only reached on a processor with AVX2 (see `SimdPath`).
                        $name(unsafe { $intr(self.0, r.0) })
                    }
                }
            };
        }
        op!(Add, add, $add);
        op!(Sub, sub, $sub);
        op!(Mul, mul, $mul);
        op!(Div, div, $div);
        op!(BitAnd, bitand, $and);
        op!(BitOr, bitor, $or);

        impl $name {
            #[inline(always)]
            fn cmp<const OP: i32>(self, r: Self) -> Self {
                // SAFETY: as above.
                $name(unsafe { $cmp::<OP>(self.0, r.0) })
            }
            #[inline(always)]
            fn is_nan(self) -> Self {
                self.cmp::<_CMP_UNORD_Q>(self)
            }
        }

        // SAFETY (every `unsafe` below): only reached on a processor with AVX2.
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
                self.cmp::<_CMP_LT_OQ>(r)
            }
            #[inline(always)]
            fn le(self, r: Self) -> Self {
                self.cmp::<_CMP_LE_OQ>(r)
            }
            #[inline(always)]
            fn gt(self, r: Self) -> Self {
                self.cmp::<_CMP_GT_OQ>(r)
            }
            #[inline(always)]
            fn ge(self, r: Self) -> Self {
                self.cmp::<_CMP_GE_OQ>(r)
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                $name(unsafe { $blendv(if_false.0, if_true.0, mask.0) })
            }
            #[inline(always)]
            fn any(mask: Self) -> bool {
                unsafe { $movemask(mask.0) != 0 }
            }
            #[inline(always)]
            fn all(mask: Self) -> bool {
                unsafe { $movemask(mask.0) == $all }
            }
            #[inline(always)]
            fn finite(self) -> Self {
                // x − x is +0 for a finite x and NaN for ±∞ and NaN.
                (self - self).cmp::<_CMP_EQ_OQ>(Self::splat(0.0))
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
                // The instruction returns its second operand when either is NaN: a NaN `r`
                // gives `self`, as in `wide` and `f32::min`.
                Self::select(r.is_nan(), self, $name(unsafe { $min(self.0, r.0) }))
            }
            #[inline(always)]
            fn max(self, r: Self) -> Self {
                Self::select(r.is_nan(), self, $name(unsafe { $max(self.0, r.0) }))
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
                // SAFETY: both are 32 bytes of plain lanes.
                *counter -= unsafe { std::mem::transmute::<$reg, $count>(mask.0) };
            }
            fn count_lane(counter: $count, i: usize) -> u64 {
                counter.to_array()[i] as u64
            }
        }
    };
}

avx2_lanes!(
    F32x8,
    f32,
    __m256,
    wide::i32x8,
    8,
    0xFF,
    23,
    _mm256_set1_ps,
    _mm256_loadu_ps,
    _mm256_storeu_ps,
    _mm256_add_ps,
    _mm256_sub_ps,
    _mm256_mul_ps,
    _mm256_div_ps,
    _mm256_and_ps,
    _mm256_or_ps,
    _mm256_cmp_ps,
    _mm256_blendv_ps,
    _mm256_movemask_ps,
    _mm256_min_ps,
    _mm256_max_ps,
    _mm256_round_ps,
    _mm256_castps_si256,
    _mm256_castsi256_ps,
    _mm256_slli_epi32
);
avx2_lanes!(
    F64x4,
    f64,
    __m256d,
    wide::i64x4,
    4,
    0xF,
    52,
    _mm256_set1_pd,
    _mm256_loadu_pd,
    _mm256_storeu_pd,
    _mm256_add_pd,
    _mm256_sub_pd,
    _mm256_mul_pd,
    _mm256_div_pd,
    _mm256_and_pd,
    _mm256_or_pd,
    _mm256_cmp_pd,
    _mm256_blendv_pd,
    _mm256_movemask_pd,
    _mm256_min_pd,
    _mm256_max_pd,
    _mm256_round_pd,
    _mm256_castpd_si256,
    _mm256_castsi256_pd,
    _mm256_slli_epi64
);

/// One f32 batch (up to 16 instances: two vectors side by side).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn integrate_f32(params: &[Params]) -> Vec<SummaryRecord> {
    run::<Pair<F32x8>>(params)
}

/// One f64 batch (up to 8 instances).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn integrate_f64(params: &[Params]) -> Vec<SummaryRecord> {
    run::<Pair<F64x4>>(params)
}
