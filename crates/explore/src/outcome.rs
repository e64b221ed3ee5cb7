//! What a sweep leaves for the analysis ([`SweepOutcome`]): per instance its regime, its
//! predicates and its (E_ctrl, ε_ω) pair, the running fronts, a one-axis sweep's curve, and
//! what a per-instance horizon cost; and the bytes it keeps per instance, which the size check
//! of a grid (`limits`) is made from before anything runs.

use super::horizon::{Horizon, HorizonCost};
use crate::analysis::pareto::FrontPoint;
use crate::decision::cells::DecisionCell;
use crate::decision::scores::CellOutcome;
use fre_model::{Predicates, Regime};

/// Bytes the sweep keeps per instance until the analysis has run: its regime, predicates and
/// (E_ctrl, ε_ω) pair, and on a one-axis sweep its curve point (`CurvePoint`), doubled for
/// the analyses' own working copies (fronts, per-condition tables, boundary columns).
pub const BYTES_PER_INSTANCE: u64 = 2
    * (std::mem::size_of::<Regime>()
        + std::mem::size_of::<Predicates>()
        + std::mem::size_of::<(f64, f64)>()
        + std::mem::size_of::<CurvePoint>()) as u64;

/// One point of a one-axis sweep's curves.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct CurvePoint {
    pub value: f64,
    pub f_em: f64,
    pub eta_load: f64,
    /// Settled efficiency over the final quarter, net of the flywheel's energy change.
    pub eta_settled: f64,
    /// Final-quarter mean speed minus ω_target, rad/s.
    pub speed_error: f64,
    pub regime: Regime,
}

/// What a sweep leaves for the analysis.
pub struct SweepOutcome {
    pub regimes: Vec<Regime>,
    pub predicates: Vec<Predicates>,
    /// (E_ctrl, ε_ω) of every instance (non-finite for a failed run).
    pub objectives: Vec<(f64, f64)>,
    /// The Pareto front of the feasible runs (`Sweep::feasible`).
    pub front: Vec<FrontPoint>,
    /// The Pareto front of every run that ran to the end, feasible or not: for comparison only.
    pub front_unfiltered: Vec<FrontPoint>,
    pub curve: Vec<CurvePoint>,
    /// Whether each instance settled by its horizon (`model::settled`).
    pub settled: Vec<bool>,
    /// With a decision: each instance's cell as the decision reads it (`explore::decision`).
    pub decision_cells: Vec<CellOutcome>,
    /// With a sweep horizon: what the runs cost and why they stopped.
    pub horizon: Option<HorizonOutcome>,
    /// With a decision that runs unsettled cells longer: each grid cell the grid's own run
    /// continued past the sweep's horizon (`horizon::run_past_first`), as the decision reads
    /// it; `None` where the run did not (a settled cell, or a chunk taken from a journal or a
    /// shard). Empty without such a decision.
    pub continued: Vec<Option<DecisionCell>>,
    /// What continuing them cost beyond the sweep's horizon.
    pub continued_cost: ContinuedCost,
    pub seconds: f64,
}

/// The work of a grid's run past the sweep's horizon (`horizon::run_past_first`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContinuedCost {
    /// Cells that went on past the sweep's horizon.
    pub runs: usize,
    /// Their instance-steps beyond it.
    pub instance_steps: u64,
    /// The share of the runs' wall time those instance-steps are of all they ran (the rounds
    /// past the first horizon run inside the same call).
    pub seconds: f64,
}

/// What a sweep with a per-instance horizon ran: its cost beside the fixed horizon at its
/// maximum, and how many records stopped for each reason and at each horizon.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct HorizonOutcome {
    pub cost: HorizonCost,
    /// The instance-steps of every instance run to the maximum once.
    pub fixed_at_max_instance_steps: u64,
    pub stops: std::collections::BTreeMap<&'static str, usize>,
    /// Records by their horizon, s → count.
    pub by_horizon: std::collections::BTreeMap<String, usize>,
}

impl HorizonOutcome {
    /// Counts records with these horizons by their stop reason and by their horizon.
    pub fn count<'a>(&mut self, horizons: impl IntoIterator<Item = &'a Horizon>) {
        for &(t, stop) in horizons {
            *self.stops.entry(stop.name()).or_default() += 1;
            *self.by_horizon.entry(format!("{t}")).or_default() += 1;
        }
    }
}
