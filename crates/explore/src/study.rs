//! One study: a sweep's grid run on a backend (`run::run_sweep`), then every analysis of its
//! records: the feasible Pareto front and knee (beside the unfiltered front's, for comparison),
//! the regime counts and the share of settled runs, the boundaries, and, when the sweep names
//! operating conditions, the knee per condition, the envelope and the robust front. The CLI
//! only parses, calls [`run_study`] and prints; `report` writes the products.

use std::collections::BTreeMap;

use super::boundaries::{find_boundaries, Boundaries};
use super::decision::{decide, Decision, DecisionInput};
use super::outcome::SweepOutcome;
use super::run::{run_sweep, run_sweep_resuming, Chunk, Journaled, RunError};
use super::sweep::Sweep;
use crate::analysis::pareto::{knee, FrontPoint};
use crate::analysis::pareto::{knee_verdict, KneeVerdict};
use crate::analysis::robust::{analyse, Cells, Robust};
use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::{Regime, RegimeThresholds};

/// What a study found.
pub struct Study {
    /// The sweep's records, predicates, regimes, objectives and fronts.
    pub outcome: SweepOutcome,
    /// The knee of the feasible front; `None` when no run is feasible.
    pub knee: Option<FrontPoint>,
    /// The knee of the front of every run, feasible or not.
    pub knee_unfiltered: Option<FrontPoint>,
    /// Runs per regime.
    pub counts: BTreeMap<Regime, usize>,
    /// Runs that are feasible.
    pub feasible_runs: usize,
    /// Share of the grid's runs that settled by the horizon (ran to the end, not transient).
    pub settled_share: f64,
    /// The stall, underspeed and collapse boundaries, bisected on their predicates.
    pub boundaries: Boundaries,
    /// With condition axes: the per-condition knees, envelope and robust front.
    pub robust: Option<Robust>,
    /// The verdict on the feasible front's knee: distinct, or the set to choose from.
    pub knee_verdict: Option<KneeVerdict>,
    /// The design decision (`explore::decision`), when the sweep has one.
    pub decision: Option<Decision>,
}

impl Study {
    /// Why there is no knee, in words, when there is none.
    pub fn no_knee_reason(&self, sweep: &Sweep) -> Option<String> {
        self.knee.is_none().then(|| {
            format!(
                "no knee: none of the {} runs is feasible (feasible regimes: {})",
                sweep.len(),
                sweep.feasible_names().join(", ")
            )
        })
    }
}

/// Runs the study of `sweep`. `sink` sees every chunk as it completes (the records writer and
/// any progress display); `slice` is the index of every axis for the boundaries.
pub fn run_study(
    sweep: &Sweep,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
    sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<Study, RunError> {
    let outcome = run_sweep(sweep, thresholds, backend, sink)?;
    Ok(analyse_outcome(sweep, thresholds, backend, slice, outcome)?)
}

/// As [`run_study`] in chunks of `chunk`, taking the chunks `journaled` has instead of running
/// them: a sweep resumed from its journal.
pub fn run_study_resuming(
    sweep: &Sweep,
    chunk: usize,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
    journaled: impl Journaled,
    sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<Study, RunError> {
    let outcome = run_sweep_resuming(sweep, chunk, thresholds, backend, journaled, sink)?;
    Ok(analyse_outcome(sweep, thresholds, backend, slice, outcome)?)
}

/// Every analysis of a sweep's outcome: what [`run_study`] does once the grid has run, and
/// what `fre merge` does once its shards' records are read back. The boundary bisection runs
/// its extra instances on `backend`.
pub fn analyse_outcome(
    sweep: &Sweep,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
    outcome: SweepOutcome,
) -> Result<Study, BackendError> {
    let mut counts = BTreeMap::new();
    for &r in &outcome.regimes {
        *counts.entry(r).or_default() += 1;
    }
    let feasible_runs = outcome
        .regimes
        .iter()
        .filter(|&&r| sweep.is_feasible(r))
        .count();
    // Settled: the speed's transient test and the walls' drift (`model::settled`).
    let settled = outcome.settled.iter().filter(|&&s| s).count();
    let boundaries = find_boundaries(sweep, &outcome.predicates, thresholds, backend, slice)?;
    let robust = (!sweep.conditions.is_empty()).then(|| {
        let design_axes = sweep.design_axes();
        let index = |d: usize, c: usize| sweep.cell_index(d, c);
        let feasible = |i: usize| sweep.is_feasible(outcome.regimes[i]);
        analyse(
            &Cells {
                designs: sweep.count_over(&design_axes),
                conditions: sweep.count_over(&sweep.conditions),
                index: &index,
                feasible: &feasible,
                objectives: &outcome.objectives,
            },
            sweep.robust_share_tolerance,
        )
    });
    let decision = match &sweep.decision {
        Some(spec) => Some(decide(&DecisionInput {
            sweep,
            spec,
            thresholds,
            backend,
            cells: &outcome.decision_cells,
            settled: &outcome.settled,
            continued: &outcome.continued,
            continued_cost: outcome.continued_cost,
        })?),
        None => None,
    };
    Ok(Study {
        knee_verdict: knee_verdict(&outcome.front),
        decision,
        knee: knee(&outcome.front),
        knee_unfiltered: knee(&outcome.front_unfiltered),
        counts,
        feasible_runs,
        settled_share: settled as f64 / sweep.len().max(1) as f64,
        boundaries,
        robust,
        outcome,
    })
}
