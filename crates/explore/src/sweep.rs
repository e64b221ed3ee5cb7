//! A sweep: the base parameters and the axes of a grid over any numeric parameters, the full
//! grid product, which axes are operating conditions, and the questions the scenario asks of it
//! (fronts, boundaries, a refined map, a design decision). The scenario's `sweep` section, as
//! JSON, is read into it by `sweep_spec` (`Sweep::from_scenario`).
//!
//! Instance `i` of the grid is the point whose axis indices are the mixed-radix digits of `i`,
//! the last axis varying fastest.

use std::collections::BTreeMap;

use super::axis::{Axis, Role};
use super::decision::spec::DecisionSpec;
use super::horizon::{HorizonCost, HorizonSpec};
use super::instances::{run_to_horizon, Instances};
use super::refine_spec::{fine_axes, RefineSpec};
use fre_model::validate::validate;
use fre_model::{Params, Regime};

/// Sweep errors name the axis (and for a bad grid point, its values).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{origin}: the scenario has no `sweep` section")]
    /// The scenario has no `sweep` section.
    Missing {
        /// The scenario's file, for messages.
        origin: String,
    },
    #[error("{origin}: sweep: {message}")]
    /// The `sweep` section is malformed.
    Spec {
        /// The scenario's file, for messages.
        origin: String,
        /// What is wrong.
        message: String,
    },
    #[error("{origin}: sweep axis {axis} (`{param}`): {message}")]
    /// One axis is malformed.
    Axis {
        /// The scenario's file, for messages.
        origin: String,
        /// The axis's position in the `axes` list (from 0).
        axis: usize,
        /// The parameter the axis sweeps.
        param: String,
        /// What is wrong with it.
        message: String,
    },
    /// The grid's bookkeeping would not fit the memory a study may use.
    #[error("{origin}: {message}")]
    TooLarge {
        /// The scenario's file, for messages.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The caller was interrupted while the grid's points were checked
    /// (`fre_model::interrupt`).
    #[error("{origin}: interrupted while the grid's points were checked")]
    Interrupted {
        /// The scenario's file, for messages.
        origin: String,
    },
    #[error("{origin}: the grid point {point} cannot be simulated: {message}")]
    /// A grid point's parameters do not validate.
    Point {
        /// The scenario's file, for messages.
        origin: String,
        /// The point's axis values, as `kp = 0.8, kd = 0.2`.
        point: String,
        /// Why it cannot be simulated.
        message: String,
    },
}

/// The regimes that count as feasible when a scenario does not say.
pub const DEFAULT_FEASIBLE: [Regime; 1] = [Regime::Steady];
/// The narrowest boundary bracket a sweep asks for, as a share of its axis's span (see
/// [`Sweep::tolerance`]).
pub const TOLERANCE_FLOOR: f64 = 1e-9;
/// The robust knee's share tolerance when a scenario does not say.
pub const DEFAULT_ROBUST_SHARE_TOLERANCE: f64 = 0.1;

pub use super::instances::PointRun;

/// A resolved sweep: the base parameters and the axes of the grid.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The parameters every grid point starts from.
    pub base: Params,
    /// The axes; the first varies slowest in the grid's order.
    pub axes: Vec<Axis>,
    /// Default slice for maps of more than two axes: parameter → value (nearest grid value).
    pub slice: BTreeMap<String, f64>,
    /// Bisection tolerance per parameter for boundary refinement (defaults: tau0 0.01 N m,
    /// t_source 0.5 °C; other parameters 1e-3 of their axis span).
    pub boundary_tolerance: BTreeMap<String, f64>,
    /// The regimes that count as feasible (module docs).
    pub feasible: Vec<Regime>,
    /// Indices of the axes that are operating conditions, in axis order; the rest are design.
    pub conditions: Vec<usize>,
    /// The robust knee's share tolerance (module docs).
    pub robust_share_tolerance: f64,
    /// The design decision (`explore::decision`): from the `decision` section, or its defaults
    /// when the sweep names conditions; `None` for a sweep with neither.
    pub decision: Option<DecisionSpec>,
    /// The per-instance horizon (`explore::horizon`), when the sweep has one: each record is
    /// then of its own horizon, with `t_end_s` and `stop_reason` columns.
    pub horizon: Option<HorizonSpec>,
    /// The map refinement (`explore::refine`), when the sweep has one: the grid is then the
    /// coarse grid of its map's two axes.
    pub refine: Option<RefineSpec>,
}

/// The map's axes over `axes` (see [`Sweep::map_axes`]).
pub(crate) fn map_axes_of(axes: &[Axis]) -> Option<(usize, usize)> {
    let of = |name: &str| axes.iter().position(|a| a.param == name);
    match (of(Role::Source.param()), of(Role::Load.param())) {
        (Some(x), Some(y)) => Some((x, y)),
        _ if axes.len() >= 2 => Some((0, 1)),
        _ => None,
    }
}

impl Sweep {
    /// A sweep over `axes` of `base` with every other setting at its default.
    pub fn new(base: Params, axes: Vec<Axis>) -> Sweep {
        Sweep {
            base,
            axes,
            slice: BTreeMap::new(),
            boundary_tolerance: BTreeMap::new(),
            feasible: DEFAULT_FEASIBLE.to_vec(),
            conditions: Vec::new(),
            robust_share_tolerance: DEFAULT_ROBUST_SHARE_TOLERANCE,
            decision: None,
            horizon: None,
            refine: None,
        }
    }

    /// Runs `params` (points of this sweep, or off its grid) as the sweep runs its grid: by its
    /// horizon when it has one (each record of its own horizon, with the stop), else each to its
    /// `t_end` (horizon `None`).
    pub fn run_points(
        &self,
        params: &[Params],
        thresholds: &fre_model::RegimeThresholds,
        backend: &crate::backend::Backend,
    ) -> Result<(Vec<PointRun>, HorizonCost), crate::backend::BackendError> {
        run_to_horizon(self.horizon.as_ref(), params, thresholds, backend)
    }

    /// The two axes a regime map shows: t_source × tau0 when both are swept, else the first
    /// two; `None` for a one-axis sweep.
    pub fn map_axes(&self) -> Option<(usize, usize)> {
        map_axes_of(&self.axes)
    }

    /// This sweep at its refinement's finest resolution: the map's axes with every level's
    /// values inserted (`explore::refine`); the sweep itself when it has no refinement.
    pub fn fine(&self) -> Sweep {
        let mut fine = self.clone();
        if let (Some(r), Some(map)) = (&self.refine, self.map_axes()) {
            fine.axes = fine_axes(&self.axes, map, r.levels);
        }
        fine
    }

    /// The names of the feasible regimes, in order.
    pub fn feasible_names(&self) -> Vec<&'static str> {
        self.feasible.iter().map(|r| r.name()).collect()
    }

    /// Whether a run of regime `r` is feasible in this sweep.
    pub fn is_feasible(&self, r: Regime) -> bool {
        self.feasible.contains(&r)
    }

    /// Indices of the design axes (those not conditions), in axis order.
    pub fn design_axes(&self) -> Vec<usize> {
        (0..self.axes.len())
            .filter(|k| !self.conditions.contains(k))
            .collect()
    }

    /// The number of points of the sub-grid of axes `axes` (1 for none).
    pub fn count_over(&self, axes: &[usize]) -> usize {
        axes.iter().map(|&k| self.axes[k].values.len()).product()
    }

    /// The grid index of design point `d` (mixed radix over the design axes, last fastest) at
    /// condition point `c` (likewise over the condition axes).
    pub fn cell_index(&self, d: usize, c: usize) -> usize {
        let mut idx = vec![0; self.axes.len()];
        for (axes, mut i) in [(self.design_axes(), d), (self.conditions.clone(), c)] {
            for &k in axes.iter().rev() {
                let n = self.axes[k].values.len();
                idx[k] = i % n;
                i /= n;
            }
        }
        self.index_of(&idx)
    }

    /// "kp = 0.8, kd = 0.15": the values of axes `axes` at grid point `i`.
    pub fn describe_axes(&self, i: usize, axes: &[usize]) -> String {
        let values = self.values(i);
        axes.iter()
            .map(|&k| {
                format!(
                    "{} = {}",
                    self.axes[k].param,
                    fre_model::number::shown(values[k])
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Validates every grid point (cheap next to integrating it).
    pub(crate) fn check_points(&self, origin: &str) -> Result<(), SweepError> {
        for i in 0..self.len() {
            if fre_model::interrupt::requested_at(i) {
                return Err(SweepError::Interrupted {
                    origin: origin.to_string(),
                });
            }
            let p = self.point(i);
            // With a per-instance horizon, every horizon the point may run to as well.
            let checked = validate(&p).map(drop).and_then(|()| match &self.horizon {
                Some(h) => h.check(&p),
                None => Ok(()),
            });
            if let Err(e) = checked {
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

    /// Whether the grid has no point.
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
        self.describe_axes(i, &(0..self.axes.len()).collect::<Vec<_>>())
    }

    /// Position of the axis sweeping `param`.
    pub fn axis_of(&self, param: &str) -> Option<usize> {
        self.axes.iter().position(|a| a.param == param)
    }

    /// The bisection tolerance for `param` (an axis): the scenario's, else tau0 0.01 N m,
    /// t_source 0.5 °C, any other 1e-3 of its axis span; never below [`TOLERANCE_FLOOR`] of
    /// the axis span, so that a tiny tolerance cannot ask for more halvings than the axis's
    /// values mean.
    pub fn tolerance(&self, param: &str) -> f64 {
        let span = self.axis_of(param).map_or(0.0, |k| {
            let (lo, hi) = self.axes[k]
                .values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            hi - lo
        });
        let given = match (self.boundary_tolerance.get(param), Role::of(param)) {
            (Some(t), _) => *t,
            (None, Some(role)) => role.tolerance(),
            (None, None) => span * 1e-3,
        };
        given.max(span * TOLERANCE_FLOOR).max(f64::MIN_POSITIVE)
    }
}

/// A grid's instances are its points in grid order; what varies is its axes.
impl Instances for Sweep {
    fn len(&self) -> usize {
        Sweep::len(self)
    }

    fn varied(&self) -> Vec<(&str, &'static str)> {
        self.axes
            .iter()
            .map(|a| (a.param.as_str(), a.unit))
            .collect()
    }

    fn values(&self, i: usize) -> Vec<f64> {
        Sweep::values(self, i)
    }

    fn point(&self, i: usize) -> Params {
        Sweep::point(self, i)
    }

    fn horizon(&self) -> Option<&HorizonSpec> {
        self.horizon.as_ref()
    }
}
