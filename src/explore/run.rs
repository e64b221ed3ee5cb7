//! Runs a sweep's grid chunk by chunk on a backend, with a progress bar, handing each chunk's
//! records to a sink (the streaming CSV writer) and keeping only what the analysis needs: one
//! regime byte and one (E_ctrl, ε_ω) pair per instance, the running Pareto front, and for
//! one-axis sweeps the curve metrics. Memory is bounded by the chunk plus ~9 bytes per instance.

use std::time::Instant;

use super::sweep::Sweep;
use crate::analysis::pareto::{FrontPoint, RunningFront};
use crate::backend::Backend;
use crate::gpu::GpuError;
use crate::model::{classify, Params, Regime, RegimeThresholds, SummaryRecord};
use crate::report::progress::progress_bar;

/// Instances per chunk: large enough to keep every core (or a GPU) busy, small enough that a
/// chunk's records stay a few tens of MB.
pub const SWEEP_CHUNK: usize = 1 << 16;

/// One point of a one-axis sweep's curves.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct CurvePoint {
    pub value: f64,
    pub f_em: f64,
    pub eta_load: f64,
    /// Final-quarter mean speed minus ω_target, rad/s.
    pub speed_error: f64,
    pub regime: Regime,
}

/// What a sweep leaves for the analysis.
pub struct SweepOutcome {
    pub regimes: Vec<Regime>,
    /// (E_ctrl, ε_ω) of every instance, f32 (for the scatter of every run).
    pub objectives: Vec<(f32, f32)>,
    pub front: Vec<FrontPoint>,
    pub curve: Vec<CurvePoint>,
    pub seconds: f64,
}

/// What the sink sees of one chunk: where it starts in the grid, its parameters, records and
/// regimes.
pub struct Chunk<'a> {
    pub start: usize,
    pub params: &'a [Params],
    pub records: &'a [SummaryRecord],
    pub regimes: &'a [Regime],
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
    show_progress: bool,
    mut sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<SweepOutcome, RunError> {
    let n = sweep.len();
    let bar = progress_bar(n, "instances", show_progress);
    let t0 = Instant::now();
    let mut regimes = Vec::with_capacity(n);
    let mut objectives = Vec::with_capacity(n);
    let mut front = RunningFront::default();
    let mut curve = Vec::new();
    let one_axis = sweep.axes.len() == 1;
    let mut start = 0;
    while start < n {
        let end = (start + SWEEP_CHUNK).min(n);
        let params: Vec<Params> = (start..end).map(|i| sweep.point(i)).collect();
        let records = backend.run(&params)?;
        let chunk_regimes: Vec<Regime> = records
            .iter()
            .zip(&params)
            .map(|(r, p)| classify(r, p, thresholds))
            .collect();
        front.add(&FrontPoint::of_records(&records, start));
        objectives.extend(records.iter().map(|r| (r.e_em as f32, r.eps_omega as f32)));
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
                        speed_error: r.omega_mean - p.omega_target,
                        regime,
                    }),
            );
        }
        sink(Chunk {
            start,
            params: &params,
            records: &records,
            regimes: &chunk_regimes,
        })?;
        regimes.extend(chunk_regimes);
        bar.set_position(end as u64);
        start = end;
    }
    bar.finish_and_clear();
    Ok(SweepOutcome {
        regimes,
        objectives,
        front: front.front().to_vec(),
        curve,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
