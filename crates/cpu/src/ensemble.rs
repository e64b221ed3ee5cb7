//! Many independent instances on the CPU: packed into batches of one shape (chamber count and
//! step grid) as wide as the SIMD path's, the batches spread over the cores by rayon; records
//! in input order.

use rayon::prelude::*;

use super::simd::SimdPath;
use fre_model::batches::{batches_by, in_input_order};
use fre_model::engine::Shape;
use fre_model::interrupt;
use fre_model::{Params, Precision, SummaryRecord};

/// Runs every parameter set to its horizon in `precision` on SIMD path `path` (which must be
/// available: [`SimdPath::available`]).
pub fn run_ensemble_on(
    params: &[Params],
    precision: Precision,
    path: SimdPath,
) -> Vec<SummaryRecord> {
    run_batches(params, precision, path, &None).expect("no interrupt flag, never interrupted")
}

/// [`run_ensemble`], stopping between batches once this thread's interrupt flag is set
/// (`fre_model::interrupt`): `None` then, and the batches not started are never run.
pub fn run_ensemble_interruptible(
    params: &[Params],
    precision: Precision,
) -> Option<Vec<SummaryRecord>> {
    run_batches(
        params,
        precision,
        SimdPath::current(),
        &interrupt::current(),
    )
}

fn run_batches(
    params: &[Params],
    precision: Precision,
    path: SimdPath,
    stop: &Option<interrupt::Flag>,
) -> Option<Vec<SummaryRecord>> {
    let batches = batches_by(params, Shape::of, path.lanes(precision));
    let results: Option<Vec<(Vec<usize>, Vec<SummaryRecord>)>> = batches
        .into_par_iter()
        .map(|batch| {
            if interrupt::is_set(stop) {
                return None;
            }
            let lanes: Vec<Params> = batch.iter().map(|&i| params[i].clone()).collect();
            let records = path.run_batch(precision, &lanes);
            Some((batch, records))
        })
        .collect();
    Some(in_input_order(params.len(), results?))
}

/// Runs every parameter set to its horizon in the chosen precision, on this process's SIMD
/// path ([`SimdPath::current`]).
pub fn run_ensemble(params: &[Params], precision: Precision) -> Vec<SummaryRecord> {
    run_ensemble_on(params, precision, SimdPath::current())
}

/// One instance, no trace.
pub fn simulate(p: &Params, precision: Precision) -> SummaryRecord {
    run_ensemble(std::slice::from_ref(p), precision).remove(0)
}
