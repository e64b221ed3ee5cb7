//! `fre calibrate`: finds the baseline's open parameters (those the paper leaves open) by
//! scoring thousands of candidates against the paper's claims, every candidate's experiments
//! run as one batched ensemble.
//!
//! - [`config`]: the calibration file, its ranges and search plan.
//! - [`Plan::calibration`](crate::experiments::Plan::calibration): the runs one candidate
//!   needs (baseline, source and load sweeps, gain grid, capped distributions), the paper's
//!   plan on coarse grids.
//! - [`loss`]: each claim measured on those records and scored.
//! - [`search`](mod@search): a Sobol first stage, then refinement around the best.

pub mod config;
pub mod evidence;
pub mod fitted;
pub mod loss;
pub mod search;

use std::time::Instant;

use self::config::{Calibration, ModelSpace};
use self::loss::{measure, ClaimMeasures};
use self::search::{best_index, search, Evaluated};
use crate::experiments::Plan;
use fre_explore::backend::Backend;
use fre_explore::backend::BackendError;
use fre_model::{validate, Params, RegimeThresholds};

/// Candidates integrated together: ~100 runs each, so a batch is ~50 000 instances.
pub const CANDIDATES_PER_BATCH: usize = 500;

/// One model's calibration: every candidate, its measures, and the best.
pub struct Fit {
    pub space: ModelSpace,
    pub evaluated: Vec<Evaluated>,
    /// Parallel to `evaluated`; None where the candidate failed validation (a range corner
    /// that cannot be integrated stably) and was not run.
    pub measures: Vec<Option<ClaimMeasures>>,
    /// The best candidate by the priority loss (the calibration's answer).
    pub best: usize,
    pub best_params: Params,
    /// The candidate that meets the most claims, whatever their priority (ties: the lower
    /// plain loss): what the priorities trade away, for the report.
    pub best_by_count: usize,
    pub runs: usize,
    pub wall_s: f64,
}

impl Fit {
    pub fn best_measures(&self) -> &ClaimMeasures {
        self.measures[self.best]
            .as_ref()
            .expect("the best candidate was run")
    }

    /// Searched parameter values of candidate `i`.
    pub fn values(&self, i: usize) -> Vec<f64> {
        self.space
            .ranges
            .iter()
            .zip(&self.evaluated[i].unit)
            .map(|((_, r), &u)| r.at(u))
            .collect()
    }

    pub fn invalid(&self) -> usize {
        self.measures.iter().filter(|m| m.is_none()).count()
    }
}

/// Measures a batch of candidates: every valid candidate's experiments in one ensemble.
pub fn measure_candidates(
    candidates: &[Params],
    thresholds: &RegimeThresholds,
    backend: &Backend,
) -> Result<Vec<Option<ClaimMeasures>>, BackendError> {
    let plan = Plan::calibration();
    let runnable: Vec<Option<Vec<Params>>> = candidates
        .iter()
        .map(|c| {
            let runs = plan.params(c);
            runs.iter().all(|p| validate(p).is_ok()).then_some(runs)
        })
        .collect();
    let flat: Vec<Params> = runnable.iter().flatten().flatten().cloned().collect();
    let records = backend.run(&flat)?;
    let mut next = 0;
    Ok(runnable
        .iter()
        .map(|runs| {
            let runs = runs.as_ref()?;
            let span = next..next + plan.run_count();
            next += plan.run_count();
            let split = plan.split(&records[span], runs);
            Some(measure(&split, thresholds))
        })
        .collect())
}

/// Errors of a calibration: the backend's, or a search with nothing to choose from.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(
        "calibration of the {model} model: no candidate in the ranges could be integrated \
         (every one failed validation)"
    )]
    NoCandidate { model: String },
}

/// Calibrates one model space; `progress(done, total)` after each batch.
pub fn calibrate(
    cal: &Calibration,
    space: &ModelSpace,
    backend: &Backend,
    progress: impl FnMut(usize, usize),
) -> Result<Fit, CalibrateError> {
    let start = Instant::now();
    let base = &cal.baseline.params;
    let mut measures: Vec<Option<ClaimMeasures>> = Vec::new();
    let evaluated = search(
        space.ranges.len(),
        &cal.search,
        CANDIDATES_PER_BATCH,
        |batch| {
            let params: Vec<Params> = batch.iter().map(|u| space.candidate(base, u)).collect();
            let m = measure_candidates(&params, &cal.baseline.regimes, backend)?;
            let losses = m
                .iter()
                .map(|m| {
                    m.as_ref()
                        .map_or(f64::INFINITY, |m| m.priority_loss(&cal.priorities))
                })
                .collect();
            measures.extend(m);
            Ok::<_, BackendError>(losses)
        },
        progress,
    )?;
    let best = best_index(&evaluated).ok_or_else(|| CalibrateError::NoCandidate {
        model: space.model.to_string(),
    })?;
    let best_params = space.candidate(base, &evaluated[best].unit);
    let best_by_count = (0..measures.len())
        .filter_map(|i| measures[i].as_ref().map(|m| (i, m.met_count(), m.loss())))
        .max_by(|a, b| a.1.cmp(&b.1).then(b.2.total_cmp(&a.2)))
        .map_or(best, |(i, _, _)| i);
    let runs = measures.iter().flatten().count() * Plan::calibration().run_count();
    Ok(Fit {
        space: space.clone(),
        evaluated,
        measures,
        best,
        best_params,
        best_by_count,
        runs,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
