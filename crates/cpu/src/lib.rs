//! The CPU reference backend: the contract's step in f64 (reference) or f32 (the shader's
//! precision), on the widest SIMD path the processor has (chosen at run time, `simd`), the
//! batches of instances spread over the cores by rayon.

pub mod ensemble;
pub mod integrate;
pub mod simd;
pub mod trace;

pub use ensemble::{run_ensemble, run_ensemble_interruptible, run_ensemble_on, simulate};
pub use simd::SimdPath;
pub use trace::simulate_traced;
