//! Runs that go on until they have settled: each instance runs to its own horizon, and one
//! that has not settled by it ([`crate::model::settled`]: the speed's transient test and the
//! walls' drift) runs again from the start with the horizon doubled, up to a maximum.
//!
//! Every record is therefore exactly the record of a direct run of that instance with `t_end`
//! set to the horizon it stopped at (its windows are those of its own horizon), on any backend.
//! The cost is bounded: an instance that stops at horizon H has run H + H/2 + H/4 + … < 2·H of
//! simulated time, twice its final horizon at most. Each round is one batched ensemble of the
//! instances still running, so finished ones cost nothing more.

use serde::Serialize;

use crate::backend::Backend;
use crate::gpu::GpuError;
use crate::model::{settled, Params, RegimeThresholds, SummaryRecord};

/// Why an instance stopped where it did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It settled by its horizon.
    Settled,
    /// It went non-finite (nothing later can undo that).
    NonFinite,
    /// It reached the maximum horizon without settling.
    Max,
}

impl StopReason {
    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Settled => "settled",
            StopReason::NonFinite => "non_finite",
            StopReason::Max => "max",
        }
    }
}

/// One instance run until it settled (or to the maximum).
#[derive(Clone, Debug, PartialEq)]
pub struct Extended {
    pub record: SummaryRecord,
    /// The horizon its record is of, s.
    pub t_end_s: f64,
    pub stop: StopReason,
}

/// What a run until settled cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct HorizonCost {
    /// Ensembles run (one per doubling).
    pub rounds: usize,
    /// Instance runs, all rounds together.
    pub runs: usize,
    /// Instance-steps, all rounds together.
    pub instance_steps: u64,
}

/// Runs each of `params` from its own `t_end`, doubling the horizon of those that have not
/// settled up to `max_s` (module docs). Returns each instance's record, horizon and stop, in
/// input order, and what it cost.
pub fn run_until_settled(
    params: &[Params],
    max_s: f64,
    thresholds: &RegimeThresholds,
    backend: &Backend,
) -> Result<(Vec<Extended>, HorizonCost), GpuError> {
    let mut out: Vec<Option<Extended>> = vec![None; params.len()];
    let mut running: Vec<(usize, Params)> = params.iter().cloned().enumerate().collect();
    let mut cost = HorizonCost::default();
    while !running.is_empty() {
        let batch: Vec<Params> = running.iter().map(|(_, p)| p.clone()).collect();
        let records = backend.run(&batch)?;
        cost.rounds += 1;
        cost.runs += batch.len();
        cost.instance_steps += batch.iter().map(|p| p.n_steps() as u64).sum::<u64>();
        let mut next = Vec::new();
        for ((i, p), r) in running.into_iter().zip(records) {
            let stop = if !r.is_ok() {
                Some(StopReason::NonFinite)
            } else if settled(&r, &p, thresholds) {
                Some(StopReason::Settled)
            } else if p.t_end >= max_s {
                Some(StopReason::Max)
            } else {
                None
            };
            match stop {
                Some(stop) => {
                    out[i] = Some(Extended {
                        t_end_s: p.t_end,
                        record: r,
                        stop,
                    })
                }
                None => {
                    let mut longer = p;
                    longer.t_end = (2.0 * longer.t_end).min(max_s);
                    next.push((i, longer));
                }
            }
        }
        running = next;
    }
    Ok((
        out.into_iter()
            .map(|e| e.expect("every instance stops"))
            .collect(),
        cost,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Precision, Scenario};

    #[test]
    fn each_record_is_the_direct_run_at_its_own_horizon() {
        let base = Scenario::builtin_baseline(&["t_end=2".into()])
            .unwrap()
            .params;
        // A design that settles early, one whose walls start far from their settled
        // temperature (still warming at 2 s), and one that cannot settle by the maximum.
        let quick = Params {
            t_wall0: Some(411.0),
            t_core0: Some(485.0),
            omega0: 25.0,
            ..base.clone()
        };
        let cold = Params {
            t_wall0: Some(300.0),
            ..base.clone()
        };
        let params = [quick, cold, base.clone()];
        let backend = Backend::Cpu(Precision::F64);
        let th = RegimeThresholds::default();
        let (ext, cost) = run_until_settled(&params, 16.0, &th, &backend).unwrap();
        for (p, e) in params.iter().zip(&ext) {
            let direct = backend
                .run(&[Params {
                    t_end: e.t_end_s,
                    ..p.clone()
                }])
                .unwrap()
                .remove(0);
            assert_eq!(direct, e.record, "the record at {} s", e.t_end_s);
            // Horizons are the start doubled, never past the maximum.
            let doublings = (e.t_end_s / p.t_end).log2();
            assert!(
                doublings.fract() == 0.0 && e.t_end_s <= 16.0,
                "{}",
                e.t_end_s
            );
            match e.stop {
                StopReason::Settled => assert!(settled(
                    &e.record,
                    &Params {
                        t_end: e.t_end_s,
                        ..p.clone()
                    },
                    &th
                )),
                StopReason::Max => assert_eq!(e.t_end_s, 16.0),
                StopReason::NonFinite => panic!("no run goes non-finite here"),
            }
        }
        assert!(
            ext[1].t_end_s > 2.0,
            "the cold walls need longer: {:?}",
            ext[1].t_end_s
        );
        // The cost bound: at most twice the final horizons' steps.
        let bound: u64 = ext
            .iter()
            .map(|e| 2 * (e.t_end_s / base.dt).round() as u64)
            .sum();
        assert!(cost.instance_steps < bound, "{cost:?} vs {bound}");
    }
}
