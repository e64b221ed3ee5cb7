//! The engine model of `MODEL.md`: parameters, one integration step, the summary record and the
//! regime classifier. Everything here is backend-independent.

#[doc(hidden)]
pub mod accumulators;
#[doc(hidden)]
pub mod analytic;
#[doc(hidden)]
pub mod coefficients;
#[doc(hidden)]
pub mod columns;
#[doc(hidden)]
pub mod engine;
#[doc(hidden)]
pub mod lanes;
pub mod params;
#[doc(hidden)]
pub mod pulse;
pub mod real;
pub mod record;
pub mod regime;
pub mod scenario;
pub mod validate;

pub use params::{Distribution, Injection, Params, MAX_CHAMBERS};
pub use real::{Precision, Real};
pub use record::{RunStatus, SummaryRecord};
pub use regime::{classify, predicates, Predicates, Regime, RegimeThresholds};
pub use scenario::{Scenario, ScenarioError};
pub use validate::{validate, ParamError};
