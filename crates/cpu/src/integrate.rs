//! The time loop of one vector of instances: steps the contract's [`step`] to the horizon,
//! stops each lane whose state goes non-finite (its record is taken at that step, the other
//! lanes go on), and hands start-of-step samples to an observer.

use fre_model::accumulators::{Accumulators, InLanes};
use fre_model::engine::{step, LaneParams, Scratch, StepTorques};
use fre_model::lanes::Lanes;
use fre_model::record::RunTotals;
use fre_model::state::State;
use fre_model::{Params, Real, SummaryRecord};

/// What the observer sees of step k: the state and sums at its start, and what it computed.
pub struct StepView<'a, V: Lanes> {
    pub state: &'a State<V>,
    pub sums: &'a Accumulators<InLanes<V>>,
    pub torques: &'a StepTorques<V>,
    /// The step's per-chamber and per-coil torques (entries 0..N).
    pub scratch: &'a Scratch<V>,
    pub dt: V,
}

/// Integrates up to `V::WIDTH` instances of one shape side by side and returns their records in
/// order. `observe_every` = k > 0 calls `observe` on every k-th step and once more on the end
/// state (t = T, or where every lane stopped), whose torques are those the next step would
/// compute there (k = 0: never, the ensemble's path, which then copies nothing).
///
/// Always inlined: each SIMD path's `#[target_feature]` entry compiles its own copy of the loop
/// with its instructions (`cpu::simd`).
#[inline(always)]
pub fn integrate<V: Lanes>(
    params: &[Params],
    observe_every: u32,
    mut observe: impl FnMut(StepView<'_, V>),
) -> Vec<SummaryRecord> {
    let c = LaneParams::<V>::new(params);
    let mut s = State::initial(params);
    let mut acc = Accumulators::initial(&s);
    let mut scratch = Scratch::default();
    let mut records: Vec<Option<SummaryRecord>> = vec![None; params.len()];
    let mut running = params.len();
    for k in 0..c.shape.n_steps {
        if observe_every > 0 && k % observe_every == 0 {
            let start = s.clone();
            let sums = acc;
            let torques = step(&c, &mut s, &mut acc, &mut scratch);
            observe(StepView {
                state: &start,
                sums: &sums,
                torques: &torques,
                scratch: &scratch,
                dt: c.dt,
            });
        } else {
            step(&c, &mut s, &mut acc, &mut scratch);
        }
        let finite = s.finite(c.shape.n_chambers);
        if !V::all(finite) {
            for (lane, record) in records.iter_mut().enumerate() {
                if record.is_none() && !V::any(finite & lane_mask::<V>(lane)) {
                    *record = Some(lane_record(&params[lane], &c, &s, &acc, lane, Some(k)));
                    running -= 1;
                }
            }
            if running == 0 {
                break;
            }
        }
    }
    if observe_every > 0 {
        // The end state's row: a step on a copy gives its torques and changes nothing kept.
        let (mut probe, mut probe_acc) = (s.clone(), acc);
        let torques = step(&c, &mut probe, &mut probe_acc, &mut scratch);
        observe(StepView {
            state: &s,
            sums: &acc,
            torques: &torques,
            scratch: &scratch,
            dt: c.dt,
        });
    }
    records
        .into_iter()
        .enumerate()
        .map(|(lane, r)| r.unwrap_or_else(|| lane_record(&params[lane], &c, &s, &acc, lane, None)))
        .collect()
}

fn lane_record<V: Lanes>(
    p: &Params,
    c: &LaneParams<V>,
    s: &State<V>,
    acc: &Accumulators<InLanes<V>>,
    lane: usize,
    failed_at: Option<u32>,
) -> SummaryRecord {
    let totals = RunTotals::from_lane(c, s, acc, lane, failed_at);
    SummaryRecord::from_totals(p, V::Scalar::PRECISION, &totals)
}

/// The mask with only `lane` set.
fn lane_mask<V: Lanes>(lane: usize) -> V {
    let flags: Vec<bool> = (0..V::WIDTH).map(|i| i == lane).collect();
    V::mask_from(&flags)
}
