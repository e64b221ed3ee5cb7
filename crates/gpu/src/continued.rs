//! Continued runs on the GPU: instances run through a schedule of horizons, each going on from
//! its state at a horizon it passes undecided, never rerun from the start
//! (`fre_model::continuation` has the rule that makes each record a direct run's, bit for bit).
//!
//! Each round dispatches the instances still running from the previous horizon's step to the
//! next's, reads them back, and builds each one's record there: the sums folded on the host
//! exactly as the kernel folds them at the end of a direct run (the kernel itself does not
//! fold there, because a direct run to a longer horizon does not). The instances that go on
//! are compacted into the next round's buffers with their sums restarted for the next horizon
//! ([`GpuAccum::restarted`]) and their later horizons' window sums moved down a slot; the
//! finished ones leave no work behind.

use fre_model::batches::{batches_by, in_input_order};
use fre_model::continuation::{continuable, schedule_steps};
use fre_model::{Params, Precision, SummaryRecord};

use super::context::GpuContext;
use super::engine::{instances_per_batch, Batching, EngineKernel, Resident};
use super::error::GpuError;
use super::layout::{GpuAccum, GpuLater, GpuParams, GpuState, MAX_LATER};

/// Whether instance `i` (of the run's input) stops at horizon `h` with record `r`.
pub type StopAt<'a> = &'a (dyn Fn(usize, usize, &SummaryRecord) -> bool + Sync);

/// The most horizons one continued run may have: the running one and [`MAX_LATER`] after it.
pub const MAX_HORIZONS: usize = MAX_LATER + 1;

impl EngineKernel {
    /// Runs every one of `params` through `horizons` (s, their own `t_end` ignored; at most
    /// [`MAX_HORIZONS`], [`continuable`] on each instance's step grid), each continued until
    /// `stop` stops it or the last horizon comes; an instance that goes non-finite stops at
    /// the horizon it was running to. Returns each one's record and the index of its
    /// horizon, in input order. Instances of one chamber count and one schedule of step
    /// counts run together, in batches the adapter holds.
    pub fn run_continued(
        &self,
        ctx: &GpuContext,
        params: &[Params],
        horizons: &[f64],
        stop: StopAt<'_>,
        batching: Batching,
    ) -> Result<Vec<(SummaryRecord, usize)>, GpuError> {
        assert!(
            !horizons.is_empty() && horizons.len() <= MAX_HORIZONS,
            "{} horizons: continue at most {MAX_HORIZONS} at once",
            horizons.len()
        );
        let per_batch = instances_per_batch(ctx, batching, self.workgroup_size)?;
        let groups = batches_by(
            params,
            |p| (p.n_chambers, schedule_steps(p, horizons)),
            per_batch,
        );
        let mut done = Vec::with_capacity(groups.len());
        for (index, group) in groups.into_iter().enumerate() {
            if fre_model::interrupt::requested() {
                return Err(GpuError::Interrupted);
            }
            let members: Vec<Params> = group.iter().map(|&i| params[i].clone()).collect();
            let stop_in_group = |k: usize, h: usize, r: &SummaryRecord| stop(group[k], h, r);
            let out =
                self.continue_batch(ctx, &members, horizons, &stop_in_group, batching, index)?;
            done.push((group, out));
        }
        Ok(in_input_order(params.len(), done))
    }

    fn continue_batch(
        &self,
        ctx: &GpuContext,
        params: &[Params],
        horizons: &[f64],
        stop: StopAt<'_>,
        batching: Batching,
        batch_index: usize,
    ) -> Result<Vec<(SummaryRecord, usize)>, GpuError> {
        let steps = schedule_steps(&params[0], horizons);
        assert!(continuable(&steps), "not a continuable schedule: {steps:?}");
        let pipeline = self.pipeline(ctx, params[0].n_chambers)?;
        let last = steps.len() - 1;
        let at = |p: &Params, h: usize| Params {
            t_end: horizons[h],
            ..p.clone()
        };
        // Each round's parameters are its horizon's (its windows and final quarter) with the
        // last horizon's step count: the kernel folds and finishes only there.
        let gpu_params = |p: &Params, h: usize| GpuParams {
            n_steps: steps[last],
            ..GpuParams::new(&at(p, h))
        };
        let states: Vec<GpuState> = params.iter().map(GpuState::initial).collect();
        let mut resident = Resident {
            params: params.iter().map(|p| gpu_params(p, 0)).collect(),
            accums: states.iter().map(GpuAccum::initial).collect(),
            states,
            later: vec![GpuLater::initial(&steps[1..]); params.len()],
            later_count: last,
        };
        let mut running: Vec<usize> = (0..params.len()).collect();
        let mut out: Vec<Option<(SummaryRecord, usize)>> = vec![None; params.len()];
        let mut from = 0;
        for h in 0..=last {
            let context = format!(
                "in continued batch {batch_index} ({} instances, horizon {} s)",
                running.len(),
                horizons[h]
            );
            let ran = self.advance(ctx, &pipeline, resident, from..steps[h], batching, &context)?;
            let mut next = Resident {
                params: Vec::new(),
                states: Vec::new(),
                accums: Vec::new(),
                later: Vec::new(),
                later_count: last.saturating_sub(h + 1),
            };
            let mut going_on = Vec::new();
            for (k, &i) in running.iter().enumerate() {
                let (s, acc) = (ran.states[k], ran.accums[k]);
                let p = at(&params[i], h);
                // A direct run to this horizon folds on its last step; one that went
                // non-finite before it does not.
                let held = if s.step == steps[h] {
                    acc.folded()
                } else {
                    acc
                };
                let n = p.n_chambers as usize;
                let r = SummaryRecord::from_totals(&p, Precision::F32, &held.totals(&s, n));
                if h == last || !r.is_ok() || stop(i, h, &r) {
                    out[i] = Some((r, h));
                } else {
                    let later = ran.later[k];
                    next.params.push(gpu_params(&params[i], h + 1));
                    next.accums.push(acc.restarted(&s, &later));
                    next.states.push(s);
                    next.later.push(later.shifted());
                    going_on.push(i);
                }
            }
            if going_on.is_empty() {
                break;
            }
            if next.later_count == 0 {
                next.later.clear();
            }
            resident = next;
            running = going_on;
            from = steps[h];
        }
        Ok(out
            .into_iter()
            .map(|o| o.expect("every instance stops"))
            .collect())
    }
}
