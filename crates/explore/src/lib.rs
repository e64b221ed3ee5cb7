//! fre-explore: the generic design-space explorer, nothing paper-specific.
//!
//! - [`backend`]: `--backend cpu|gpu|auto`, one interface over the two backends.
//! - [`sweep`], [`sweep_spec`]: a sweep's axes over any parameters and their grid, and the
//!   scenario's `sweep` section (JSON) read into it.
//! - [`points`]: any list of points (a DoE sample, an optimiser's batch), run as a grid is;
//!   [`instances`]: what the two have in common, which the runs, journals, shards and records
//!   files are written against.
//! - [`run`], [`horizon`], [`limits`], [`shard`]: running a grid chunk by chunk, each instance
//!   to its own horizon, within this machine's memory, one slice per array task.
//! - [`boundaries`], [`refine`]: stall and collapse boundaries, maps refined where the regime
//!   changes.
//! - [`decision`] (a folder): the design question a scenario states, the designs it answers
//!   over (the grid's and its structures' own), their scores, and the pipeline that answers it.
//! - [`study`], [`identity`]: one sweep with its analyses, and what identifies it.
//! - [`analysis`]: Pareto fronts and knees, bisection, robust fronts.
//! - [`bench`](mod@bench): throughput measurements behind `fre bench`.

pub mod analysis;
pub mod axis;
pub mod backend;
pub mod bench;
pub mod boundaries;
pub mod decision;
pub mod fingerprint;
pub mod horizon;
pub mod identity;
pub mod instances;
pub mod limits;
pub mod outcome;
pub mod points;
pub mod refine;
pub mod refine_spec;
pub mod run;
pub mod scenario_files;
pub mod shard;
pub mod study;
pub mod sweep;
pub mod sweep_spec;

pub use backend::{Backend, BackendError};
pub use scenario_files::load_scenario;
pub use study::{run_study, Study};
pub use sweep::Sweep;
