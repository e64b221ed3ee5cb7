//! The time loop of one instance: steps the contract's [`step`] to the horizon, stops an
//! instance whose state goes non-finite, and hands start-of-step samples to an observer.

use crate::model::engine::{step, Accumulators, Coeffs, State, StepTorques};
use crate::model::{Params, Real, SummaryRecord};

/// What the observer sees of step k: the state and sums at its start, and what it computed.
pub struct StepView<'a, R> {
    pub state: &'a State<R>,
    pub sums: &'a Accumulators<R>,
    pub torques: &'a StepTorques<R>,
    pub dt: R,
}

/// Integrates one instance. `observe_every` = k > 0 calls `observe` on every k-th step
/// (k = 0: never, the ensemble's path, which then copies nothing).
pub fn integrate<R: Real>(
    p: &Params,
    observe_every: u32,
    mut observe: impl FnMut(StepView<'_, R>),
) -> SummaryRecord {
    let c = Coeffs::<R>::new(p);
    let mut s = State::initial(p);
    let mut acc = Accumulators::new(&s);
    let mut failed_at = None;
    for k in 0..c.n_steps {
        if observe_every > 0 && k % observe_every == 0 {
            let start = s.clone();
            let sums = acc.clone();
            let torques = step(&c, &mut s, &mut acc);
            observe(StepView {
                state: &start,
                sums: &sums,
                torques: &torques,
                dt: c.dt,
            });
        } else {
            step(&c, &mut s, &mut acc);
        }
        if !s.is_finite(c.n_chambers) {
            failed_at = Some(k);
            break;
        }
    }
    SummaryRecord::from_run(p, &c, &s, &acc, failed_at)
}
