//! The scenario file a calibration's fit becomes (`fre calibrate --write-baseline`): the
//! fitted values with a note each on where they came from. The command writes the file.

use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use super::config::{Calibration, Scale, MODEL_OPTIONS};
use super::Fit;

/// How the baseline's description credits the calibration (replaced on every rewrite).
const CALIBRATED_SENTENCE: &str = "Values the paper leaves open were calibrated by `fre calibrate`";

/// The scenario the amended model's fit is written to, beside the baseline.
pub const AMENDED_SCENARIO: &str = "amended.json";

/// Where a model's fit is written: the baseline itself for the paper model, `amended.json`
/// beside it for the amended model.
pub fn scenario_path(cal: &Calibration, fit: &Fit) -> PathBuf {
    if fit.space.model == "paper" {
        cal.baseline_path.clone()
    } else {
        cal.baseline_path.with_file_name(AMENDED_SCENARIO)
    }
}

/// The scenario document a fit becomes: `existing` (the baseline's, for the paper model) with
/// the fitted values set, or a new scenario extending the baseline (the amended model). Each
/// value's note records its range and why; the baseline's description credits the
/// calibration.
pub fn fitted_scenario(
    cal: &Calibration,
    fit: &Fit,
    existing: Option<Map<String, Value>>,
) -> Map<String, Value> {
    let mut doc: Map<String, Value> = if let Some(doc) = existing {
        doc
    } else {
        let mut m = Map::new();
        m.insert("name".into(), "amended".into());
        m.insert("description".into(), Value::String(format!(
            "The baseline with the amended model ({}), its open values calibrated by `fre calibrate` ({} candidates).",
            fit.space.description, fit.evaluated.len()
        )));
        m.insert(
            "extends".into(),
            Value::String(
                cal.baseline_path
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned(),
            ),
        );
        m.insert("base".into(), Value::Object(Map::new()));
        m.insert("notes".into(), Value::Object(Map::new()));
        m
    };
    if fit.space.model == "paper" {
        // The description's last sentence says where the open values came from.
        let description = doc["description"].as_str().unwrap_or("").to_string();
        let head = description
            .find(CALIBRATED_SENTENCE)
            .map_or(description.as_str(), |i| &description[..i])
            .trim_end();
        doc["description"] = Value::String(format!(
            "{head} {CALIBRATED_SENTENCE} (scenarios/calibration.json, {} candidates; see notes).",
            fit.evaluated.len()
        ));
    }
    let calibration_file = Path::new(&cal.origin)
        .file_name()
        .map_or(cal.origin.clone(), |f| f.to_string_lossy().into_owned());
    for ((name, r), v) in fit.space.ranges.iter().zip(fit.values(fit.best)) {
        // Every digit: the knee of the gain grid and the regime thresholds can move with the
        // fourth significant digit, and the scenario must give the verdicts the fit had.
        doc["base"][name] = serde_json::json!(v);
        let scale = if r.scale == Scale::Log { ", log" } else { "" };
        let prefix = if MODEL_OPTIONS.contains(&name.as_str()) {
            "amended model"
        } else {
            "open"
        };
        doc["notes"][name] = Value::String(format!(
            "{prefix}. Calibrated by `fre calibrate` (scenarios/{calibration_file}, {} model: {} candidates, best loss {:.3}) over {} – {}{scale}. {}",
            fit.space.model,
            fit.evaluated.len(),
            fit.evaluated[fit.best].loss,
            r.min,
            r.max,
            r.why
        ));
    }
    doc
}
