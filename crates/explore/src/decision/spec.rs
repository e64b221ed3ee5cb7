//! The `decision` section of a sweep: the design question, stated in the scenario.
//!
//! ```json
//! "decision": {
//!   "requirements": { "regimes": ["steady"], "max": { "late_speed_dev_max": 0.4 }, "min": {} },
//!   "minimise": { "regret_p_ctrl": 1, "regret_eps_omega": 1 },
//!   "tolerance": { "share": 0.05, "score": 0.02 },
//!   "horizon": { "max_s": 80 },
//!   "margins": true,
//!   "confidence": { "numerics": true, "model": { "draws": 16, "jitter": 0.02 } },
//!   "search": { "rounds": 10 }
//! }
//! ```
//!
//! Every key is optional; the defaults are the question a designer would write: a design meets
//! the requirements at a condition when its run is in one of the sweep's feasible regimes
//! (`steady` by default: settled within the speed band) and every bound on a record field
//! (`max`, `min`: any column of `records.csv` by its name without the unit) holds; maximise the
//! share of the envelope where it meets them, then minimise the mean normalised regret in
//! control power (`regret_p_ctrl`: the mean EM power over each record's settled window, which
//! does not grow with the horizon a cell ran to) and in speed error (equal weights, normalised;
//! `cvar_eps_omega` is the third score a decision may weigh); designs within 0.05 of the best share and 0.02 of the best score are
//! near-equivalent. `horizon.max_s` (default 4× the sweep's horizon) is the longest an
//! unsettled cell runs to; `margins` (default on); `confidence.numerics` (default on: every design at
//! every envelope condition at dt/2 with the governor's sample period held, which gives each
//! score its numerical uncertainty; the checked set in f32 and at t_s/2 and 2·t_s), `confidence.model` (off unless given: draws of the parameters the paper leaves open (the table's `left_open`: the scenario's calibrated values), each
//! jittered by ±`jitter`); `search` (the pattern search past the grid, off unless given, or `fre sweep --search`;
//! `refine` is its older name, still read: the map's refinement is the sweep's `refine`). An unknown key,
//! field, regime or score is an error naming it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::scores::{Objective, ScoreName};
use fre_model::columns::Column;
use fre_model::record::column;
use fre_model::{classify, validate, Params, Regime, RegimeThresholds, SummaryRecord};

/// The score the decision once weighed, the regret in control energy: refused with the reason
/// (energy counts each cell's horizon) and its replacement, `regret_p_ctrl`.
const RETIRED_ENERGY_SCORE: &str = "regret_e_ctrl";
/// The decision's defaults (module docs).
pub const DEFAULT_SHARE_TOLERANCE: f64 = 0.05;
pub const DEFAULT_SCORE_TOLERANCE: f64 = 0.02;
/// The longest horizon the decision runs an unsettled cell to, as a multiple of the sweep's.
pub const DEFAULT_HORIZON_FACTOR: f64 = 4.0;
/// The most designs whose margins and confidence are computed (the set's first, by score).
pub const MAX_SET_CHECKED: usize = 12;

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct RequirementsFile {
    #[serde(default)]
    regimes: Option<Vec<String>>,
    #[serde(default)]
    max: BTreeMap<String, f64>,
    #[serde(default)]
    min: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct ToleranceFile {
    #[serde(default)]
    share: Option<f64>,
    #[serde(default)]
    score: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct HorizonFile {
    max_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct ModelFile {
    #[serde(default = "default_draws")]
    draws: usize,
    #[serde(default = "default_jitter")]
    jitter: f64,
}

fn default_draws() -> usize {
    16
}
fn default_jitter() -> f64 {
    0.02
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct ConfidenceFile {
    #[serde(default = "yes")]
    numerics: bool,
    #[serde(default)]
    model: Option<ModelFile>,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct SearchFile {
    #[serde(default = "default_rounds")]
    rounds: usize,
}

/// The pattern search's rounds when the scenario does not say (`fre sweep --search`).
pub const DEFAULT_SEARCH_ROUNDS: usize = 10;

fn default_rounds() -> usize {
    DEFAULT_SEARCH_ROUNDS
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object of named fields")]
struct DecisionFile {
    #[serde(default)]
    requirements: Option<RequirementsFile>,
    #[serde(default)]
    minimise: Option<BTreeMap<String, f64>>,
    #[serde(default)]
    tolerance: Option<ToleranceFile>,
    #[serde(default)]
    horizon: Option<HorizonFile>,
    #[serde(default = "yes")]
    margins: bool,
    #[serde(default)]
    confidence: Option<ConfidenceFile>,
    #[serde(default)]
    search: Option<SearchFile>,
    /// `search`'s older name (before the decision's search and the map's refinement were told
    /// apart), still read.
    #[serde(default)]
    refine: Option<SearchFile>,
    #[serde(default)]
    structures: Option<serde_json::Map<String, Value>>,
    #[serde(default)]
    by: Option<String>,
}

/// A bound on one record column.
#[derive(Clone, Debug, Serialize)]
pub struct ColumnBound {
    pub column: &'static str,
    /// `max` or `min`.
    pub kind: &'static str,
    pub value: f64,
    #[serde(skip)]
    pub get: fn(&SummaryRecord) -> f64,
}

impl ColumnBound {
    fn holds(&self, r: &SummaryRecord) -> bool {
        let x = (self.get)(r);
        match self.kind {
            "max" => x <= self.value,
            _ => x >= self.value,
        }
    }
}

/// The model draws of the confidence check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelDraws {
    pub draws: usize,
    pub jitter: f64,
}

/// A resolved `decision` section.
#[derive(Clone, Debug, Serialize)]
pub struct DecisionSpec {
    /// The regimes a run must be in to meet the requirements.
    pub regimes: Vec<Regime>,
    /// Bounds on record fields.
    pub bounds: Vec<ColumnBound>,
    pub objective: Objective,
    /// The longest horizon an unsettled cell is run to, s.
    pub horizon_max_s: f64,
    pub margins: bool,
    pub numerics: bool,
    pub model: Option<ModelDraws>,
    /// Rounds of the pattern search past the grid, when asked. (Keyed `refine_rounds` in a
    /// study's identity, as before the rename, so that a journal or a folder of a study stays
    /// that study's.)
    #[serde(rename = "refine_rounds")]
    pub search_rounds: Option<usize>,
    /// Named subsets of the designs answered each on its own (governor structures), in the
    /// order the scenario gives them.
    pub structures: Vec<Structure>,
    /// A design axis along which each structure's best design is also given value by value
    /// (the actuator size each needs).
    pub by: Option<String>,
}

/// A governor structure: a named set of designs, each parameter it names taking one of its
/// listed values (`"PI": {"kd": [0], "ki": [0.1, 0.25, 1]}`). A design axis it does not name
/// takes every value of its axis; a parameter that is no design axis takes the base's value
/// unless the structure names it. A structure whose every value lies on the sweep's grid is a
/// subset of the grid's designs; one that names other values (a gain beyond the sweep's axes,
/// as `ki` for PI on a Kp × Kd sweep) brings its own designs, which the decision runs at every
/// condition (`decision::designs`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Structure {
    pub name: String,
    /// (parameter, its values), in the order the scenario names them.
    pub values: Vec<(String, Vec<f64>)>,
}

/// Parses `structures`: each a name and an object of parameters to value lists. A design axis
/// may take values off its grid; a condition axis is refused (a structure is a set of designs,
/// run at the sweep's conditions); any other parameter must be numeric and take each value on
/// `base` (`check`).
fn parse_structures(
    map: &serde_json::Map<String, Value>,
    conditions: &[&str],
    check: &dyn Fn(&str, f64) -> Result<(), String>,
) -> Result<Vec<Structure>, String> {
    let mut out = Vec::new();
    for (name, spec) in map {
        let at = |m: String| format!("decision.structures.{name}: {m}");
        let obj = spec
            .as_object()
            .ok_or_else(|| at("give an object of parameters to lists of values".into()))?;
        let mut values = Vec::new();
        if obj.is_empty() {
            return Err(at(
                "name at least one design axis or governor parameter and its values".into(),
            ));
        }
        for (param, list) in obj {
            if conditions.contains(&param.as_str()) {
                return Err(at(format!(
                    "`{param}` is a condition axis: a structure is a set of designs, each run \
                     at every condition; name design axes or governor parameters"
                )));
            }
            let list: Vec<f64> = serde_json::from_value(list.clone())
                .map_err(|_| at(format!("{param}: give a list of numbers")))?;
            if list.is_empty() {
                return Err(at(format!(
                    "{param}: an empty list would leave the structure no design: give at least one value"
                )));
            }
            if let Some(v) = crate::axis::repeated_value(&list) {
                return Err(at(format!(
                    "{param}: {} is listed more than once (−0 and 0 are one value)",
                    fre_model::number::shown(v)
                )));
            }
            for &v in &list {
                check(param, v).map_err(|m| at(format!("{param}: {m}")))?;
            }
            values.push((param.clone(), list));
        }
        out.push(Structure {
            name: name.clone(),
            values,
        });
    }
    Ok(out)
}

impl DecisionSpec {
    /// The section `value` (or the defaults, for `None`) of a sweep whose feasible regimes are
    /// `feasible` and whose horizon is `t_end`. Err names the field and the reason.
    pub fn parse(
        value: Option<&Value>,
        feasible: &[Regime],
        base: &Params,
        design_axes: &[(&str, &[f64])],
        conditions: &[&str],
    ) -> Result<Self, String> {
        let t_end = base.t_end;
        let file: DecisionFile = match value {
            None => serde_json::from_value(Value::Object(Default::default()))
                .map_err(|e| e.to_string())?,
            Some(v) => serde_path_to_error::deserialize(v.clone()).map_err(|e| {
                match e.path().to_string().as_str() {
                    "." => format!("decision: {}", e.inner()),
                    path => format!("decision.{path}: {}", e.inner()),
                }
            })?,
        };
        let req = file.requirements.unwrap_or(RequirementsFile {
            regimes: None,
            max: BTreeMap::new(),
            min: BTreeMap::new(),
        });
        let regimes = match req.regimes {
            None => feasible.to_vec(),
            Some(names) => fre_model::regime::parse_regimes(&names)
                .map_err(|m| format!("decision.requirements.regimes: {m}"))?,
        };
        let mut bounds = Vec::new();
        for (kind, map) in [("max", &req.max), ("min", &req.min)] {
            for (name, &value) in map {
                let c: &Column<SummaryRecord> = column(name).ok_or_else(|| {
                    format!(
                        "decision.requirements.{kind}.{name}: `{name}` is not a record field \
                         (one of the columns of records.csv without its unit, e.g. eps_omega, \
                         late_speed_dev_max, f_em, em_saturated_fraction)"
                    )
                })?;
                if !value.is_finite() {
                    return Err(format!(
                        "decision.requirements.{kind}.{name}: {value} is not finite"
                    ));
                }
                bounds.push(ColumnBound {
                    column: c.name,
                    kind,
                    value,
                    get: c.value,
                });
            }
        }
        let weights: Vec<(ScoreName, f64)> = match file.minimise {
            None => vec![
                (ScoreName::RegretPCtrl, 1.0),
                (ScoreName::RegretEpsOmega, 1.0),
            ],
            Some(map) => {
                let mut w = Vec::new();
                for (name, &weight) in &map {
                    if name == RETIRED_ENERGY_SCORE {
                        return Err(format!(
                            "decision.minimise.{name}: the control energy E_EM counts each cell's \
                             own horizon (the decision runs every cell until it settles), so its \
                             regret ranks how long a cell took to settle; weigh \
                             `regret_p_ctrl`, the mean EM power over the settled window, instead"
                        ));
                    }
                    let s = ScoreName::from_name(name).ok_or_else(|| {
                        format!(
                            "decision.minimise.{name}: `{name}` is not a score (one of {})",
                            ScoreName::ALL.map(|s| s.name()).join(", ")
                        )
                    })?;
                    if !(weight.is_finite() && weight > 0.0) {
                        return Err(format!(
                            "decision.minimise.{name}: the weight {weight} must be finite and > 0"
                        ));
                    }
                    w.push((s, weight));
                }
                if w.is_empty() {
                    return Err("decision.minimise: name at least one score".into());
                }
                w
            }
        };
        let tol = file.tolerance.unwrap_or(ToleranceFile {
            share: None,
            score: None,
        });
        let tolerance = |name: &str, v: Option<f64>, default: f64| {
            let v = v.unwrap_or(default);
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(format!("decision.tolerance.{name}: {v} must lie in [0, 1]"))
            }
        };
        let objective = Objective::new(
            &weights,
            tolerance("share", tol.share, DEFAULT_SHARE_TOLERANCE)?,
            tolerance("score", tol.score, DEFAULT_SCORE_TOLERANCE)?,
        );
        let horizon_max_s = match file.horizon {
            None => DEFAULT_HORIZON_FACTOR * t_end,
            Some(h) => {
                if !(h.max_s.is_finite() && h.max_s >= t_end) {
                    return Err(format!(
                        "decision.horizon.max_s: {} must be finite and at least the sweep's horizon \
                         t_end = {t_end} s",
                        h.max_s
                    ));
                }
                h.max_s
            }
        };
        let confidence = file.confidence.unwrap_or(ConfidenceFile {
            numerics: true,
            model: None,
        });
        let model = match confidence.model {
            None => None,
            Some(m) => {
                if !(1..=256).contains(&m.draws) {
                    return Err(format!(
                        "decision.confidence.model.draws: {} must lie in 1..=256",
                        m.draws
                    ));
                }
                if !(m.jitter > 0.0 && m.jitter <= 0.5) {
                    return Err(format!(
                        "decision.confidence.model.jitter: {} must lie in (0, 0.5]",
                        m.jitter
                    ));
                }
                Some(ModelDraws {
                    draws: m.draws,
                    jitter: m.jitter,
                })
            }
        };
        let refine_given = file.refine.is_some();
        let search_rounds = match (file.search, file.refine) {
            (Some(_), Some(_)) => {
                return Err(
                    "decision.search and decision.refine: give one (`refine` is \
                            `search`'s older name)"
                        .into(),
                )
            }
            (None, None) => None,
            (Some(r), None) | (None, Some(r)) => {
                let key = if refine_given { "refine" } else { "search" };
                if !(1..=100).contains(&r.rounds) {
                    return Err(format!(
                        "decision.{key}.rounds: {} must lie in 1..=100",
                        r.rounds
                    ));
                }
                Some(r.rounds)
            }
        };
        Ok(DecisionSpec {
            regimes,
            bounds,
            objective,
            horizon_max_s,
            margins: file.margins,
            numerics: confidence.numerics,
            model,
            search_rounds,
            structures: match &file.structures {
                None => Vec::new(),
                Some(map) => parse_structures(map, conditions, &|name, v| {
                    let mut p = base.clone();
                    p.set_numeric(name, v)?;
                    validate(&p).map(|_| ()).map_err(|e| e.to_string())
                })?,
            },
            by: match file.by {
                None => None,
                // `by` answers each structure value by value: without structures it would
                // answer nothing, silently.
                Some(axis) if file.structures.is_none() => {
                    return Err(format!(
                        "decision.by: `{axis}` gives each structure's best design along it, \
                         and there are no `structures`: add them, or drop `by`"
                    ))
                }
                Some(axis) if design_axes.iter().any(|(a, _)| *a == axis) => Some(axis),
                Some(axis) => return Err(format!("decision.by: `{axis}` is not a design axis")),
            },
        })
    }

    /// Whether a run of `p` with record `r` meets the requirements.
    pub fn meets(&self, r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> bool {
        r.is_ok()
            && self.regimes.contains(&classify(r, p, th))
            && self.bounds.iter().all(|b| b.holds(r))
    }

    /// The requirements in words: "steady; late_speed_dev_max ≤ 0.4".
    pub fn requirements_text(&self) -> String {
        let mut parts = vec![self
            .regimes
            .iter()
            .map(|r| r.name())
            .collect::<Vec<_>>()
            .join(" or ")];
        for b in &self.bounds {
            let op = if b.kind == "max" { "≤" } else { "≥" };
            parts.push(format!("{} {op} {}", b.column, b.value));
        }
        parts.join("; ")
    }
}
