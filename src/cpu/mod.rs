//! The CPU reference backend: the contract's step in f64 (reference) or f32 (the shader's
//! precision), one instance per rayon task.

pub mod ensemble;
pub mod integrate;
pub mod trace;

pub use ensemble::{run_ensemble, run_ensemble_in, simulate};
pub use trace::{simulate_traced, Trace, TraceSample};
