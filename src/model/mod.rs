//! The engine model of `MODEL.md`: parameters, one integration step, the summary record and the
//! regime classifier. Everything here is backend-independent.

#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod accumulators;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod accumulators;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod analytic;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod analytic;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod batches;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod batches;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod coefficients;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod coefficients;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod columns;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod columns;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod engine;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod engine;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod exp;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod exp;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod lanes;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod lanes;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod pulse;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod pulse;

pub mod params;
pub mod real;
pub mod record;
pub mod regime;
pub mod scenario;
pub mod strict_json;
pub mod validate;

pub use params::{Distribution, Injection, Params, MAX_CHAMBERS};
pub use real::{Precision, Real};
pub use record::{RunStatus, SummaryRecord};
pub use regime::{classify, predicates, settled, wall_drift, Predicates, Regime, RegimeThresholds};
pub use scenario::{Scenario, ScenarioError};
pub use validate::{validate, ParamError};
