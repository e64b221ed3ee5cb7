//! The engine model of `MODEL.md`: parameters, one integration step, the summary record and the
//! regime classifier. Everything here is backend-independent.

// The derive macros of the core tables name this crate by its path (`::fre_model::…`).
extern crate self as fre_model;

pub mod accumulators;
pub mod analytic;
pub mod batches;
pub mod coefficients;
pub mod columns;
pub mod continuation;
pub mod engine;
pub mod exp;
pub mod exp_constants;
pub mod interrupt;
pub mod lanes;
pub mod number;
pub mod pulse;

pub mod params;
pub mod real;
pub mod record;
pub mod regime;
pub mod scenario;
pub mod state;
pub mod strict_json;
pub mod trace;
pub mod validate;

/// `#[derive(Variants)]`: an enum's variants as `Self::VARIANTS` (fre-derive).
pub use fre_derive::Variants;
pub use params::{Distribution, Injection, Params, MAX_CHAMBERS};
pub use real::{Precision, Real};
pub use record::{RunStatus, SummaryRecord};
pub use regime::{classify, predicates, settled, wall_drift, Predicates, Regime, RegimeThresholds};
pub use scenario::{Scenario, ScenarioError};
pub use validate::{validate, ParamError};
