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
    /// The [`Precision`] this float is.
    const PRECISION: Precision;
    /// Rounds an `f64` literal or parameter to this precision.
    fn lit(x: f64) -> Self;
    /// Widens to `f64` for the host-side record.
    fn wide(self) -> f64;
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    const PRECISION: Precision = Precision::F64;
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
    const PRECISION: Precision = Precision::F32;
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Single precision: the GPU kernel's, and CPU-f32 to match it.
    F32,
    /// Double precision: the reference.
    F64,
}

impl Precision {
    /// "f32" or "f64".
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => f32::NAME,
            Precision::F64 => f64::NAME,
        }
    }
}
