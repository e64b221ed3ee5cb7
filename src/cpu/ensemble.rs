//! Many independent instances on the CPU: packed into batches of one shape (chamber count and
//! step grid) as wide as the SIMD path's, the batches spread over the cores by rayon; records
//! in input order.

use rayon::prelude::*;

use super::simd::SimdPath;
use crate::model::engine::Shape;
use crate::model::{Params, Precision, SummaryRecord};

/// Runs every parameter set to its horizon in `precision` on SIMD path `path` (which must be
/// available: [`SimdPath::available`]).
pub fn run_ensemble_on(
    params: &[Params],
    precision: Precision,
    path: SimdPath,
) -> Vec<SummaryRecord> {
    let width = path.lanes(precision);
    // Instances of one shape go together; a sweep over gains or temperatures is one group.
    let mut order: Vec<usize> = (0..params.len()).collect();
    order.sort_by_key(|&i| Shape::of(&params[i]));
    let mut batches: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        match batches.last_mut() {
            Some(b) if b.len() < width && Shape::of(&params[b[0]]) == Shape::of(&params[i]) => {
                b.push(i)
            }
            _ => batches.push(vec![i]),
        }
    }
    let results: Vec<(Vec<usize>, Vec<SummaryRecord>)> = batches
        .into_par_iter()
        .map(|batch| {
            let lanes: Vec<Params> = batch.iter().map(|&i| params[i].clone()).collect();
            let records = path.run_batch(precision, &lanes);
            (batch, records)
        })
        .collect();
    let mut out: Vec<Option<SummaryRecord>> = vec![None; params.len()];
    for (batch, records) in results {
        for (i, r) in batch.into_iter().zip(records) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every instance belongs to one batch"))
        .collect()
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
