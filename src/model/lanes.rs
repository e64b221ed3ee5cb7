//! Several engine instances in one SIMD vector, one per lane.
//!
//! The step of the contract is written once, over [`Lanes`]: f32 instances run eight to an
//! `f32x8`, f64 instances four to an `f64x4` (crate `wide`). Branches of the contract become
//! lane masks and selects. A single instance (the dense trace) runs in lane 0 of the same
//! vector type, so a traced run and the same instance in an ensemble give identical records.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Sub};

use wide::{f32x8, f64x4, i32x8, i64x4};

use super::real::Real;

/// A vector of instances' values of one quantity, with lane masks of the same type.
pub trait Lanes:
    Copy
    + Default
    + Send
    + Sync
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + 'static
{
    /// The precision of one lane.
    type Scalar: Real;
    /// Per-lane integer counters (step counts), wide enough for any run.
    type Count: Copy + Default + Send + Sync + std::fmt::Debug;
    /// Number of lanes.
    const WIDTH: usize;

    fn splat(x: Self::Scalar) -> Self;
    /// A literal or parameter rounded to the lane precision, in every lane.
    fn lit(x: f64) -> Self {
        Self::splat(Self::Scalar::lit(x))
    }
    /// Builds a vector from `WIDTH` lane values.
    fn from_lanes(values: &[Self::Scalar]) -> Self;
    fn lane(self, i: usize) -> Self::Scalar;

    // Comparisons give masks: all bits set in a lane where they hold.
    fn lt(self, rhs: Self) -> Self;
    fn le(self, rhs: Self) -> Self;
    fn gt(self, rhs: Self) -> Self;
    fn ge(self, rhs: Self) -> Self;
    /// `mask ? if_true : if_false`, lane by lane.
    fn select(mask: Self, if_true: Self, if_false: Self) -> Self;
    fn any(mask: Self) -> bool;
    fn all(mask: Self) -> bool;
    /// Mask of the lanes whose value is finite.
    fn finite(self) -> Self;
    /// The all-true mask where `flags[lane]`.
    fn mask_from(flags: &[bool]) -> Self;

    fn min(self, rhs: Self) -> Self;
    fn max(self, rhs: Self) -> Self;
    fn abs(self) -> Self;
    fn exp(self) -> Self;
    fn floor(self) -> Self;

    /// Adds 1 to the counter of every lane where `mask` holds.
    fn count(counter: &mut Self::Count, mask: Self);
    fn count_lane(counter: Self::Count, i: usize) -> u64;
}

macro_rules! impl_lanes {
    ($vec:ty, $scalar:ty, $count:ty, $width:expr) => {
        impl Lanes for $vec {
            type Scalar = $scalar;
            type Count = $count;
            const WIDTH: usize = $width;

            #[inline(always)]
            fn splat(x: $scalar) -> Self {
                <$vec>::splat(x)
            }
            fn from_lanes(values: &[$scalar]) -> Self {
                let mut a = [0.0; $width];
                a.copy_from_slice(values);
                <$vec>::new(a)
            }
            #[inline(always)]
            fn lane(self, i: usize) -> $scalar {
                self.to_array()[i]
            }
            #[inline(always)]
            fn lt(self, rhs: Self) -> Self {
                self.simd_lt(rhs)
            }
            #[inline(always)]
            fn le(self, rhs: Self) -> Self {
                self.simd_le(rhs)
            }
            #[inline(always)]
            fn gt(self, rhs: Self) -> Self {
                self.simd_gt(rhs)
            }
            #[inline(always)]
            fn ge(self, rhs: Self) -> Self {
                self.simd_ge(rhs)
            }
            #[inline(always)]
            fn select(mask: Self, if_true: Self, if_false: Self) -> Self {
                mask.select(if_true, if_false)
            }
            #[inline(always)]
            fn any(mask: Self) -> bool {
                mask.any()
            }
            #[inline(always)]
            fn all(mask: Self) -> bool {
                mask.all()
            }
            #[inline(always)]
            fn finite(self) -> Self {
                self.is_finite()
            }
            fn mask_from(flags: &[bool]) -> Self {
                let ones = <$vec>::splat(0.0).simd_eq(<$vec>::splat(0.0));
                let zeros = <$vec>::splat(0.0);
                let mut a = [0.0; $width];
                for (i, f) in flags.iter().enumerate() {
                    a[i] = if *f {
                        ones.to_array()[i]
                    } else {
                        zeros.to_array()[i]
                    };
                }
                <$vec>::new(a)
            }
            #[inline(always)]
            fn min(self, rhs: Self) -> Self {
                <$vec>::min(self, rhs)
            }
            #[inline(always)]
            fn max(self, rhs: Self) -> Self {
                <$vec>::max(self, rhs)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$vec>::abs(self)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                <$vec>::exp(self)
            }
            #[inline(always)]
            fn floor(self) -> Self {
                <$vec>::floor(self)
            }
            #[inline(always)]
            fn count(counter: &mut $count, mask: Self) {
                // A true lane is all ones, i.e. −1 as an integer.
                *counter -= bytemuck::cast::<$vec, $count>(mask);
            }
            fn count_lane(counter: $count, i: usize) -> u64 {
                counter.to_array()[i] as u64
            }
        }
    };
}

impl_lanes!(f32x8, f32, i32x8, 8);
impl_lanes!(f64x4, f64, i64x4, 4);

/// The vector type a precision runs in.
pub trait HasLanes: Real {
    type Vector: Lanes<Scalar = Self>;
}
impl HasLanes for f32 {
    type Vector = f32x8;
}
impl HasLanes for f64 {
    type Vector = f64x4;
}
