//! Runs a sweep's grid chunk by chunk on a backend, handing each chunk's records to a sink (the
//! streaming CSV writer, and whatever progress display the caller keeps) and keeping only what
//! the analysis needs: per instance its regime, its predicates and its (E_ctrl, ε_ω) pair; the
//! running Pareto fronts (over the feasible runs, and over every run for comparison); and for
//! one-axis sweeps the curve metrics. Memory is bounded by the chunk plus ~25 bytes per
//! instance.

use std::time::Instant;

use super::sweep::Sweep;
use crate::analysis::pareto::{FrontPoint, RunningFront};
use crate::backend::Backend;
use crate::gpu::GpuError;
use crate::model::{predicates, Params, Predicates, Regime, RegimeThresholds, SummaryRecord};

/// Instances per chunk: large enough to keep every core (or a GPU) busy, small enough that a
/// chunk's records stay a few tens of MB.
pub const SWEEP_CHUNK: usize = 1 << 16;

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
    pub seconds: f64,
}

/// What the sink sees of one chunk: where it starts in the grid, its parameters, records and
/// predicates (the regime of each is `Predicates::regime`).
pub struct Chunk<'a> {
    pub start: usize,
    pub params: &'a [Params],
    pub records: &'a [SummaryRecord],
    pub predicates: &'a [Predicates],
}

/// Errors of a sweep run: the backend's, or the sink's (writing records).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Backend(#[from] GpuError),
    #[error(transparent)]
    Sink(#[from] anyhow::Error),
}

/// Runs every grid point of `sweep`.
pub fn run_sweep(
    sweep: &Sweep,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    mut sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<SweepOutcome, RunError> {
    let n = sweep.len();
    let t0 = Instant::now();
    let mut regimes = Vec::with_capacity(n);
    let mut preds = Vec::with_capacity(n);
    let mut objectives = Vec::with_capacity(n);
    let mut front = RunningFront::default();
    let mut front_unfiltered = RunningFront::default();
    let mut curve = Vec::new();
    let one_axis = sweep.axes.len() == 1;
    let mut start = 0;
    while start < n {
        let end = (start + SWEEP_CHUNK).min(n);
        let params: Vec<Params> = (start..end).map(|i| sweep.point(i)).collect();
        let records = backend.run(&params)?;
        let chunk_preds: Vec<Predicates> = records
            .iter()
            .zip(&params)
            .map(|(r, p)| predicates(r, p, thresholds))
            .collect();
        let chunk_regimes: Vec<Regime> = chunk_preds.iter().map(Predicates::regime).collect();
        let points = FrontPoint::of_records(&records, start);
        let feasible: Vec<FrontPoint> = points
            .iter()
            .filter(|q| sweep.is_feasible(chunk_regimes[q.index - start]))
            .copied()
            .collect();
        front.add(&feasible);
        front_unfiltered.add(&points);
        objectives.extend(records.iter().map(|r| {
            if r.is_ok() {
                (r.e_em, r.eps_omega)
            } else {
                (f64::NAN, f64::NAN)
            }
        }));
        if one_axis {
            curve.extend(
                records
                    .iter()
                    .zip(&params)
                    .zip(&chunk_regimes)
                    .enumerate()
                    .map(|(k, ((r, p), &regime))| CurvePoint {
                        value: sweep.values(start + k)[0],
                        f_em: r.f_em(),
                        eta_load: r.eta_load(),
                        eta_settled: r.eta_settled(),
                        speed_error: r.omega_mean - p.omega_target,
                        regime,
                    }),
            );
        }
        sink(Chunk {
            start,
            params: &params,
            records: &records,
            predicates: &chunk_preds,
        })?;
        regimes.extend(chunk_regimes);
        preds.extend(chunk_preds);
        start = end;
    }
    Ok(SweepOutcome {
        regimes,
        predicates: preds,
        objectives,
        front: front.front().to_vec(),
        front_unfiltered: front_unfiltered.front().to_vec(),
        curve,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
