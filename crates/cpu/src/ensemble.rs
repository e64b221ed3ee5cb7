//! Many independent instances on the CPU: packed into batches of one shape (chamber count and
//! step grid) as wide as the SIMD path's, the batches spread over the cores by rayon; records
//! in input order.

use rayon::prelude::*;

use super::simd::SimdPath;
use fre_model::batches::{batches_by, in_input_order};
use fre_model::continuation::schedule_steps;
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

/// A decision at a horizon: `(instance, horizon index, record)` → whether it stops there.
pub type StopAt<'a> = &'a (dyn Fn(usize, usize, &SummaryRecord) -> bool + Sync);

/// A record and the index of the horizon it is of.
pub type AtHorizon = (SummaryRecord, usize);

/// Runs every parameter set through the schedule `horizons` (s; each set's own `t_end`
/// ignored), continuing each from where it was until `stop` says it stops or the last horizon
/// comes (`integrate::continue_all`), in `precision` on `path`, stopping between vectors once
/// this thread's interrupt flag is set (`None` then). Returns each one's record and the index
/// of its horizon, in input order. The sets are grouped by their shape and their step counts at
/// every horizon; each schedule must be continuable (`fre_model::continuation::continuable`).
pub fn run_continued_on(
    params: &[Params],
    horizons: &[f64],
    precision: Precision,
    path: SimdPath,
    stop: StopAt<'_>,
) -> Option<Vec<AtHorizon>> {
    let interrupt = interrupt::current();
    // Instances of one shape and one schedule of step counts, in chunks whose state fits in
    // memory (a vector's state and sums are some 10 KB per horizon).
    let groups = batches_by(
        params,
        |p| {
            (
                Shape::of(&Params {
                    t_end: horizons[0],
                    ..p.clone()
                }),
                schedule_steps(p, horizons),
            )
        },
        CONTINUED_CHUNK,
    );
    let mut results = Vec::with_capacity(groups.len());
    for group in groups {
        if interrupt::is_set(&interrupt) {
            return None;
        }
        let chunk: Vec<Params> = group.iter().map(|&i| params[i].clone()).collect();
        let stop_in_chunk = |k: usize, h: usize, r: &SummaryRecord| stop(group[k], h, r);
        let out = path.run_continued(precision, &chunk, horizons, &stop_in_chunk, &interrupt)?;
        results.push((group, out));
    }
    Some(in_input_order(params.len(), results))
}

/// Instances continued together at most: their vectors' state stays in tens of MB.
const CONTINUED_CHUNK: usize = 8192;

/// Runs every parameter set to its horizon in the chosen precision, on this process's SIMD
/// path ([`SimdPath::current`]).
pub fn run_ensemble(params: &[Params], precision: Precision) -> Vec<SummaryRecord> {
    run_ensemble_on(params, precision, SimdPath::current())
}

/// One instance, no trace.
pub fn simulate(p: &Params, precision: Precision) -> SummaryRecord {
    run_ensemble(std::slice::from_ref(p), precision).remove(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    /// A continued run honours the interrupt as the plain ensemble does: set before, nothing
    /// runs and `None` comes back; set by the stop rule at the first horizon (the moment a
    /// Ctrl-C lands mid-run), the next round's vectors do not start.
    #[test]
    fn a_continued_run_stops_when_interrupted() {
        let p = fre_model::Scenario::builtin_baseline(&[]).unwrap().params;
        let params = vec![p; 40];
        let flag: interrupt::Flag = Arc::new(AtomicBool::new(true));
        let run = |stop: StopAt<'_>| {
            interrupt::scoped(flag.clone(), || {
                let horizons = [0.1, 0.2, 0.4];
                run_continued_on(&params, &horizons, Precision::F64, SimdPath::Portable, stop)
            })
        };
        let never = |_: usize, _: usize, _: &SummaryRecord| false;
        assert!(run(&never).is_none());
        flag.store(false, Ordering::Relaxed);
        let rounds = AtomicBool::new(false);
        let interrupt_at_first = |_: usize, h: usize, _: &SummaryRecord| {
            if h == 0 {
                flag.store(true, Ordering::Relaxed);
                rounds.store(true, Ordering::Relaxed);
            }
            false
        };
        let during = run(&interrupt_at_first);
        assert!(rounds.load(Ordering::Relaxed) && during.is_none());
        // Not interrupted, the same call answers.
        flag.store(false, Ordering::Relaxed);
        assert_eq!(run(&never).map(|d| d.len()), Some(40));
    }
}
