//! Scenario files read from disk: the model parses a scenario and resolves its `extends`
//! chain but reads no file itself (`Scenario::load_with`); every program that loads one by
//! path comes here.

use std::path::Path;

use fre_model::{Scenario, ScenarioError};

/// The scenario file at `path`, its `extends` parents read beside it, with `--set name=value`
/// overrides applied.
pub fn load_scenario(path: &Path, overrides: &[String]) -> Result<Scenario, ScenarioError> {
    Scenario::load_with(path, overrides, &|p| std::fs::read_to_string(p))
}
