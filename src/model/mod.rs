//! The engine model of `MODEL.md`: parameters, one integration step, the summary record and the
//! regime classifier. Everything here is backend-independent.

internal! {
    mod accumulators;
    mod analytic;
    mod coefficients;
    mod columns;
    mod engine;
    mod lanes;
    mod pulse;
}

pub mod params;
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
