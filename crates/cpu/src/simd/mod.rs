//! Which SIMD path the CPU backend runs, chosen at run time: the widest the processor has
//! (AVX-512, then AVX2 with FMA, then the portable vectors: SSE2 on x86-64, NEON on aarch64),
//! or the one the program chooses ([`SimdPath::choose`]; the `fre` binary's `FRE_SIMD`). One
//! binary runs on any x86-64 or aarch64.
//!
//! Every path does the same IEEE operations lane by lane (see `model::lanes`), so every path
//! gives the same bits; only the lane count and the speed differ.

/// A hardware vector type and its arithmetic, as AVX2 and AVX-512 write them alike: the
/// newtype over the register, `Default` (zero) and `+ − × ÷` as single intrinsics. Every
/// `unsafe` in these macros and their users is sound for one reason: the types are only used
/// on a processor with the instructions, inside the path's `#[target_feature]` entry or after
/// `SimdPath::is_available` said so.
#[cfg(target_arch = "x86_64")]
macro_rules! hardware_vector {
    ($name:ident, $reg:ty, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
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
                        $name(unsafe { $intr(self.0, r.0) })
                    }
                }
            };
        }
        op!(Add, add, $add);
        op!(Sub, sub, $sub);
        op!(Mul, mul, $mul);
        op!(Div, div, $div);
    };
}

/// The [`Lanes`] methods AVX2 and AVX-512 write alike (inside their `impl Lanes`): loads,
/// stores, splats, masks built from flags, `abs` and `floor`, `pow2n` through the integer
/// shift, and the counters (a true lane is all ones, i.e. −1 as an integer). The lane count is
/// the register's size over the lane's.
#[cfg(target_arch = "x86_64")]
macro_rules! shared_lane_methods {
    (
        $name:ident, $scalar:ty, $reg:ty, $set1:ident, $loadu:ident, $storeu:ident,
        $round:ident, $to_int:ident, $from_int:ident, $slli:ident, $shift_ty:ty
    ) => {
        const WIDTH: usize = std::mem::size_of::<$reg>() / std::mem::size_of::<$scalar>();

        #[inline(always)]
        fn splat(x: $scalar) -> Self {
            $name(unsafe { $set1(x) })
        }
        fn from_lanes(values: &[$scalar]) -> Self {
            assert_eq!(values.len(), <$name as Lanes>::WIDTH);
            $name(unsafe { $loadu(values.as_ptr()) })
        }
        #[inline(always)]
        fn lane(self, i: usize) -> $scalar {
            let mut a = [0.0; <$name as Lanes>::WIDTH];
            unsafe { $storeu(a.as_mut_ptr(), self.0) };
            a[i]
        }
        fn mask_from(flags: &[bool]) -> Self {
            let lanes: Vec<$scalar> = flags
                .iter()
                .map(|&f| if f { <$scalar>::from_bits(!0) } else { 0.0 })
                .collect();
            Self::from_lanes(&lanes)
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
            use fre_model::exp_constants::ExpConstants;
            let magic = Self::splat(<$scalar as ExpConstants>::POW2N_MAGIC);
            let biased = unsafe { $to_int((self + magic).0) };
            const SHIFT: $shift_ty = <$scalar as ExpConstants>::MANTISSA_BITS as $shift_ty;
            $name(unsafe { $from_int($slli::<SHIFT>(biased)) })
        }
        #[inline(always)]
        fn count(counter: &mut Self::Count, mask: Self) {
            // Both are plain lanes of the same size.
            *counter -= unsafe { std::mem::transmute::<$reg, Self::Count>(mask.0) };
        }
        #[inline(always)]
        fn add_counts(counter: &mut Self::Count, more: Self::Count) {
            *counter += more;
        }
        fn count_lane(counter: Self::Count, i: usize) -> u64 {
            counter.to_array()[i] as u64
        }
        fn counts_from(values: &[u64]) -> Self::Count {
            let mut a = <Self::Count>::default().to_array();
            for (x, &v) in a.iter_mut().zip(values) {
                *x = v as _;
            }
            <Self::Count>::new(a)
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use crate::integrate::{advance, continue_all, integrate};
use fre_model::lanes::{Lanes, Pair};
use fre_model::{Params, Precision, SummaryRecord};

/// [`SimdPath::choose`]'s choice: an index into [`SimdPath::ALL`], or [`WIDEST`].
static CHOSEN: AtomicUsize = AtomicUsize::new(WIDEST);
/// No path chosen: the widest present.
const WIDEST: usize = usize::MAX;

/// A vector instruction set the CPU backend can run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdPath {
    /// 512-bit vectors (AVX-512F): 16 f32 or 8 f64 lanes per vector.
    Avx512,
    /// 256-bit vectors (AVX2 and FMA, x86-64-v3): 8 f32 or 4 f64 lanes.
    Avx2,
    /// The vectors of crate `wide` as compiled for the target's baseline: SSE2 on x86-64,
    /// NEON on aarch64 (8 f32 or 4 f64 lanes, in 128-bit halves).
    Portable,
}

/// A bad SIMD path name, from `origin` (`FRE_SIMD` or a flag).
#[derive(Debug, thiserror::Error)]
pub enum SimdError {
    #[error("{origin}={value}: not a SIMD path (expected auto, {names})", names = names(&SimdPath::ALL))]
    Unknown { origin: String, value: String },
    #[error("{origin}={value}: this processor lacks {value} (available: {names})", names = names(&SimdPath::available()))]
    Unavailable { origin: String, value: String },
}

fn names(paths: &[SimdPath]) -> String {
    paths
        .iter()
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}

impl SimdPath {
    /// Widest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Avx512, SimdPath::Avx2, SimdPath::Portable];

    /// The name `fre bench`, `summary.json` and `FRE_SIMD` use.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Avx512 => "avx512",
            SimdPath::Avx2 => "avx2",
            SimdPath::Portable if cfg!(target_arch = "x86_64") => "sse2",
            SimdPath::Portable if cfg!(target_arch = "aarch64") => "neon",
            SimdPath::Portable => "portable",
        }
    }

    /// Whether this processor can run the path.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            SimdPath::Avx512 | SimdPath::Avx2 => false,
            SimdPath::Portable => true,
        }
    }

    /// The paths this processor can run, widest first.
    pub fn available() -> Vec<SimdPath> {
        SimdPath::ALL
            .into_iter()
            .filter(|p| p.is_available())
            .collect()
    }

    /// The widest path present.
    pub fn widest() -> SimdPath {
        SimdPath::available()[0]
    }

    /// The path named `value` (given as `origin`, for the error), if this processor has it.
    pub fn parse(value: &str, origin: &str) -> Result<SimdPath, SimdError> {
        let (origin, value) = (origin.to_string(), value.to_string());
        match SimdPath::ALL.into_iter().find(|p| p.name() == value) {
            None => Err(SimdError::Unknown { origin, value }),
            Some(path) if !path.is_available() => Err(SimdError::Unavailable { origin, value }),
            Some(path) => Ok(path),
        }
    }

    /// Makes `path` the one this process runs from now on; `None`: the widest present. A
    /// program calls it before its first run (the `fre` binary, from its `FRE_SIMD` setting);
    /// a library caller that never does runs the widest.
    pub fn choose(path: Option<SimdPath>) {
        let index = path.map_or(WIDEST, |p| {
            SimdPath::ALL.iter().position(|&q| q == p).unwrap_or(WIDEST)
        });
        CHOSEN.store(index, Ordering::Relaxed);
    }

    /// The path this process runs: the one [`SimdPath::choose`] chose, else the widest.
    pub fn current() -> SimdPath {
        match SimdPath::ALL.get(CHOSEN.load(Ordering::Relaxed)) {
            Some(&path) => path,
            None => {
                static WIDEST_PATH: OnceLock<SimdPath> = OnceLock::new();
                *WIDEST_PATH.get_or_init(SimdPath::widest)
            }
        }
    }

    /// Instances per batch: the lanes of the path's vector type, two vectors side by side
    /// ([`Pair`]). Only the speed depends on it: a batch of fewer instances gives the same
    /// records.
    pub fn lanes(self, precision: Precision) -> usize {
        match (self, precision) {
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx512, Precision::F32) => <Pair<avx512::F32x16> as Lanes>::WIDTH,
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx512, Precision::F64) => <Pair<avx512::F64x8> as Lanes>::WIDTH,
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx2, Precision::F32) => <Pair<avx2::F32x8> as Lanes>::WIDTH,
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx2, Precision::F64) => <Pair<avx2::F64x4> as Lanes>::WIDTH,
            (_, Precision::F32) => <Pair<wide::f32x8> as Lanes>::WIDTH,
            (_, Precision::F64) => <Pair<wide::f64x4> as Lanes>::WIDTH,
        }
    }

    /// Integrates one batch of at most [`lanes`](Self::lanes) instances of one shape.
    ///
    /// # Panics
    /// When the path is not available (the caller chose it from [`available`](Self::available)).
    pub fn run_batch(self, precision: Precision, params: &[Params]) -> Vec<SummaryRecord> {
        assert!(self.is_available(), "{} is not available", self.name());
        match (self, precision) {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the processor has AVX-512F (checked above).
            (SimdPath::Avx512, Precision::F32) => unsafe { avx512::integrate_f32(params) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            (SimdPath::Avx512, Precision::F64) => unsafe { avx512::integrate_f64(params) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the processor has AVX2 and FMA (checked above).
            (SimdPath::Avx2, Precision::F32) => unsafe { avx2::integrate_f32(params) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            (SimdPath::Avx2, Precision::F64) => unsafe { avx2::integrate_f64(params) },
            (_, Precision::F32) => run::<Pair<wide::f32x8>>(params),
            (_, Precision::F64) => run::<Pair<wide::f64x4>>(params),
        }
    }
}

impl SimdPath {
    /// Runs `params` through a schedule of horizons, each until `stop` stops it, the instances
    /// left moved into full vectors at each horizon (`integrate::continue_all`), each round's
    /// vectors stepped by this path's copy of `integrate::advance`.
    ///
    /// # Panics
    /// When the path is not available.
    pub fn run_continued(
        self,
        precision: Precision,
        params: &[Params],
        horizons: &[f64],
        stop: &(dyn Fn(usize, usize, &SummaryRecord) -> bool + Sync),
        interrupt: &Option<fre_model::interrupt::Flag>,
    ) -> Option<Vec<(SummaryRecord, usize)>> {
        assert!(self.is_available(), "{} is not available", self.name());
        match (self, precision) {
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx512, Precision::F32) => continue_all::<Pair<avx512::F32x16>>(
                params,
                horizons,
                stop,
                // SAFETY: the processor has AVX-512F (checked above).
                |b, until, w, h| unsafe { avx512::advance_f32(b, until, w, h) },
                interrupt,
            ),
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx512, Precision::F64) => continue_all::<Pair<avx512::F64x8>>(
                params,
                horizons,
                stop,
                // SAFETY: as above.
                |b, until, w, h| unsafe { avx512::advance_f64(b, until, w, h) },
                interrupt,
            ),
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx2, Precision::F32) => continue_all::<Pair<avx2::F32x8>>(
                params,
                horizons,
                stop,
                // SAFETY: the processor has AVX2 and FMA (checked above).
                |b, until, w, h| unsafe { avx2::advance_f32(b, until, w, h) },
                interrupt,
            ),
            #[cfg(target_arch = "x86_64")]
            (SimdPath::Avx2, Precision::F64) => continue_all::<Pair<avx2::F64x4>>(
                params,
                horizons,
                stop,
                // SAFETY: as above.
                |b, until, w, h| unsafe { avx2::advance_f64(b, until, w, h) },
                interrupt,
            ),
            (_, Precision::F32) => {
                continue_all::<Pair<wide::f32x8>>(params, horizons, stop, advance, interrupt)
            }
            (_, Precision::F64) => {
                continue_all::<Pair<wide::f64x4>>(params, horizons, stop, advance, interrupt)
            }
        }
    }
}

/// One batch, no observer: the loop every path compiles (inlined into each path's
/// `#[target_feature]` entry, so that it is compiled for that path's instructions).
#[inline(always)]
fn run<V: Lanes>(params: &[Params]) -> Vec<SummaryRecord> {
    integrate::<V>(params, 0, |_| {})
}

#[cfg(test)]
mod tests {
    use super::*;
    use fre_model::Real;

    /// Values where implementations of an operation tend to part: NaN, ±∞, ±0, subnormals,
    /// halves (floor, rounding) and the ends of `pow2n`'s range.
    const SPECIALS: [f64; 16] = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        1e-310,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        3.7,
        -126.0,
        127.0,
        0.499_999_97,
        2.5,
        -2.5,
        1e30,
        -7.0,
    ];

    /// Every operation of `V` against the portable vectors `P` of the same width, bit for bit,
    /// on every pair of [`SPECIALS`] rotations.
    fn same_as_portable<V: Lanes, P: Lanes<Scalar = V::Scalar>>() {
        assert_eq!(V::WIDTH, P::WIDTH);
        let w = V::WIDTH;
        let values = |shift: usize| -> Vec<V::Scalar> {
            (0..w)
                .map(|i| V::Scalar::lit(SPECIALS[(i + shift) % SPECIALS.len()]))
                .collect()
        };
        let same = |u: V, v: P, what: &str| {
            for i in 0..w {
                let (a, b) = (u.lane(i).wide(), v.lane(i).wide());
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{what}, lane {i}: {a:e} against the portable {b:e}"
                );
            }
        };
        for s in 0..SPECIALS.len() {
            for t in 0..SPECIALS.len() {
                let (a, b) = (values(s), values(t));
                let (x, y) = (V::from_lanes(&a), V::from_lanes(&b));
                let (p, q) = (P::from_lanes(&a), P::from_lanes(&b));
                same(x + y, p + q, "add");
                same(x - y, p - q, "sub");
                same(x * y, p * q, "mul");
                same(x / y, p / q, "div");
                same(x.lt(y), p.lt(q), "lt");
                same(x.le(y), p.le(q), "le");
                same(x.gt(y), p.gt(q), "gt");
                same(x.ge(y), p.ge(q), "ge");
                same(x.min(y), p.min(q), "min");
                same(x.max(y), p.max(q), "max");
                same(x.abs(), p.abs(), "abs");
                same(x.floor(), p.floor(), "floor");
                same(x.finite(), p.finite(), "finite");
                same(x.lt(y) & x.finite(), p.lt(q) & p.finite(), "and");
                same(x.lt(y) | y.finite(), p.lt(q) | q.finite(), "or");
                same(V::select(x.lt(y), x, y), P::select(p.lt(q), p, q), "select");
                assert_eq!(V::any(x.lt(y)), P::any(p.lt(q)), "any");
                assert_eq!(V::all(x.le(y)), P::all(p.le(q)), "all");
                assert_eq!(
                    V::all(x.finite() | y.finite()),
                    P::all(p.finite() | q.finite())
                );
                let mut counts = (V::Count::default(), P::Count::default());
                V::count(&mut counts.0, x.lt(y));
                P::count(&mut counts.1, p.lt(q));
                for i in 0..w {
                    assert_eq!(V::count_lane(counts.0, i), P::count_lane(counts.1, i));
                }
            }
        }
        let (lo, hi) = <V::Scalar as fre_model::exp_constants::ExpConstants>::R_RANGE;
        let n: Vec<V::Scalar> = (0..w)
            .map(|i| V::Scalar::lit((lo + (hi - lo) * i as f64 / (w - 1) as f64).floor()))
            .collect();
        same(
            V::from_lanes(&n).pow2n(),
            P::from_lanes(&n).pow2n(),
            "pow2n",
        );
        let phi: Vec<V::Scalar> = (0..w)
            .map(|i| V::Scalar::lit(i as f64 / w as f64))
            .collect();
        same(
            fre_model::exp::exp(V::from_lanes(&phi) * V::lit(-2.0)),
            fre_model::exp::exp(P::from_lanes(&phi) * P::lit(-2.0)),
            "exp",
        );
    }

    #[test]
    fn the_avx2_vectors_do_what_the_portable_ones_do_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if SimdPath::Avx2.is_available() {
            same_as_portable::<avx2::F32x8, wide::f32x8>();
            same_as_portable::<avx2::F64x4, wide::f64x4>();
            return;
        }
        eprintln!("skipped: this processor lacks AVX2 and FMA");
    }

    #[test]
    fn the_avx512_vectors_do_what_the_portable_ones_do_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if SimdPath::Avx512.is_available() {
            same_as_portable::<avx512::F32x16, Pair<wide::f32x8>>();
            same_as_portable::<avx512::F64x8, Pair<wide::f64x4>>();
            return;
        }
        eprintln!("skipped: this processor lacks AVX-512F");
    }

    #[test]
    fn a_path_is_named_and_refused_with_a_reason() {
        let unknown = SimdPath::parse("avx9", "FRE_SIMD");
        assert!(matches!(unknown, Err(SimdError::Unknown { .. })));
        let msg = unknown.unwrap_err().to_string();
        assert!(msg.contains("FRE_SIMD=avx9: not a SIMD path"), "{msg}");
        assert!(msg.contains(SimdPath::Portable.name()), "{msg}");
        for path in SimdPath::ALL {
            match SimdPath::parse(path.name(), "--simd") {
                Ok(p) => assert!(p == path && p.is_available()),
                Err(e) => {
                    assert!(!path.is_available());
                    assert!(e.to_string().contains("lacks"), "{e}");
                }
            }
        }
        assert_eq!(
            SimdPath::parse(SimdPath::Portable.name(), "--simd").unwrap(),
            SimdPath::Portable
        );
    }
}
