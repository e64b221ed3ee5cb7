//! Scenario files: a named parameter set (`base`), its provenance (`notes`), classifier
//! overrides (`regimes`) and, for the exploration commands, a `sweep` section.
//!
//! ```json
//! { "name": "hot_source", "description": "…", "extends": "baseline.json",
//!   "base": { "t_source": 650 }, "notes": { "t_source": "why" } }
//! ```
//!
//! `extends` names another scenario file (relative to this one) whose `base`, `notes` and
//! `regimes` this file starts from and overrides key by key, so a variant states only what
//! differs. Unknown keys are errors at every level; so are missing required parameters.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::{Map, Value};

use super::params::Params;
use super::regime::RegimeThresholds;
use super::validate::{validate, ParamError};

/// The shipped baseline, compiled in so that `fre run` works from any directory.
pub const BUILTIN_BASELINE: &str = include_str!("../../../scenarios/baseline.json");
/// How the built-in baseline names itself in messages.
pub const BUILTIN_BASELINE_ORIGIN: &str = "built-in scenarios/baseline.json";

/// How deep `extends` chains may go before we call it a cycle.
const MAX_EXTENDS_DEPTH: usize = 16;

#[derive(Debug, thiserror::Error)]
/// Why a scenario cannot be loaded; each variant names the file and the field.
pub enum ScenarioError {
    // The reason is in the message, and so is not also the error's `source`: a report of the
    // whole chain (`{:#}`) would say it twice.
    #[error("cannot read scenario file {path}: {reason}")]
    /// The file cannot be read.
    Io {
        /// The path asked for.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    #[error("{origin}:{line}:{column}: malformed JSON: {message}{hint}\n    {line_text}")]
    /// The file is not JSON.
    Json {
        /// The file, for messages.
        origin: String,
        /// Where the parser stopped (from 1).
        line: usize,
        /// The column (from 1).
        column: usize,
        /// The parser's message.
        message: String,
        /// The offending line, shown under the message.
        line_text: String,
        /// A likely cause, when one is recognised ("a trailing comma?").
        hint: &'static str,
    },
    #[error("{origin}: {message}")]
    /// The document does not have the scenario's shape.
    Schema {
        /// The scenario's file, for messages.
        origin: String,
        /// What is wrong.
        message: String,
    },
    // The parameter's error is part of this message, not a source: `fre: error: {e:#}` would
    // print it twice.
    #[error("{origin}: {param}")]
    /// A parameter does not validate.
    Param {
        /// The file, for messages.
        origin: String,
        /// Which parameter, and why.
        param: ParamError,
    },
    #[error("--set {arg}: {reason}")]
    /// A `--set name=value` override is malformed or names no parameter.
    Override {
        /// The argument as given.
        arg: String,
        /// Why it is refused.
        reason: String,
    },
    #[error("{origin}: `extends` chain deeper than {MAX_EXTENDS_DEPTH} files (a cycle?)")]
    /// `extends` chains too deep: probably a cycle.
    ExtendsTooDeep {
        /// The scenario's file, for messages.
        origin: String,
    },
}

/// The raw file, before `extends` is resolved.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    extends: Option<String>,
    #[serde(default)]
    base: Map<String, Value>,
    #[serde(default)]
    notes: BTreeMap<String, String>,
    #[serde(default)]
    regimes: Map<String, Value>,
    #[serde(default)]
    sweep: Option<Value>,
}

/// A resolved, validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The scenario's name: names its folder under `results/`.
    pub name: String,
    /// One paragraph on what it studies.
    pub description: String,
    /// Where it came from (a path, or the built-in baseline), for messages and summaries.
    pub origin: String,
    /// The parameters, `extends` and overrides applied, validated.
    pub params: Params,
    /// Provenance of parameter values, keyed by parameter name.
    pub notes: BTreeMap<String, String>,
    /// The regime classifier's thresholds.
    pub regimes: RegimeThresholds,
    /// The sweep section, interpreted by the exploration commands.
    pub sweep: Option<Value>,
    /// `base` after `extends` and overrides, as JSON: sweeps build each grid point from it.
    pub base_json: Map<String, Value>,
    /// Allowed but suspicious settings (see `validate`).
    pub warnings: Vec<String>,
    /// The `--set name=value` overrides applied over the file, as given.
    pub overrides: Vec<String>,
}

impl Scenario {
    /// The scenario file at `path` (its `extends` parents resolved beside it) with
    /// `--set name=value` overrides applied, each file's text got from `read`: the model does
    /// no I/O of its own, so the caller says how files are read (`fre_explore::load_scenario`
    /// reads them from disk).
    pub fn load_with(
        path: &Path,
        overrides: &[String],
        read: &dyn Fn(&Path) -> std::io::Result<String>,
    ) -> Result<Scenario, ScenarioError> {
        let merged = load_merged(path, 0, read)?;
        Self::resolve(merged, path.display().to_string(), overrides)
    }

    /// The built-in copy of `scenarios/baseline.json`.
    pub fn builtin_baseline(overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let file = parse_file(BUILTIN_BASELINE, BUILTIN_BASELINE_ORIGIN)?;
        let merged = Merged::from_file(file);
        Self::resolve(merged, BUILTIN_BASELINE_ORIGIN.to_string(), overrides)
    }

    /// Parses scenario text that extends nothing (tests and tools).
    pub fn from_json_str(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Scenario, ScenarioError> {
        let file = parse_file(text, origin)?;
        if file.extends.is_some() {
            return Err(ScenarioError::Schema {
                origin: origin.to_string(),
                message: "`extends` needs a scenario file on disk".into(),
            });
        }
        Self::resolve(Merged::from_file(file), origin.to_string(), overrides)
    }

    fn resolve(
        mut m: Merged,
        origin: String,
        overrides: &[String],
    ) -> Result<Scenario, ScenarioError> {
        if m.name.is_empty()
            || !m
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ScenarioError::Schema {
                origin,
                message: format!(
                    "`name` = {:?}: must be non-empty letters, digits, '_' or '-' (it names the results folder)",
                    m.name
                ),
            });
        }
        for arg in overrides {
            apply_override(&mut m.base, arg)?;
        }
        let params = params_from_json(&m.base, &origin)?;
        let warnings = validate(&params).map_err(|param| ScenarioError::Param {
            origin: origin.clone(),
            param,
        })?;
        let regimes: RegimeThresholds =
            serde_path_to_error::deserialize(Value::Object(m.regimes.clone())).map_err(|e| {
                ScenarioError::Schema {
                    origin: origin.clone(),
                    message: format!("regimes.{}: {}", e.path(), e.inner()),
                }
            })?;
        Ok(Scenario {
            name: m.name,
            description: m.description,
            origin,
            params,
            notes: m.notes,
            regimes,
            sweep: m.sweep,
            base_json: m.base,
            warnings,
            overrides: overrides.to_vec(),
        })
    }
}

/// Deserialises and validates one parameter set from a JSON object, naming the field on error.
pub fn params_from_json(base: &Map<String, Value>, origin: &str) -> Result<Params, ScenarioError> {
    serde_path_to_error::deserialize(Value::Object(base.clone())).map_err(|e| {
        let path = e.path().to_string();
        let message = if path == "." {
            format!("base: {}", e.inner())
        } else {
            format!("base.{path}: {}", e.inner())
        };
        ScenarioError::Schema {
            origin: origin.to_string(),
            message,
        }
    })
}

/// A scenario after its `extends` chain is folded in.
struct Merged {
    name: String,
    description: String,
    base: Map<String, Value>,
    notes: BTreeMap<String, String>,
    regimes: Map<String, Value>,
    sweep: Option<Value>,
}

impl Merged {
    fn from_file(f: ScenarioFile) -> Self {
        Merged {
            name: f.name,
            description: f.description,
            base: f.base,
            notes: f.notes,
            regimes: f.regimes,
            sweep: f.sweep,
        }
    }
}

fn load_merged(
    path: &Path,
    depth: usize,
    read: &dyn Fn(&Path) -> std::io::Result<String>,
) -> Result<Merged, ScenarioError> {
    let origin = path.display().to_string();
    if depth > MAX_EXTENDS_DEPTH {
        return Err(ScenarioError::ExtendsTooDeep { origin });
    }
    let text = read(path).map_err(|reason| ScenarioError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    let file = parse_file(&text, &origin)?;
    let Some(parent) = file.extends.clone() else {
        return Ok(Merged::from_file(file));
    };
    let parent_path = path.parent().unwrap_or(Path::new(".")).join(parent);
    let mut merged = load_merged(&parent_path, depth + 1, read)?;
    merged.name = file.name;
    merged.description = file.description;
    merged.base.extend(file.base);
    merged.notes.extend(file.notes);
    merged.regimes.extend(file.regimes);
    merged.sweep = file.sweep;
    Ok(merged)
}

fn parse_file(text: &str, origin: &str) -> Result<ScenarioFile, ScenarioError> {
    let value: Value = super::strict_json::parse(text).map_err(|e| {
        let line_text = text
            .lines()
            .nth(e.line().saturating_sub(1))
            .unwrap_or("")
            .trim()
            .to_string();
        let hint = if ["NaN", "Infinity", "inf"]
            .iter()
            .any(|w| line_text.contains(w))
        {
            " (JSON has no NaN or Infinity: every parameter must be a finite number)"
        } else {
            ""
        };
        ScenarioError::Json {
            origin: origin.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
            line_text,
            hint,
        }
    })?;
    serde_path_to_error::deserialize(value).map_err(|e| ScenarioError::Schema {
        origin: origin.to_string(),
        message: if e.path().to_string() == "." {
            e.inner().to_string()
        } else {
            format!("{}: {}", e.path(), e.inner())
        },
    })
}

/// Applies `name=value` to the parameter object. Numbers are parsed as f64 (a non-finite one is
/// refused here, since JSON cannot carry it), `null` removes an optional value, anything else
/// is taken as a string (`distribution=proportional`).
fn apply_override(base: &mut Map<String, Value>, arg: &str) -> Result<(), ScenarioError> {
    let Some((name, raw)) = arg.split_once('=') else {
        return Err(ScenarioError::Override {
            arg: arg.to_string(),
            reason: "expected name=value".into(),
        });
    };
    let name = name.trim();
    let raw = raw.trim();
    let value = if let Ok(x) = raw.parse::<f64>() {
        if !x.is_finite() {
            return Err(ScenarioError::Param {
                origin: format!("--set {arg}"),
                param: ParamError {
                    field: name.to_string(),
                    value: raw.to_string(),
                    reason: "must be finite".into(),
                },
            });
        }
        match raw.parse::<i64>() {
            Ok(i) => Value::from(i),
            Err(_) => Value::from(x),
        }
    } else if raw == "null" {
        Value::Null
    } else {
        Value::String(raw.to_string())
    };
    base.insert(name.to_string(), value);
    Ok(())
}
