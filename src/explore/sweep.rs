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
//!   "boundary_tolerance": { "tau0": 0.01, "t_source": 0.5 }
//! }
//! ```
//!
//! Instance `i` of the grid is the point whose axis indices are the mixed-radix digits of `i`,
//! the last axis varying fastest.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::model::validate::validate;
use crate::model::{Params, Scenario};

/// Sweep errors name the axis (and for a bad grid point, its values).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{origin}: the scenario has no `sweep` section")]
    Missing { origin: String },
    #[error("{origin}: sweep: {message}")]
    Spec { origin: String, message: String },
    #[error("{origin}: sweep axis {axis} (`{param}`): {message}")]
    Axis {
        origin: String,
        axis: usize,
        param: String,
        message: String,
    },
    #[error("{origin}: the grid point {point} cannot be simulated: {message}")]
    Point {
        origin: String,
        point: String,
        message: String,
    },
}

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
}

/// One axis: a parameter and its values, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Axis {
    pub param: String,
    pub unit: &'static str,
    pub values: Vec<f64>,
}

impl Axis {
    /// "kp (–)", "tau0 (N m)": how plots and CSV headers name the axis.
    pub fn label(&self) -> String {
        format!("{} ({})", self.param, self.unit)
    }

    /// The index of the value nearest to `x`.
    pub fn nearest(&self, x: f64) -> usize {
        let mut best = 0;
        for (i, v) in self.values.iter().enumerate() {
            if (v - x).abs() < (self.values[best] - x).abs() {
                best = i;
            }
        }
        best
    }
}

/// A resolved sweep: the base parameters and the axes of the grid.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub base: Params,
    pub axes: Vec<Axis>,
    /// Default slice for maps of more than two axes: parameter → value (nearest grid value).
    pub slice: BTreeMap<String, f64>,
    /// Bisection tolerance per parameter for boundary refinement (defaults: tau0 0.01 N m,
    /// t_source 0.5 °C; other parameters 1e-3 of their axis span).
    pub boundary_tolerance: BTreeMap<String, f64>,
}

/// Rounds away the float noise of `from + i·step` (0.1·3 = 0.30000000000000004) so that axis
/// values print and compare as the user wrote them.
fn tidy(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if (r - x).abs() <= 1e-12 * x.abs().max(1.0) {
        r
    } else {
        x
    }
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
                let n = ((l.to - l.from) / step + 1e-9).floor() as usize + 1;
                (0..n).map(|i| tidy(l.from + i as f64 * step)).collect()
            }
            (None, Some(count)) => {
                if count < 2 {
                    return Err("linear count must be ≥ 2".into());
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
            let mut probe = scenario.params.clone();
            probe.set_numeric(&a.param, values[0]).map_err(err)?;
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
        let sweep = Sweep {
            base: scenario.params.clone(),
            axes,
            slice: spec.slice,
            boundary_tolerance: spec.boundary_tolerance,
        };
        sweep.check_points(&origin)?;
        Ok(sweep)
    }

    /// Validates every grid point (cheap next to integrating it).
    fn check_points(&self, origin: &str) -> Result<(), SweepError> {
        for i in 0..self.len() {
            let p = self.point(i);
            if let Err(e) = validate(&p) {
                return Err(SweepError::Point {
                    origin: origin.to_string(),
                    point: self.describe(i),
                    message: e.to_string(),
                });
            }
        }
        Ok(())
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The axis indices of grid point `i` (last axis fastest).
    pub fn indices(&self, mut i: usize) -> Vec<usize> {
        let mut idx = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            idx[k] = i % a.values.len();
            i /= a.values.len();
        }
        idx
    }

    /// The grid point with axis indices `idx`.
    pub fn index_of(&self, idx: &[usize]) -> usize {
        idx.iter()
            .zip(&self.axes)
            .fold(0, |acc, (&j, a)| acc * a.values.len() + j)
    }

    /// The axis values of grid point `i`.
    pub fn values(&self, i: usize) -> Vec<f64> {
        self.indices(i)
            .iter()
            .zip(&self.axes)
            .map(|(&j, a)| a.values[j])
            .collect()
    }

    /// The parameters of grid point `i`.
    pub fn point(&self, i: usize) -> Params {
        self.with_values(&self.values(i))
    }

    /// The base parameters with the axes set to `values` (one per axis).
    pub fn with_values(&self, values: &[f64]) -> Params {
        let mut p = self.base.clone();
        for (a, &v) in self.axes.iter().zip(values) {
            p.set_numeric(&a.param, v)
                .expect("axis parameters were checked");
        }
        p
    }

    /// "kp = 0.8, kd = 0.15": grid point `i` for messages.
    pub fn describe(&self, i: usize) -> String {
        self.axes
            .iter()
            .zip(self.values(i))
            .map(|(a, v)| format!("{} = {v}", a.param))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Position of the axis sweeping `param`.
    pub fn axis_of(&self, param: &str) -> Option<usize> {
        self.axes.iter().position(|a| a.param == param)
    }

    /// The bisection tolerance for `param`.
    pub fn tolerance(&self, param: &str) -> f64 {
        if let Some(t) = self.boundary_tolerance.get(param) {
            return *t;
        }
        match param {
            "tau0" => 0.01,
            "t_source" => 0.5,
            _ => {
                let a = &self.axes[self.axis_of(param).expect("an axis")];
                let (lo, hi) = a
                    .values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                        (l.min(v), h.max(v))
                    });
                ((hi - lo) * 1e-3).max(f64::MIN_POSITIVE)
            }
        }
    }
}
