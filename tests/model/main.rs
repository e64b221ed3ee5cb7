//! The model, its records and their analyses, in process, on every backend: the paper's answers,
//! invariants, each record against its own dense trace, the regimes, sweeps, the governor. The
//! suites mutation testing runs (scripts/mutants.sh).
//!
//! One test binary for these suites, so that the workspace is linked once for them all
//! (tests/common is the harness every binary shares).

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod answers;
mod governor;
mod model_invariants;
mod record_from_trace;
mod reference_step;
mod regimes;
mod sampled_governor;
mod sweeps;
