//! The calibration file (`scenarios/calibration.json`): which baseline, which open parameters
//! over which ranges, the search plan, and the extra ranges of the amended model.
//!
//! ```json
//! {
//!   "name": "calibration",
//!   "baseline": "baseline.json",
//!   "search": { "candidates": 10000, "rounds": 4, "per_round": 1000, "elites": 10, "shrink": 0.35 },
//!   "ranges": { "a_vane": { "min": 3e-5, "max": 2e-4, "scale": "log" }, ... },
//!   "amended": { "description": "...", "ranges": { "kd_filter_tau": { "min": 0.002, "max": 0.2, "scale": "log" } } }
//! }
//! ```
//!
//! `ranges` may name only parameters the baseline's notes call open (their note starts with
//! "open"); the paper's values are not searched. The amended model's `ranges` may also name
//! the contract's optional model terms (`kd_filter_tau`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::loss::{DEFAULT_PRIORITY, LOSS_CLAIMS};
use super::search::{SearchPlan, MAX_DIMENSIONS};
use fre_model::{Params, Scenario, ScenarioError};

/// Optional model terms of MODEL.md, off in the paper's model, that the amended model may
/// calibrate.
pub const MODEL_OPTIONS: [&str; 2] = ["kd_filter_tau", "ki"];

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("{origin}: {message}")]
    Schema { origin: String, message: String },
    #[error("{origin}: ranges.{param}: {message}")]
    Range {
        origin: String,
        param: String,
        message: String,
    },
    #[error("{origin}: baseline: {source}")]
    Baseline {
        origin: String,
        #[source]
        source: Box<ScenarioError>,
    },
}

/// How a range is sampled: evenly, or evenly in the logarithm (for scales spanning decades).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    Linear,
    Log,
}

/// One parameter's search range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    #[serde(default = "linear")]
    pub scale: Scale,
    /// Why this range (physical bounds, what the paper says).
    #[serde(default)]
    pub why: String,
}

fn linear() -> Scale {
    Scale::Linear
}

impl Range {
    /// The value at `u` ∈ [0, 1].
    pub fn at(&self, u: f64) -> f64 {
        match self.scale {
            Scale::Linear => self.min + u * (self.max - self.min),
            Scale::Log => (self.min.ln() + u * (self.max / self.min).ln()).exp(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AmendedFile {
    #[serde(default)]
    description: String,
    ranges: BTreeMap<String, Range>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    name: String,
    #[serde(default)]
    description: String,
    /// The baseline scenario, relative to the calibration file.
    baseline: PathBuf,
    search: SearchPlan,
    ranges: BTreeMap<String, Range>,
    #[serde(default)]
    amended: Option<AmendedFile>,
    /// Claim id → priority (1 first); unnamed claims get `DEFAULT_PRIORITY`.
    #[serde(default)]
    priorities: BTreeMap<String, u32>,
}

/// One model to calibrate: the paper's, or the amended one.
#[derive(Clone, Debug)]
pub struct ModelSpace {
    /// "paper" or "amended".
    pub model: &'static str,
    pub description: String,
    /// Searched parameters, in a fixed order (the unit cube's dimensions).
    pub ranges: Vec<(String, Range)>,
}

/// A loaded, checked calibration file.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub name: String,
    pub description: String,
    pub origin: String,
    pub baseline_path: PathBuf,
    pub baseline: Scenario,
    pub search: SearchPlan,
    pub models: Vec<ModelSpace>,
    /// Open parameters of the baseline that no range names: held at the baseline's value.
    pub held: Vec<String>,
    /// Each loss claim's priority, in `loss::LOSS_CLAIMS` order (1 is first).
    pub priorities: Vec<u32>,
}

impl Calibration {
    pub fn load(path: &Path) -> Result<Calibration, CalibrationError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CalibrationError::Schema {
            origin: origin.clone(),
            message: format!("cannot read: {e}"),
        })?;
        let value = fre_model::strict_json::parse(&text).map_err(|e| CalibrationError::Schema {
            origin: origin.clone(),
            message: e.to_string(),
        })?;
        let file: CalibrationFile =
            serde_path_to_error::deserialize(value).map_err(|e| CalibrationError::Schema {
                origin: origin.clone(),
                message: format!("{}: {}", e.path(), e.inner()),
            })?;
        let baseline_path = path.parent().unwrap_or(Path::new(".")).join(&file.baseline);
        let baseline = fre_explore::load_scenario(&baseline_path, &[]).map_err(|source| {
            CalibrationError::Baseline {
                origin: origin.clone(),
                source: Box::new(source),
            }
        })?;
        Self::check(file, origin, baseline_path, baseline)
    }

    fn check(
        file: CalibrationFile,
        origin: String,
        baseline_path: PathBuf,
        baseline: Scenario,
    ) -> Result<Calibration, CalibrationError> {
        file.search
            .check()
            .map_err(|message| CalibrationError::Schema {
                origin: origin.clone(),
                message: format!("search: {message}"),
            })?;
        let is_open = |name: &str| {
            baseline
                .notes
                .get(name)
                .is_some_and(|n| n.trim_start().to_lowercase().starts_with("open"))
        };
        let check_range = |param: &str, r: &Range, options_allowed: bool| {
            let err = |message: String| CalibrationError::Range {
                origin: origin.clone(),
                param: param.to_string(),
                message,
            };
            let mut probe = baseline.params.clone();
            probe.set_numeric(param, r.min).map_err(err)?;
            if !(r.min.is_finite() && r.max.is_finite() && r.min < r.max) {
                return Err(err(format!(
                    "min = {}, max = {}: need finite min < max",
                    r.min, r.max
                )));
            }
            if r.scale == Scale::Log && r.min <= 0.0 {
                return Err(err(format!("min = {}: a log range needs min > 0", r.min)));
            }
            let option = options_allowed && MODEL_OPTIONS.contains(&param);
            if !option && !is_open(param) {
                return Err(err(format!(
                    "the baseline attributes it to the paper ({:?}); only open parameters are calibrated",
                    baseline.notes.get(param).map_or("no note", |s| s.as_str())
                )));
            }
            Ok(())
        };
        let mut paper = Vec::new();
        for (param, r) in &file.ranges {
            check_range(param, r, false)?;
            paper.push((param.clone(), r.clone()));
        }
        let mut models = vec![ModelSpace {
            model: "paper",
            description: "the paper's model (MODEL.md defaults)".into(),
            ranges: paper.clone(),
        }];
        if let Some(a) = file.amended {
            let mut ranges = paper;
            for (param, r) in &a.ranges {
                check_range(param, r, true)?;
                if file.ranges.contains_key(param) {
                    return Err(CalibrationError::Range {
                        origin: origin.clone(),
                        param: param.clone(),
                        message: "already in the shared ranges".into(),
                    });
                }
                ranges.push((param.clone(), r.clone()));
            }
            models.push(ModelSpace {
                model: "amended",
                description: a.description,
                ranges,
            });
        }
        if let Some(m) = models.iter().find(|m| m.ranges.len() > MAX_DIMENSIONS) {
            return Err(CalibrationError::Schema {
                origin,
                message: format!("{} ranges: at most {MAX_DIMENSIONS}", m.ranges.len()),
            });
        }
        let mut priorities = vec![DEFAULT_PRIORITY; LOSS_CLAIMS.len()];
        for (id, &p) in &file.priorities {
            let schema = |message: String| CalibrationError::Schema {
                origin: origin.clone(),
                message: format!("priorities.{id}: {message}"),
            };
            let k = LOSS_CLAIMS
                .iter()
                .position(|c| c.id.name() == id)
                .ok_or_else(|| {
                    schema(format!(
                        "not a claim of the loss (one of {})",
                        LOSS_CLAIMS
                            .iter()
                            .map(|c| c.id.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
            if !(1..=3).contains(&p) {
                return Err(schema(format!("{p}: a priority is 1, 2 or 3 (1 first)")));
            }
            priorities[k] = p;
        }
        let held = baseline
            .notes
            .keys()
            .filter(|k| is_open(k) && !file.ranges.contains_key(*k))
            .cloned()
            .collect();
        Ok(Calibration {
            name: file.name,
            description: file.description,
            origin,
            baseline_path,
            baseline,
            search: file.search,
            models,
            held,
            priorities,
        })
    }
}

impl ModelSpace {
    /// The candidate at unit-cube point `unit`: the baseline with each searched parameter set.
    pub fn candidate(&self, base: &Params, unit: &[f64]) -> Params {
        let mut p = base.clone();
        for ((param, r), &u) in self.ranges.iter().zip(unit) {
            p.set_numeric(param, r.at(u))
                .expect("ranges were checked against the parameter names");
        }
        p
    }
}
