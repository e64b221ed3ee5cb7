//! The experiments one calibration candidate needs, on coarse grids: the baseline run (10.1,
//! 6.4), a source sweep (10.2), a load sweep (10.3), the 9 × 8 gain grid (10.4) and the two
//! capped distributions (7.2). Every candidate's experiments go into one ensemble with every
//! other candidate's of the batch; [`CandidateRuns`] hands each experiment's records back.
//!
//! The grids are coarser than `fre reproduce`'s (25 °C instead of 10 °C, 0.5 N m instead of
//! 0.25 N m, no bisection) so that a candidate costs ~100 runs; the claims table's measures read
//! them ([`CandidateRuns::claim_records`]).

use crate::claim_records::{ClaimRecords, OffGrid, Run, Scan};
use fre_model::{Distribution, Params, RegimeThresholds, SummaryRecord};

/// 10.2: source temperatures, °C. 350–450 holds four points, 450–700 five.
pub const SOURCE_TEMPERATURES: [f64; 12] = [
    275.0, 300.0, 325.0, 350.0, 375.0, 400.0, 425.0, 450.0, 500.0, 550.0, 600.0, 700.0,
];
/// 10.3: constant loads, N m; 0.5–3 holds six points, 3–6 four.
pub const LOADS: [f64; 15] = [
    0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0,
];
/// 10.4: the paper's gain axes, Kp 0.2..1.8 by 0.2 (9 values) and Kd 0..0.35 by 0.05 (8).
pub fn gain_axes() -> (Vec<f64>, Vec<f64>) {
    (
        (0..9).map(|i| round9(0.2 + 0.2 * i as f64)).collect(),
        (0..8).map(|j| round9(0.05 * j as f64)).collect(),
    )
}

/// The 9 × 8 grid of [`gain_axes`], Kd varying fastest (the order of a sweep's grid).
pub fn gain_grid() -> Vec<(f64, f64)> {
    let (kp, kd) = gain_axes();
    kp.iter()
        .flat_map(|&p| kd.iter().map(move |&d| (p, d)))
        .collect()
}

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// 7.2: the per-coil cap as a fraction of τ_EM^max (one third, as in `fre reproduce`).
pub const COIL_CAP_FRACTION: f64 = 1.0 / 3.0;

/// Runs per candidate: baseline, sources, loads, gains, two capped distributions.
pub const RUNS_PER_CANDIDATE: usize = 1 + SOURCE_TEMPERATURES.len() + LOADS.len() + 72 + 2;

/// Every run of one candidate, in the order [`CandidateRuns::split`] expects.
pub fn experiment_params(candidate: &Params) -> Vec<Params> {
    let mut runs = Vec::with_capacity(RUNS_PER_CANDIDATE);
    runs.push(candidate.clone());
    // As in `fre reproduce`: across sources the core starts with the walls, not at the
    // baseline's settled core temperature.
    runs.extend(SOURCE_TEMPERATURES.iter().map(|&t| Params {
        t_source: t,
        t_core0: None,
        ..candidate.clone()
    }));
    runs.extend(LOADS.iter().map(|&tau0| Params {
        tau0,
        ..candidate.clone()
    }));
    runs.extend(gain_grid().into_iter().map(|(kp, kd)| Params {
        kp,
        kd,
        ..candidate.clone()
    }));
    let cap = candidate.tau_em_max * COIL_CAP_FRACTION;
    for d in [Distribution::Slope, Distribution::Proportional] {
        runs.push(Params {
            distribution: d,
            tau_coil_max: Some(cap),
            ..candidate.clone()
        });
    }
    runs
}

/// One candidate's records, by experiment.
pub struct CandidateRuns<'a> {
    pub baseline: &'a SummaryRecord,
    pub baseline_params: &'a Params,
    /// Parallel to [`SOURCE_TEMPERATURES`], with their parameters (for the classifier).
    pub source: (&'a [SummaryRecord], &'a [Params]),
    pub load: (&'a [SummaryRecord], &'a [Params]),
    /// Parallel to [`gain_grid`].
    pub gains: (&'a [SummaryRecord], &'a [Params]),
    pub capped_slope: &'a SummaryRecord,
    pub capped_proportional: &'a SummaryRecord,
}

impl<'a> CandidateRuns<'a> {
    /// Splits the records (and parameters) of [`experiment_params`] by experiment.
    pub fn split(records: &'a [SummaryRecord], params: &'a [Params]) -> Self {
        assert_eq!(records.len(), RUNS_PER_CANDIDATE);
        assert_eq!(params.len(), RUNS_PER_CANDIDATE);
        let s0 = 1;
        let l0 = s0 + SOURCE_TEMPERATURES.len();
        let g0 = l0 + LOADS.len();
        let c0 = g0 + 72;
        CandidateRuns {
            baseline: &records[0],
            baseline_params: &params[0],
            source: (&records[s0..l0], &params[s0..l0]),
            load: (&records[l0..g0], &params[l0..g0]),
            gains: (&records[g0..c0], &params[g0..c0]),
            capped_slope: &records[c0],
            capped_proportional: &records[c0 + 1],
        }
    }

    /// The records as the claims table measures them: no bisection, no controller sweeps, and
    /// boundaries off the coarse grids extended ([`OffGrid::Extended`]).
    pub fn claim_records(&self, th: &RegimeThresholds) -> ClaimRecords<'a> {
        let (source, source_params) = self.source;
        let (load, load_params) = self.load;
        let (gains, gain_params) = self.gains;
        ClaimRecords {
            baseline: Run::new(self.baseline, self.baseline_params, th),
            source: Scan::new(SOURCE_TEMPERATURES.to_vec(), source, source_params, th),
            load: Scan::new(LOADS.to_vec(), load, load_params, th),
            stall_bisected: None,
            gains: Scan::new(gain_grid(), gains, gain_params, th),
            capped: [self.capped_slope, self.capped_proportional],
            off_grid: OffGrid::Extended,
            controller: None,
        }
    }
}
