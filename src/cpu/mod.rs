//! The CPU reference backend: the contract's step in f64 (reference) or f32 (the shader's
//! precision), 4 (f64) or 8 (f32) instances per SIMD vector, the vectors spread over the cores
//! by rayon.

pub mod ensemble;
pub mod integrate;
pub mod trace;

pub use ensemble::{run_ensemble, run_ensemble_in, simulate};
pub use trace::{simulate_traced, Trace, TraceSample};
