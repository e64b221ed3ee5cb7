//! Many independent instances in parallel on the CPU (rayon), one record each, in order.

use rayon::prelude::*;

use super::integrate::integrate;
use crate::model::{Params, Precision, Real, SummaryRecord};

/// Instances per rayon task: enough work per task (each instance is thousands of steps) that
/// scheduling costs nothing, few enough that two cores stay balanced on small grids.
const INSTANCES_PER_TASK: usize = 16;

/// Runs every parameter set to its horizon in precision `R`.
pub fn run_ensemble_in<R: Real>(params: &[Params]) -> Vec<SummaryRecord> {
    params
        .par_iter()
        .with_min_len(INSTANCES_PER_TASK)
        .map(|p| integrate::<R>(p, 0, |_| {}))
        .collect()
}

/// Runs every parameter set to its horizon in the chosen precision.
pub fn run_ensemble(params: &[Params], precision: Precision) -> Vec<SummaryRecord> {
    match precision {
        Precision::F32 => run_ensemble_in::<f32>(params),
        Precision::F64 => run_ensemble_in::<f64>(params),
    }
}

/// One instance, no trace.
pub fn simulate(p: &Params, precision: Precision) -> SummaryRecord {
    match precision {
        Precision::F32 => integrate::<f32>(p, 0, |_| {}),
        Precision::F64 => integrate::<f64>(p, 0, |_| {}),
    }
}
