//! fre: a design-space explorer for the Flash-Reluctance Engine.
//!
//! Architecture, top-down:
//! - [`model`]: the engine model of `MODEL.md`: parameters and scenarios, one integration step,
//!   the summary record, the regime classifier, the paper's closed-form results.
//! - `cpu`: the reference backend (rayon; f64, and f32 to match the shader).
//! - [`backend`]: `--backend cpu|gpu|auto`, one interface over both.
//! - [`bench`]: throughput measurements behind `fre bench`.
//! - `gpu`: the WGSL kernel through wgpu (f32), the same records as the CPU backend.
//! - [`explore`]: sweep grids, their chunked runs and the boundary searches.
//! - `analysis`: Pareto fronts and knees, bisection.
//! - `report`: tables, JSON/CSV files and plots.
//! - [`cli`]: the `fre` command line.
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
// Some internal items are the integration tests' vocabulary (a claim's measures edited one by
// one, a record's column by name): unused where the internals are private (a normal build, the
// unit tests). The integration tests' build (`internals`) makes them public.
#![cfg_attr(
    any(not(feature = "internals"), test),
    allow(dead_code, unused_imports)
)]

// Internal modules are declared twice: private in a normal build (and in the crate's own unit
// tests), public and hidden from the documentation with the `internals` feature, which only
// the integration tests turn on (Cargo.toml), since Rust has no visibility for "this crate and
// its tests". The public declaration carries `cfg_attr(test, mutants::skip)`, which rustc never
// expands (that declaration is off under `test`), so that cargo-mutants, which walks the
// module tree by syntax, reads each file once; plain declarations rather than a macro, so that
// it finds them at all.

// The documented surface is the re-exports below and the modules they come from (`model`'s
// parameters, scenarios, records and regimes, `backend`, `explore`'s sweeps and studies), and
// `cli::main` for the `fre` binary. The rest is internal.
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod analysis;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod analysis;
pub mod backend;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod bench;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod bench;
#[doc(hidden)]
pub mod cli;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod cpu;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod cpu;
pub mod explore;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod gpu;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod gpu;
pub mod model;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod report;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod report;

pub use backend::Backend;
pub use explore::study::{run_study, Study};
pub use explore::sweep::Sweep;
pub use model::{classify, Params, Precision, Regime, Scenario, SummaryRecord};
