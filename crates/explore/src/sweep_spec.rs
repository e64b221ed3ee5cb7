//! The `sweep` section of a scenario file: axes over any numeric parameters, and their full
//! grid product.
//!
//! ```json
//! "sweep": {
//!   "axes": [
//!     { "param": "kp",       "linear": { "from": 0.2, "to": 1.8, "step": 0.2 } },
//!     { "param": "tau0",     "log":    { "from": 0.5, "to": 9.0, "count": 12 } },
//!     { "param": "t_source", "values": [350, 450, 550] }
//!   ],
//!   "slice": { "kp": 0.8 },
//!   "boundary_tolerance": { "tau0": 0.01, "t_source": 0.5 },
//!   "feasible": ["steady"],
//!   "conditions": ["t_source", "tau0"],
//!   "robust_share_tolerance": 0.1
//! }
//! ```
//!
//! - `feasible`: the regimes a run must land in to count as a design that works; fronts and
//!   knees are taken over feasible runs only. Default `["steady"]`: a run that misses its
//!   speed band, swings, stalls, collapses or has not settled by the horizon is not an answer.
//! - `conditions`: the axes that are operating conditions the design must survive (source
//!   temperature, load), not choices. The other axes are the design. With conditions swept,
//!   `fre sweep` also gives the knee per condition, the operating envelope and the robust
//!   front (`crate::analysis::robust`).
//! - `robust_share_tolerance`: the robust knee is chosen among the designs whose feasible share
//!   of the envelope is within this of the best share. Default 0.1 (ten percentage points):
//!   near-best coverage, without letting one lucky extra condition decide the gains.
//!
//! Read into a [`Sweep`] by [`Sweep::from_scenario`], which checks every grid point up front.

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::axis::{repeated_value, tidy, Axis};
use crate::decision::spec::DecisionSpec;
use crate::horizon::HorizonSpec;
use crate::limits::{memory_limit, MAX_AXIS_VALUES};
use crate::outcome::BYTES_PER_INSTANCE;
use crate::refine_spec::{fine_axes, RefineSpec};
use crate::sweep::{
    map_axes_of, Sweep, SweepError, DEFAULT_FEASIBLE, DEFAULT_ROBUST_SHARE_TOLERANCE,
};
use fre_model::regime::parse_regimes;
use fre_model::{Params, Scenario};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearSpec {
    from: f64,
    to: f64,
    #[serde(default)]
    step: Option<f64>,
    #[serde(default)]
    count: Option<usize>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LogSpec {
    from: f64,
    to: f64,
    count: usize,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    param: String,
    #[serde(default)]
    values: Option<Vec<f64>>,
    #[serde(default)]
    linear: Option<LinearSpec>,
    #[serde(default)]
    log: Option<LogSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepSpec {
    axes: Vec<AxisSpec>,
    #[serde(default)]
    slice: BTreeMap<String, f64>,
    #[serde(default)]
    boundary_tolerance: BTreeMap<String, f64>,
    #[serde(default)]
    feasible: Option<Vec<String>>,
    #[serde(default)]
    conditions: Vec<String>,
    #[serde(default)]
    robust_share_tolerance: Option<f64>,
    #[serde(default)]
    decision: Option<serde_json::Value>,
    #[serde(default)]
    horizon: Option<serde_json::Value>,
    #[serde(default)]
    refine: Option<serde_json::Value>,
}

fn too_many(n: f64) -> String {
    format!(
        "{n:.4e} values; an axis may have at most {MAX_AXIS_VALUES} (checked before any is made)"
    )
}

fn axis_values(a: &AxisSpec) -> Result<Vec<f64>, String> {
    let given = [a.values.is_some(), a.linear.is_some(), a.log.is_some()];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err("give exactly one of `values`, `linear` or `log`".into());
    }
    let values = if let Some(v) = &a.values {
        v.clone()
    } else if let Some(l) = &a.linear {
        match (l.step, l.count) {
            (Some(step), None) => {
                if step <= 0.0 || !step.is_finite() {
                    return Err(format!("linear step {step} must be > 0"));
                }
                if l.to < l.from {
                    return Err(format!(
                        "linear range {}..{} is empty (to < from)",
                        l.from, l.to
                    ));
                }
                let n = ((l.to - l.from) / step + 1e-9).floor() + 1.0;
                if n.is_nan() || n > MAX_AXIS_VALUES as f64 {
                    return Err(too_many(n));
                }
                (0..n as usize)
                    .map(|i| tidy(l.from + i as f64 * step))
                    .collect()
            }
            (None, Some(count)) => {
                if count < 2 {
                    return Err("linear count must be ≥ 2".into());
                }
                if count as u64 > MAX_AXIS_VALUES {
                    return Err(too_many(count as f64));
                }
                (0..count)
                    .map(|i| tidy(l.from + (l.to - l.from) * i as f64 / (count - 1) as f64))
                    .collect()
            }
            _ => return Err("linear needs exactly one of `step` or `count`".into()),
        }
    } else {
        let l = a.log.as_ref().expect("checked above");
        if !(l.from > 0.0 && l.to > 0.0) {
            return Err(format!(
                "log range needs positive ends, not {}..{}",
                l.from, l.to
            ));
        }
        if l.count < 2 {
            return Err("log count must be ≥ 2".into());
        }
        if l.count as u64 > MAX_AXIS_VALUES {
            return Err(too_many(l.count as f64));
        }
        let (a0, a1) = (l.from.ln(), l.to.ln());
        (0..l.count)
            .map(|i| tidy((a0 + (a1 - a0) * i as f64 / (l.count - 1) as f64).exp()))
            .collect()
    };
    if values.is_empty() {
        return Err("no values".into());
    }
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(format!("value {bad} is not finite"));
    }
    Ok(values)
}

/// Refuses a grid whose bookkeeping would not fit the memory a study may use
/// (`explore::limits`), before its points are validated or run.
fn check_size(origin: &str, axes: &[Axis]) -> Result<(), SweepError> {
    let points: f64 = axes.iter().map(|a| a.values.len() as f64).product();
    let limit = memory_limit();
    let need = points * BYTES_PER_INSTANCE as f64;
    // Beyond usize::MAX points the need exceeds any u64 limit, so this check covers that too.
    if let Some(why) = limit.exceeded_by(need) {
        let shape = axes
            .iter()
            .map(|a| format!("{} × {}", a.param, a.values.len()))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(SweepError::TooLarge {
            origin: origin.to_string(),
            message: format!(
                "the grid {shape} has {points:.4e} points; a sweep keeps {BYTES_PER_INSTANCE} \
                 bytes per point, {why}"
            ),
        });
    }
    Ok(())
}

impl Sweep {
    /// The sweep of `scenario`; every grid point is checked with `validate` up front, so a bad
    /// corner of the grid is an error before anything runs.
    pub fn from_scenario(scenario: &Scenario) -> Result<Sweep, SweepError> {
        let origin = scenario.origin.clone();
        let raw = scenario.sweep.clone().ok_or(SweepError::Missing {
            origin: origin.clone(),
        })?;
        let spec: SweepSpec =
            serde_path_to_error::deserialize(raw).map_err(|e| SweepError::Spec {
                origin: origin.clone(),
                message: format!("{}: {}", e.path(), e.inner()),
            })?;
        if spec.axes.is_empty() {
            return Err(SweepError::Spec {
                origin,
                message: "`axes` is empty".into(),
            });
        }
        let mut axes = Vec::new();
        for (i, a) in spec.axes.iter().enumerate() {
            let err = |message: String| SweepError::Axis {
                origin: origin.clone(),
                axis: i,
                param: a.param.clone(),
                message,
            };
            let values = axis_values(a).map_err(err)?;
            // Every value, not only the first: a whole-number parameter given 4.5 is refused
            // here, by name, rather than found when its grid point is built.
            let mut probe = scenario.params.clone();
            for &v in &values {
                probe.set_numeric(&a.param, v).map_err(err)?;
            }
            if axes.iter().any(|x: &Axis| x.param == a.param) {
                return Err(err("the parameter is swept twice".into()));
            }
            axes.push(Axis {
                param: a.param.clone(),
                unit: Params::unit_of(&a.param),
                values,
            });
        }
        for name in spec.slice.keys().chain(spec.boundary_tolerance.keys()) {
            if !axes.iter().any(|a| &a.param == name) {
                return Err(SweepError::Spec {
                    origin,
                    message: format!("`{name}` in slice/boundary_tolerance is not a sweep axis"),
                });
            }
        }
        let spec_err = |message: String| SweepError::Spec {
            origin: origin.clone(),
            message,
        };
        for (name, &tol) in &spec.boundary_tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(spec_err(format!(
                    "boundary_tolerance.{name}: {tol} must be a finite number > 0 (the width \
                     the boundary bisection stops at)"
                )));
            }
        }
        let feasible = match &spec.feasible {
            None => DEFAULT_FEASIBLE.to_vec(),
            Some(names) => parse_regimes(names).map_err(|m| spec_err(format!("feasible: {m}")))?,
        };
        let mut conditions = Vec::new();
        for name in &spec.conditions {
            let k = axes
                .iter()
                .position(|a| &a.param == name)
                .ok_or_else(|| spec_err(format!("conditions: `{name}` is not a sweep axis")))?;
            if conditions.contains(&k) {
                return Err(spec_err(format!("conditions: `{name}` is named twice")));
            }
            conditions.push(k);
        }
        conditions.sort_unstable();
        if !conditions.is_empty() && conditions.len() == axes.len() {
            return Err(spec_err(
                "conditions: every axis is a condition; at least one must be a design axis".into(),
            ));
        }
        let robust_share_tolerance = spec
            .robust_share_tolerance
            .unwrap_or(DEFAULT_ROBUST_SHARE_TOLERANCE);
        if !(0.0..=1.0).contains(&robust_share_tolerance) {
            return Err(spec_err(format!(
                "robust_share_tolerance: {robust_share_tolerance} must lie in [0, 1] (a share)"
            )));
        }
        let horizon = match &spec.horizon {
            None => None,
            Some(v) => Some(
                HorizonSpec::parse(
                    v,
                    scenario.params.dt,
                    axes.iter().any(|a| a.param == "t_end"),
                )
                .map_err(spec_err)?,
            ),
        };
        let refine = match &spec.refine {
            None => None,
            Some(v) => {
                let r = RefineSpec::parse(v).map_err(spec_err)?;
                let Some((x, y)) = map_axes_of(&axes) else {
                    return Err(spec_err(
                        "refine: a map needs two axes, and the sweep has one".into(),
                    ));
                };
                for k in [x, y] {
                    if axes[k].values.len() < 2 {
                        return Err(spec_err(format!(
                            "refine: the map's axis `{}` has one value; refining needs at least \
                             two (the coarse grid's cells)",
                            axes[k].param
                        )));
                    }
                }
                if spec.decision.is_some() {
                    return Err(spec_err(
                        "refine: a decision scores every design at every condition of the full \
                         grid, and a refined map runs only where the map changes: give one or \
                         the other"
                            .into(),
                    ));
                }
                let fine = fine_axes(&axes, (x, y), r.levels);
                check_size(&format!("{origin}: sweep.refine's finest grid"), &fine)?;
                let mut probe = scenario.params.clone();
                for k in [x, y] {
                    for &v in &fine[k].values {
                        probe.set_numeric(&fine[k].param, v).map_err(|e| {
                            spec_err(format!(
                                "refine: the finest grid puts `{}` at {v}, which it cannot \
                                 take ({e}); refine over other axes",
                                fine[k].param
                            ))
                        })?;
                    }
                }
                Some(r)
            }
        };
        let decision = if refine.is_some() {
            // A refined sweep's study is its maps (module docs of `explore::refine`).
            None
        } else if spec.decision.is_some() || !conditions.is_empty() {
            // A repeated value would make two identical designs (tied, both "recommended") or
            // weigh one condition twice in every share and regret.
            for a in &axes {
                if let Some(v) = repeated_value(&a.values) {
                    return Err(spec_err(format!(
                        "axes: `{}` takes the value {} more than once; a decision's designs and \
                         conditions must be distinct (−0 and 0 are one value)",
                        a.param,
                        fre_model::number::shown(v)
                    )));
                }
            }
            let design_axes: Vec<(&str, &[f64])> = axes
                .iter()
                .enumerate()
                .filter(|(k, _)| !conditions.contains(k))
                .map(|(_, a)| (a.param.as_str(), a.values.as_slice()))
                .collect();
            let condition_axes: Vec<&str> =
                conditions.iter().map(|&k| axes[k].param.as_str()).collect();
            Some(
                DecisionSpec::parse(
                    spec.decision.as_ref(),
                    &feasible,
                    &scenario.params,
                    &design_axes,
                    &condition_axes,
                )
                .map_err(spec_err)?,
            )
        } else {
            None
        };
        if horizon.is_some() && decision.is_some() {
            // The decision runs each cell until it settles itself (`decision.horizon`), from
            // the sweep's t_end; a per-instance horizon as well would give its cells records
            // of two horizons.
            let (with, drop) = if spec.decision.is_some() {
                ("a decision (sweep.decision)", "the decision")
            } else {
                (
                    "operating conditions (sweep.conditions, which make a decision)",
                    "the conditions",
                )
            };
            return Err(spec_err(format!(
                "horizon: a sweep with {with} runs each cell until it settles itself, up to \
                 decision.horizon.max_s; give that instead of sweep.horizon, or drop {drop}"
            )));
        }
        check_size(&origin, &axes)?;
        let sweep = Sweep {
            base: scenario.params.clone(),
            axes,
            slice: spec.slice,
            boundary_tolerance: spec.boundary_tolerance,
            feasible,
            conditions,
            robust_share_tolerance,
            decision,
            horizon,
            refine,
        };
        sweep.check_points(&origin)?;
        Ok(sweep)
    }
}
