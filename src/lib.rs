//! fre: a design-space explorer for the Flash-Reluctance Engine.
//!
//! Architecture, top-down:
//! - [`model`]: the engine model of `MODEL.md`: parameters and scenarios, one integration step,
//!   the summary record, the regime classifier, the paper's closed-form results.
//! - [`cpu`]: the reference backend (rayon; f64, and f32 to match the shader).
//! - [`backend`]: `--backend cpu|gpu|auto`, one interface over both.
//! - [`bench`]: throughput measurements behind `fre bench`.
//! - [`gpu`]: the WGSL kernel through wgpu (f32), the same records as the CPU backend.
//! - [`explore`]: sweep grids, their chunked runs and the boundary searches.
//! - [`analysis`]: Pareto fronts and knees, bisection.
//! - [`report`]: tables, JSON/CSV files and plots.
//! - [`cli`]: the `fre` command line.

pub mod analysis;
pub mod backend;
pub mod bench;
pub mod cli;
pub mod cpu;
pub mod explore;
pub mod gpu;
pub mod model;
pub mod report;
