//! The floating-point precision the model is integrated in.
//!
//! The step of the contract is written once, generic over [`Real`], and instantiated for `f64`
//! (the reference) and `f32` (the precision of the WGSL kernel). Parameters always arrive as
//! `f64` and are rounded once with [`Real::lit`], exactly as the GPU host rounds them when it
//! uploads them, so the CPU-f32 path sees the same constants as the shader.

use num_traits::Float;
use std::fmt::Debug;

/// A float the engine can be integrated in.
pub trait Real: Float + Debug + Default + Send + Sync + 'static {
    /// Human name, for tables and file names ("f32" / "f64").
    const NAME: &'static str;
    /// Rounds an `f64` literal or parameter to this precision.
    fn lit(x: f64) -> Self;
    /// Widens to `f64` for the host-side record.
    fn wide(self) -> f64;
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self as f64
    }
}

/// Which precision a run uses; chosen on the command line with `--precision`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => f32::NAME,
            Precision::F64 => f64::NAME,
        }
    }
}

/// A compensated (Neumaier) running sum.
///
/// Energies and window statistics add 10^4..10^6 small increments to a large total; in f32 a
/// plain sum loses about log2(steps) bits. The compensation keeps the f32 totals within a few
/// ulps of the exact sum, so the f32 energy balance closes at 1e-6 rather than 1e-4.
#[derive(Clone, Copy, Debug, Default)]
pub struct CompensatedSum<R> {
    sum: R,
    carry: R,
}

impl<R: Real> CompensatedSum<R> {
    #[inline(always)]
    pub fn add(&mut self, x: R) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.carry = self.carry + ((self.sum - t) + x);
        } else {
            self.carry = self.carry + ((x - t) + self.sum);
        }
        self.sum = t;
    }

    #[inline(always)]
    pub fn value(&self) -> R {
        self.sum + self.carry
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_beats_naive_in_f32() {
        // 10^6 increments of 0.1: the naive f32 sum drifts by ~1 %, the compensated one stays
        // within 1e-6 relative.
        let mut naive = 0.0f32;
        let mut comp = CompensatedSum::<f32>::default();
        for _ in 0..1_000_000 {
            naive += 0.1;
            comp.add(0.1);
        }
        let exact = 0.1f32 as f64 * 1e6;
        assert!(((naive as f64 - exact) / exact).abs() > 1e-3);
        assert!(((comp.value() as f64 - exact) / exact).abs() < 1e-6);
    }
}
