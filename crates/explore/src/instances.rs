//! What a run of many instances needs of where its instances come from, whether a sweep's grid
//! ([`Sweep`](crate::sweep::Sweep)) or a list of points ([`PointSet`](crate::points::PointSet):
//! a design-of-experiments sample, an optimiser's batch): how many, each one's parameters, the
//! parameters that vary from one to the next (the records table's parameter columns) and how
//! far each runs. The chunk loop (`run`), the journal, the shards and the records files are
//! written against this, once for both.

use super::backend::{Backend, BackendError};
use super::horizon::{HorizonCost, HorizonSpec, StopReason};
use crate::analysis::pareto::Effort;
use fre_model::{Params, RegimeThresholds, SummaryRecord};

/// One point's record as it ran, and its horizon and stop where it ran by one.
pub type PointRun = (SummaryRecord, Option<(f64, StopReason)>);

/// Instances `0..len()` of a study, each a point of its design space (module docs).
pub trait Instances: Sync {
    /// How many instances.
    fn len(&self) -> usize;

    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The parameters that vary from instance to instance, by name, with their units: a grid's
    /// axes, a point list's columns.
    fn varied(&self) -> Vec<(&str, &'static str)>;

    /// Instance `i`'s values of [`varied`](Self::varied), in that order.
    fn values(&self, i: usize) -> Vec<f64>;

    /// Instance `i`'s parameters.
    fn point(&self, i: usize) -> Params;

    /// The per-instance horizon (`explore::horizon`), when every record is of its own.
    fn horizon(&self) -> Option<&HorizonSpec>;

    /// The effort their fronts rank by: energy where every record runs one horizon, power
    /// where a per-instance horizon (until settled) or a varied `t_end` makes them differ.
    fn effort(&self) -> Effort {
        let varied: Vec<&str> = self.varied().into_iter().map(|(name, _)| name).collect();
        effort_of(self.horizon(), &varied)
    }

    /// Runs `params` as these instances run: by the horizon when there is one (each record of
    /// its own horizon, with the stop), else each to its `t_end`.
    fn run_points(
        &self,
        params: &[Params],
        thresholds: &RegimeThresholds,
        backend: &Backend,
    ) -> Result<(Vec<PointRun>, HorizonCost), BackendError> {
        run_to_horizon(self.horizon(), params, thresholds, backend)
    }
}

/// The effort a study's fronts rank by, from its horizon and the parameters it varies:
/// energy where every record runs one horizon, power where a per-instance horizon (until
/// settled) or a varied `t_end` makes them differ.
pub fn effort_of(horizon: Option<&HorizonSpec>, varied: &[&str]) -> Effort {
    let per_instance = horizon.is_some_and(|h| h.until != "horizon");
    Effort::for_horizons(!(per_instance || varied.contains(&"t_end")))
}

/// Runs `params` by `horizon` when there is one, else each to its own `t_end`.
pub fn run_to_horizon(
    horizon: Option<&HorizonSpec>,
    params: &[Params],
    thresholds: &RegimeThresholds,
    backend: &Backend,
) -> Result<(Vec<PointRun>, HorizonCost), BackendError> {
    match horizon {
        None => {
            let cost = HorizonCost {
                rounds: 1,
                runs: params.len(),
                instance_steps: params.iter().map(|p| p.n_steps() as u64).sum(),
            };
            Ok((
                backend
                    .run(params)?
                    .into_iter()
                    .map(|r| (r, None))
                    .collect(),
                cost,
            ))
        }
        Some(h) => {
            let (ext, cost) = h.run(params, thresholds, backend)?;
            Ok((
                ext.into_iter()
                    .map(|e| (e.record, Some((e.t_end_s, e.stop))))
                    .collect(),
                cost,
            ))
        }
    }
}
