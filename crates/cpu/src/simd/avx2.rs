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
use crate::integrate::{advance, Batch};
use fre_model::coefficients::Windows;
use fre_model::lanes::Lanes;
use fre_model::{Params, SummaryRecord};

macro_rules! avx2_lanes {
    (
        $name:ident, $scalar:ty, $reg:ty, $count:ty,
        $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident, $mul:ident,
        $div:ident, $and:ident, $or:ident, $cmp:ident, $blendv:ident, $movemask:ident,
        $min:ident, $max:ident, $round:ident, $to_int:ident, $from_int:ident, $slli:ident,
        $cmpgt_int:ident
    ) => {
        // SAFETY (every `unsafe` here): only reached on a processor with AVX2 (`SimdPath`).
        hardware_vector!($name, $reg, $add, $sub, $mul, $div);
        impl BitAnd for $name {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, r: Self) -> Self {
                $name(unsafe { $and(self.0, r.0) })
            }
        }
        impl BitOr for $name {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, r: Self) -> Self {
                $name(unsafe { $or(self.0, r.0) })
            }
        }

        impl $name {
            #[inline(always)]
            fn cmp<const OP: i32>(self, r: Self) -> Self {
                $name(unsafe { $cmp::<OP>(self.0, r.0) })
            }
            #[inline(always)]
            fn is_nan(self) -> Self {
                // |x|'s bits above +∞'s, as integers: the same mask as an unordered compare,
                // but LLVM folds it where x is a constant (`max(zero)` then needs no mask),
                // which it does not do for the compare intrinsic.
                let inf = <$name as Lanes>::splat(<$scalar>::INFINITY);
                $name(unsafe { $from_int($cmpgt_int($to_int(self.abs().0), $to_int(inf.0))) })
            }
        }

        impl Lanes for $name {
            type Scalar = $scalar;
            type Count = $count;
            shared_lane_methods!(
                $name, $scalar, $reg, $set1, $loadu, $storeu, $round, $to_int, $from_int, $slli,
                i32
            );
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
                // One bit per lane.
                unsafe { $movemask(mask.0) == (1 << <$name as Lanes>::WIDTH) - 1 }
            }
            #[inline(always)]
            fn finite(self) -> Self {
                // x − x is +0 for a finite x and NaN for ±∞ and NaN.
                (self - self).cmp::<_CMP_EQ_OQ>(Self::splat(0.0))
            }
            #[inline(always)]
            fn min(self, r: Self) -> Self {
                // The instruction returns its second operand when either is NaN, so a NaN `r`
                // is replaced by `self` first: a NaN `r` gives `self`, as in `wide` and
                // `f32::min`. The select is of the operand, not of the result, for speed: a
                // running extreme `acc = acc.min(x)` written as `select(nan, acc, min)` is
                // compiled to a masked store (vmaskmovps), slow on AMD processors, and the
                // next step's load of `acc` waits for it.
                $name(unsafe { $min(self.0, Self::select(r.is_nan(), self, r).0) })
            }
            #[inline(always)]
            fn max(self, r: Self) -> Self {
                $name(unsafe { $max(self.0, Self::select(r.is_nan(), self, r).0) })
            }
        }
    };
}

avx2_lanes!(
    F32x8,
    f32,
    __m256,
    wide::i32x8,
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
    _mm256_slli_epi32,
    _mm256_cmpgt_epi32
);
avx2_lanes!(
    F64x4,
    f64,
    __m256d,
    wide::i64x4,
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
    _mm256_slli_epi64,
    _mm256_cmpgt_epi64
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

/// One round of a continued f32 batch (`integrate::advance`).
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn advance_f32(b: &mut Batch<Pair<F32x8>>, until: u32, w: &[Windows], h: usize) {
    advance(b, until, w, h)
}

/// One round of a continued f64 batch.
///
/// # Safety
/// The processor must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn advance_f64(b: &mut Batch<Pair<F64x4>>, until: u32, w: &[Windows], h: usize) {
    advance(b, until, w, h)
}
