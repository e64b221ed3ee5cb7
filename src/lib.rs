//! fre: a design-space explorer for the Flash-Reluctance Engine.
//!
//! This crate is the `fre` binary's: the command line ([`cli`]) over the workspace's crates,
//! which it re-exports under short names, top-down:
//! - [`model`] (`fre-model`): the engine model of `MODEL.md`: parameters and scenarios, one
//!   integration step, the summary record, the regime classifier, the paper's closed forms.
//! - [`cpu`] (`fre-cpu`): the reference backend (rayon, SIMD; f64, and f32 to match the shader).
//! - [`gpu`] (`fre-gpu`): the WGSL kernel through wgpu (f32), the same records as the CPU's.
//! - [`explore`] (`fre-explore`): the generic explorer: the [`backend`] over both, sweeps, runs,
//!   shards, boundaries, refined maps, decisions, the [`analysis`] of records, [`bench`](mod@bench).
//! - [`paper`] (`fre-paper`): the paper's claims, their reproduction, the calibration.
//! - [`report`] (`fre-report`): records files, plots, text, output folders.
//! - [`cli`]: the `fre` command line, and the one place the `FRE_*` settings are read.
//!
//! # Using fre from Rust
//!
//! The types a program needs are re-exported here: a [`Scenario`] gives the [`Params`] of a
//! design, a [`Backend`] runs an ensemble of them into one [`SummaryRecord`] each, and
//! [`classify`] names each run's regime. A [`Sweep`] over a scenario's grid, run by
//! [`run_study`], gives the fronts, knees, maps and boundaries of `fre sweep`.
//!
//! ```
//! use fre::{classify, Backend, Params, Precision, Regime, Scenario};
//!
//! // The paper's Section 10.1 design (the built-in copy of scenarios/baseline.json), 1 s.
//! let scenario = Scenario::builtin_baseline(&["t_end=1".to_string()])?;
//! // Four proportional gains, one instance each, integrated together on the CPU in f64.
//! let designs: Vec<Params> = [0.4, 0.8, 1.2, 1.6]
//!     .iter()
//!     .map(|&kp| Params { kp, ..scenario.params.clone() })
//!     .collect();
//! let records = Backend::Cpu(Precision::F64).run(&designs)?;
//! assert_eq!(records.len(), 4);
//! for (p, r) in designs.iter().zip(&records) {
//!     assert!(r.is_ok() && r.steps_run == 1000);
//!     // The work–energy balance of eq. (34) closes to rounding.
//!     assert!(r.energy_residual().abs() < 1e-9);
//!     assert_ne!(classify(r, p, &scenario.regimes), Regime::Invalid);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod cli;

pub use fre_cpu as cpu;
pub use fre_explore as explore;
pub use fre_explore::{analysis, backend, bench};
pub use fre_gpu as gpu;
pub use fre_model as model;
pub use fre_paper as paper;
pub use fre_report as report;
pub use fre_store as store;

pub use fre_explore::backend::Backend;
pub use fre_explore::study::{run_study, Study};
pub use fre_explore::sweep::Sweep;
pub use fre_model::{classify, Params, Precision, Regime, Scenario, SummaryRecord};
