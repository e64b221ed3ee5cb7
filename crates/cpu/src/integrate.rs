//! The time loop of one vector of instances: steps the contract's [`step`] to the horizon,
//! stops each lane whose state goes non-finite (its record is taken at that step, the other
//! lanes go on), and hands start-of-step samples to an observer; or ([`continue_all`]) goes on
//! past each horizon of a schedule with the instances not yet decided, moved into full vectors
//! at each horizon, never rerunning a step.

use rayon::prelude::*;

use fre_model::accumulators::{Accumulators, FromLanes, InLanes};
use fre_model::coefficients::Windows;
use fre_model::continuation::{continuable, restart_windows, schedule_steps};
use fre_model::engine::{step, LaneParams, Scratch, StepTorques};
use fre_model::interrupt;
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
        let failed = take_failed(&s, c.shape.n_chambers, &mut records, &mut running, |lane| {
            lane_record(&params[lane], &c, &s, &acc, lane, Some(k))
        });
        if failed && running == 0 {
            break;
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

/// Instances continued through a schedule, one vector of them: the lanes' instances, their
/// parameters at the horizon they run to, and the state and sums between rounds
/// ([`continue_all`]).
pub struct Batch<V: Lanes> {
    /// Each lane's instance, an index into the instances continued (lanes past the last
    /// repeat it).
    members: Vec<usize>,
    /// The lanes' parameters with `t_end` the horizon they run to.
    at: Vec<Params>,
    c: LaneParams<V>,
    s: State<V>,
    acc: Accumulators<InLanes<V>>,
    /// The energy windows of each horizon of the schedule, summed from step 0 (only those rows
    /// are used; entry `h` is the one the next round's `acc` takes).
    later: Vec<Accumulators<InLanes<V>>>,
    /// The lanes still running, and the records of those that went non-finite this round.
    running: Vec<Option<SummaryRecord>>,
}

/// What a continued run is given: the horizons' step counts and windows, and the decision.
struct Schedule<'a> {
    horizons: &'a [f64],
    steps: Vec<u32>,
    windows: Vec<Windows>,
}

impl<V: Lanes> Batch<V> {
    fn new(members: Vec<usize>, params: &[Params], schedule: &Schedule<'_>) -> Self {
        let at: Vec<Params> = members
            .iter()
            .map(|&i| Params {
                t_end: schedule.horizons[0],
                ..params[i].clone()
            })
            .collect();
        let c = LaneParams::<V>::new(&at);
        let s = State::initial(&at);
        let acc = Accumulators::initial(&s);
        Batch {
            running: vec![None; members.len()],
            later: vec![acc; schedule.steps.len()],
            members,
            at,
            c,
            s,
            acc,
        }
    }
}

/// Steps batch `b` to step `until` of its round `h` (or until every lane has gone non-finite),
/// adding each step's energies to the windows of the later horizons. Always inlined: each SIMD
/// path's `#[target_feature]` entry compiles its own copy (`cpu::simd`).
#[inline(always)]
pub fn advance<V: Lanes>(b: &mut Batch<V>, until: u32, windows: &[Windows], h: usize) {
    let mut scratch = Scratch::default();
    let mut running = b.running.iter().filter(|r| r.is_none()).count();
    while b.s.step < until && running > 0 {
        let k = b.s.step;
        let t = step(&b.c, &mut b.s, &mut b.acc, &mut scratch);
        for (w, sums) in windows[h + 1..].iter().zip(&mut b.later[h + 1..]) {
            let w = w.window_of(k);
            sums.e_th_window[w].add(t.e_th);
            sums.e_em_window[w].add(t.e_em);
        }
        let (c, s, acc, at) = (&b.c, &b.s, &b.acc, &b.at);
        take_failed(
            s,
            c.shape.n_chambers,
            &mut b.running,
            &mut running,
            |lane| lane_record(&at[lane], c, s, acc, lane, Some(k)),
        );
    }
}

/// A batch's lanes at a horizon: each lane and its record where it stops there (`None`: it
/// goes on).
type Verdicts = Vec<(usize, Option<SummaryRecord>)>;

/// The SIMD path's copy of [`advance`] for vectors `V`.
pub type Advance<V> = fn(&mut Batch<V>, u32, &[Windows], usize);

/// Runs every one of `params` through the horizons `horizons` (s, increasing; their own
/// `t_end` ignored), which must be [`continuable`] on their step grid, shared by all. At each
/// horizon every instance still running gets its record there, exactly the record of a direct
/// run to that horizon, and `stop(instance, h, &record)` says whether it stops there (at the
/// last horizon every one stops); the others continue from their state, moved into full
/// vectors, so that a vector never carries a finished instance into the next round. An
/// instance whose state goes non-finite stops with the record of the step it failed on, at the
/// horizon it was running to. Returns each one's record and the index of its horizon, in input
/// order; the batches of each round run in parallel, each by `advance`. Once `interrupt` is set
/// no batch starts its round (as the ensemble starts no batch): `None` then.
///
/// Bit for bit a direct run because every row of the record's sums is either of the whole run
/// (continued as it is) or of a window that starts no earlier than the previous horizon (reset
/// to its start value there: [`restart_windows`]), except the first two energy windows of each
/// later horizon, which are summed from step 0 beside the current horizon's, with the same
/// terms in the same order; and the lanes of a vector are independent.
pub fn continue_all<V: Lanes>(
    params: &[Params],
    horizons: &[f64],
    stop: &(dyn Fn(usize, usize, &SummaryRecord) -> bool + Sync),
    advance: Advance<V>,
    interrupt: &Option<interrupt::Flag>,
) -> Option<Vec<(SummaryRecord, usize)>> {
    let steps = schedule_steps(&params[0], horizons);
    assert!(
        params.iter().all(|p| schedule_steps(p, horizons) == steps),
        "instances continued together share the schedule's step counts"
    );
    assert!(continuable(&steps), "not a continuable schedule: {steps:?}");
    let schedule = Schedule {
        horizons,
        windows: steps.iter().map(|&n| Windows::of(n)).collect(),
        steps,
    };
    let mut out: Vec<Option<(SummaryRecord, usize)>> = vec![None; params.len()];
    let all: Vec<usize> = (0..params.len()).collect();
    let mut batches: Vec<Batch<V>> = all
        .chunks(V::WIDTH)
        .map(|m| Batch::new(m.to_vec(), params, &schedule))
        .collect();
    for h in 0..horizons.len() {
        let last = h + 1 == horizons.len();
        let decided: Option<Vec<Verdicts>> = batches
            .par_iter_mut()
            .map(|b| {
                if interrupt::is_set(interrupt) {
                    return None;
                }
                advance(b, schedule.steps[h], &schedule.windows, h);
                // Each lane's record here, and whether it stops (None: it goes on).
                (0..b.members.len())
                    .map(|lane| {
                        let r = match b.running[lane].take() {
                            Some(failed) => failed,
                            None => lane_record(&b.at[lane], &b.c, &b.s, &b.acc, lane, None),
                        };
                        let stops = last || !r.is_ok() || stop(b.members[lane], h, &r);
                        (lane, stops.then_some(r))
                    })
                    .collect::<Vec<_>>()
                    .into()
            })
            .collect();
        let decided = decided?;
        let mut moving: Vec<(usize, usize)> = Vec::new();
        for (bi, (b, lanes)) in batches.iter().zip(decided).enumerate() {
            for (lane, r) in lanes {
                match r {
                    Some(r) => out[b.members[lane]] = Some((r, h)),
                    None => moving.push((bi, lane)),
                }
            }
        }
        if moving.is_empty() {
            break;
        }
        // On to horizon h + 1: the sums restarted there, the instances left moved into full
        // vectors (the last repeating its last instance).
        for b in &mut batches {
            let next = b.later[h + 1];
            // The rows restarted start from constants (±∞, 0), not from the state.
            let start = Accumulators::initial(&b.s);
            restart_windows(&mut b.acc, &start, &next);
        }
        batches = moving
            .chunks(V::WIDTH)
            .map(|group| {
                let pick = |j: usize| group[j.min(group.len() - 1)];
                let (parts, lanes): (Vec<&Batch<V>>, Vec<usize>) = (0..V::WIDTH)
                    .map(|j| (&batches[pick(j).0], pick(j).1))
                    .unzip();
                let members: Vec<usize> = group
                    .iter()
                    .map(|&(bi, l)| batches[bi].members[l])
                    .collect();
                let at: Vec<Params> = members
                    .iter()
                    .map(|&i| Params {
                        t_end: horizons[h + 1],
                        ..params[i].clone()
                    })
                    .collect();
                let mut c = LaneParams::<V>::new(&at);
                c.windows = schedule.windows[h + 1];
                let from = FromLanes { lanes: &lanes };
                let gather = |get: &dyn Fn(&Batch<V>) -> &Accumulators<InLanes<V>>| {
                    let rows: Vec<&Accumulators<InLanes<V>>> =
                        parts.iter().map(|b| get(b)).collect();
                    Accumulators::gather(&rows, &from)
                };
                let acc = gather(&|b| &b.acc);
                Batch {
                    s: State::gather(&parts.iter().map(|b| &b.s).collect::<Vec<_>>(), &lanes),
                    // Only the horizons after the next are read again.
                    later: (0..horizons.len())
                        .map(|j| {
                            if j > h + 1 {
                                gather(&|b| &b.later[j])
                            } else {
                                acc
                            }
                        })
                        .collect(),
                    acc,
                    running: vec![None; members.len()],
                    members,
                    at,
                    c,
                }
            })
            .collect();
    }
    Some(
        out.into_iter()
            .map(|o| o.expect("every instance stops"))
            .collect(),
    )
}

/// Takes the record (`record(lane)`) of each lane still running whose state went non-finite
/// on the step just taken, counting it off `running`; whether any lane is non-finite.
#[inline(always)]
fn take_failed<V: Lanes, R>(
    s: &State<V>,
    n_chambers: usize,
    out: &mut [Option<R>],
    running: &mut usize,
    record: impl Fn(usize) -> R,
) -> bool {
    let finite = s.finite(n_chambers);
    if V::all(finite) {
        return false;
    }
    for (lane, o) in out.iter_mut().enumerate() {
        if o.is_none() && !V::any(finite & lane_mask::<V>(lane)) {
            *o = Some(record(lane));
            *running -= 1;
        }
    }
    true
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
