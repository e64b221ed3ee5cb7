//! Many independent instances on the CPU: packed into SIMD vectors of one shape (chamber count
//! and step grid), the vectors spread over the cores by rayon; records in input order.

use rayon::prelude::*;

use super::integrate::integrate;
use crate::model::engine::Shape;
use crate::model::lanes::{HasLanes, Lanes};
use crate::model::{Params, Precision, SummaryRecord};

/// Runs every parameter set to its horizon in precision `R`.
pub fn run_ensemble_in<R: HasLanes>(params: &[Params]) -> Vec<SummaryRecord> {
    let width = <R::Vector as Lanes>::WIDTH;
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
            let records = integrate::<R::Vector>(&lanes, 0, |_| {});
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

/// Runs every parameter set to its horizon in the chosen precision.
pub fn run_ensemble(params: &[Params], precision: Precision) -> Vec<SummaryRecord> {
    match precision {
        Precision::F32 => run_ensemble_in::<f32>(params),
        Precision::F64 => run_ensemble_in::<f64>(params),
    }
}

/// One instance, no trace.
pub fn simulate(p: &Params, precision: Precision) -> SummaryRecord {
    run_ensemble(std::slice::from_ref(p), precision).remove(0)
}
