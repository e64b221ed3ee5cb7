//! Where a result came from, as every `summary.json` records it: the fre version, the scenario
//! file, the `--set` overrides and the parameters they resolved to, so that a result can be
//! rerun exactly.

use serde::Serialize;

use crate::model::{Params, Scenario};

#[derive(Serialize)]
pub struct Provenance<'a> {
    pub fre_version: &'static str,
    pub scenario_file: &'a str,
    pub overrides: &'a [String],
    /// The base parameters after `extends` and the overrides (a sweep's axes vary some).
    pub params: &'a Params,
}

impl<'a> Provenance<'a> {
    pub fn of(scenario: &'a Scenario) -> Self {
        Provenance {
            fre_version: env!("CARGO_PKG_VERSION"),
            scenario_file: &scenario.origin,
            overrides: &scenario.overrides,
            params: &scenario.params,
        }
    }
}
