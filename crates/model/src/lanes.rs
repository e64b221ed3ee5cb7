//! Several engine instances in one SIMD vector, one per lane.
//!
//! The step of the contract is written once, over [`Lanes`]. Branches of the contract become
//! lane masks and selects. This file holds the trait, the portable vectors of crate `wide`
//! (`f32x8`, `f64x4`: SSE2 on any x86-64, NEON on aarch64, chosen when fre is compiled) and
//! [`Pair`], two vectors stepped side by side. The vectors that need a processor feature
//! (AVX2, AVX-512) live in `cpu::simd`, which picks one at run time.
//!
//! Every implementation does the same IEEE operations lane by lane, with no fused
//! multiply-add (the one transcendental, e^x, is [`super::exp::exp`], built from these
//! operations): every path gives the same bits, so a traced run (portable vectors, lane 0) and
//! the same instance in an ensemble on any path give identical records.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

use wide::{f32x8, f64x4, i32x8, i64x4, u32x8, u64x4};

use super::exp_constants::ExpConstants;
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
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + 'static
{
    /// The precision of one lane.
    type Scalar: Real + ExpConstants;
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
    fn floor(self) -> Self;
    /// 2^n for lanes holding whole numbers n in the normal exponent range (−126..=127 in f32,
    /// −1022..=1023 in f64): the exponent field written directly.
    fn pow2n(self) -> Self;

    /// Adds 1 to the counter of every lane where `mask` holds.
    fn count(counter: &mut Self::Count, mask: Self);
    /// Adds the counts of `more` to `counter`, lane by lane.
    fn add_counts(counter: &mut Self::Count, more: Self::Count);
    fn count_lane(counter: Self::Count, i: usize) -> u64;
    /// A counter of `WIDTH` lane counts (moving instances between vectors; not a hot path).
    fn counts_from(values: &[u64]) -> Self::Count;
}

/// The vector whose lane `j` is lane `lanes[j]` of `xs[j]`: instances moved between vectors
/// (at most 32 lanes, two AVX-512 vectors of f32; not a hot path).
pub fn gather_lanes<V: Lanes>(xs: &[&V], lanes: &[usize]) -> V {
    let mut values = [V::Scalar::lit(0.0); 32];
    for ((v, x), &l) in values.iter_mut().zip(xs).zip(lanes) {
        *v = x.lane(l);
    }
    V::from_lanes(&values[..xs.len()])
}

macro_rules! impl_lanes {
    ($vec:ty, $scalar:ty, $count:ty, $bits:ty, $width:expr) => {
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
            fn floor(self) -> Self {
                <$vec>::floor(self)
            }
            #[inline(always)]
            fn pow2n(self) -> Self {
                let magic = <$vec>::splat(<$scalar as ExpConstants>::POW2N_MAGIC);
                let biased: $bits = bytemuck::cast(self + magic);
                bytemuck::cast(biased << <$scalar as ExpConstants>::MANTISSA_BITS)
            }
            #[inline(always)]
            fn count(counter: &mut $count, mask: Self) {
                // A true lane is all ones, i.e. −1 as an integer.
                *counter -= bytemuck::cast::<$vec, $count>(mask);
            }
            #[inline(always)]
            fn add_counts(counter: &mut $count, more: $count) {
                *counter += more;
            }
            fn count_lane(counter: $count, i: usize) -> u64 {
                counter.to_array()[i] as u64
            }
            fn counts_from(values: &[u64]) -> $count {
                let mut a = <$count>::default().to_array();
                for (x, &v) in a.iter_mut().zip(values) {
                    *x = v as _;
                }
                <$count>::new(a)
            }
        }
    };
}

impl_lanes!(f32x8, f32, i32x8, u32x8, 8);
impl_lanes!(f64x4, f64, i64x4, u64x4, 4);

/// The portable vector type a precision runs in (the dense trace's, and the ensemble's where
/// no wider path is chosen).
pub trait HasLanes: Real {
    type Vector: Lanes<Scalar = Self>;
}
impl HasLanes for f32 {
    type Vector = f32x8;
}
impl HasLanes for f64 {
    type Vector = f64x4;
}

/// Two vectors of instances stepped side by side, the lanes of the first then the second.
/// One step is a chain of dependent operations (the speed feeds the next step's angle); two
/// independent chains in flight let the processor overlap them (docs/performance.md has the
/// measured gain). Lanes stay independent, so the bits do not change.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pair<V>(pub V, pub V);

macro_rules! pair_op {
    ($op:ident, $f:ident) => {
        impl<V: $op<Output = V>> $op for Pair<V> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, r: Self) -> Self {
                Pair(self.0.$f(r.0), self.1.$f(r.1))
            }
        }
    };
}
pair_op!(Add, add);
pair_op!(Sub, sub);
pair_op!(Mul, mul);
pair_op!(Div, div);
pair_op!(BitAnd, bitand);
pair_op!(BitOr, bitor);

/// A method of [`Lanes`] applied to both halves.
macro_rules! both {
    ($($f:ident),*) => {$(
        #[inline(always)]
        fn $f(self) -> Self {
            Pair(self.0.$f(), self.1.$f())
        }
    )*};
    (binary $($f:ident),*) => {$(
        #[inline(always)]
        fn $f(self, r: Self) -> Self {
            Pair(self.0.$f(r.0), self.1.$f(r.1))
        }
    )*};
}

impl<V: Lanes> Lanes for Pair<V> {
    type Scalar = V::Scalar;
    type Count = (V::Count, V::Count);
    const WIDTH: usize = 2 * V::WIDTH;

    #[inline(always)]
    fn splat(x: Self::Scalar) -> Self {
        Pair(V::splat(x), V::splat(x))
    }
    fn from_lanes(values: &[Self::Scalar]) -> Self {
        let (a, b) = values.split_at(V::WIDTH);
        Pair(V::from_lanes(a), V::from_lanes(b))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> Self::Scalar {
        if i < V::WIDTH {
            self.0.lane(i)
        } else {
            self.1.lane(i - V::WIDTH)
        }
    }
    both!(binary lt, le, gt, ge, min, max);
    both!(finite, abs, floor, pow2n);
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        Pair(V::select(m.0, a.0, b.0), V::select(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn any(m: Self) -> bool {
        V::any(m.0 | m.1)
    }
    #[inline(always)]
    fn all(m: Self) -> bool {
        V::all(m.0 & m.1)
    }
    fn mask_from(flags: &[bool]) -> Self {
        let (a, b) = flags.split_at(V::WIDTH);
        Pair(V::mask_from(a), V::mask_from(b))
    }
    #[inline(always)]
    fn count(c: &mut Self::Count, m: Self) {
        V::count(&mut c.0, m.0);
        V::count(&mut c.1, m.1);
    }
    #[inline(always)]
    fn add_counts(c: &mut Self::Count, more: Self::Count) {
        V::add_counts(&mut c.0, more.0);
        V::add_counts(&mut c.1, more.1);
    }
    fn count_lane(c: Self::Count, i: usize) -> u64 {
        if i < V::WIDTH {
            V::count_lane(c.0, i)
        } else {
            V::count_lane(c.1, i - V::WIDTH)
        }
    }
    fn counts_from(values: &[u64]) -> Self::Count {
        let (a, b) = values.split_at(V::WIDTH);
        (V::counts_from(a), V::counts_from(b))
    }
}
