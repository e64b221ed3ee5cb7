//! The time loop of one vector of instances: steps the contract's [`step`] to the horizon,
//! stops each lane whose state goes non-finite (its record is taken at that step, the other
//! lanes go on), and hands start-of-step samples to an observer; or ([`integrate_continued`])
//! goes on past each horizon of a schedule with the lanes not yet decided, never rerunning a
//! step.

use fre_model::accumulators::{Accumulators, InLanes};
use fre_model::coefficients::Windows;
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

/// Whether a run to `steps[h]` can go on to `steps[h + 1]` without a step rerun, for every `h`
/// before the last: each later horizon's report windows that began before the earlier one
/// ended are only its first two energy windows, which [`integrate_continued`] carries from the
/// start. That holds when each horizon's [5T/8, T] window (and so its final quarter) starts at
/// or after the previous horizon: always on the doubling schedule, not where a maximum caps a
/// doubling below 1.6×.
pub fn continuable(steps: &[u32]) -> bool {
    steps
        .windows(2)
        .all(|w| w[0] < w[1] && Windows::of(w[1]).window2_start >= w[0])
}

/// Integrates up to `V::WIDTH` instances of one shape through the horizons `horizons` (s,
/// increasing; each lane's own `t_end` is ignored), which must be [`continuable`] on the lanes'
/// step grid. At each horizon every lane still running gets its record there, exactly the
/// record of a direct run to that horizon, and `decide(lane, h, &record)` says whether it stops
/// there (at the last horizon every lane stops); the lanes that go on continue from their state,
/// the vector stepping until its last lane stops. A lane whose state goes non-finite stops with
/// the record of the step it failed on, at the horizon it was running to. Returns each lane's
/// record and the index of its horizon.
///
/// Bit for bit a direct run because every row of the record's sums is either of the whole run
/// (continued as it is) or of a window that starts no earlier than the previous horizon (reset
/// to its start value there: [`restart_windows`]), except the first two energy windows of each
/// later horizon, which are summed from step 0 beside the current horizon's, with the same
/// terms in the same order.
#[inline(always)]
pub fn integrate_continued<V: Lanes>(
    params: &[Params],
    horizons: &[f64],
    decide: &mut dyn FnMut(usize, usize, &SummaryRecord) -> bool,
) -> Vec<(SummaryRecord, usize)> {
    let at = |lane: usize, h: usize| Params {
        t_end: horizons[h],
        ..params[lane].clone()
    };
    let steps: Vec<u32> = (0..horizons.len()).map(|h| at(0, h).n_steps()).collect();
    assert!(
        (0..params.len()).all(|l| (0..horizons.len()).all(|h| at(l, h).n_steps() == steps[h])),
        "lanes of one vector must share the schedule's step counts"
    );
    assert!(continuable(&steps), "not a continuable schedule: {steps:?}");
    let first: Vec<Params> = (0..params.len()).map(|l| at(l, 0)).collect();
    let mut c = LaneParams::<V>::new(&first);
    let mut s = State::initial(params);
    let start = Accumulators::initial(&s);
    let mut acc = start;
    // The energy windows of every later horizon, summed from step 0 (only those rows are used).
    let mut later: Vec<(Windows, Accumulators<InLanes<V>>)> =
        steps.iter().map(|&n| (Windows::of(n), start)).collect();
    let mut scratch = Scratch::default();
    let mut out: Vec<Option<(SummaryRecord, usize)>> = vec![None; params.len()];
    let mut running = params.len();
    let mut h = 0;
    let mut k = 0u32;
    loop {
        if k == steps[h] {
            let last = h + 1 == steps.len();
            for (lane, o) in out.iter_mut().enumerate() {
                if o.is_none() {
                    let r = lane_record(&at(lane, h), &c, &s, &acc, lane, None);
                    if last || decide(lane, h, &r) {
                        *o = Some((r, h));
                        running -= 1;
                    }
                }
            }
            if running == 0 {
                break;
            }
            h += 1;
            restart_windows(&mut acc, &start, &later[h].1);
            c.windows = later[h].0;
        }
        let t = step(&c, &mut s, &mut acc, &mut scratch);
        for (windows, sums) in &mut later[h + 1..] {
            let w = windows.window_of(k);
            sums.e_th_window[w].add(t.e_th);
            sums.e_em_window[w].add(t.e_em);
        }
        let failed = take_failed(&s, c.shape.n_chambers, &mut out, &mut running, |lane| {
            (lane_record(&at(lane, h), &c, &s, &acc, lane, Some(k)), h)
        });
        if failed && running == 0 {
            break;
        }
        k += 1;
    }
    out.into_iter()
        .map(|o| o.expect("every lane stops"))
        .collect()
}

/// The sums of a run at the horizon it passes, made the sums of its next horizon there: the
/// whole-run rows kept, the first two energy windows taken from `next` (summed with the next
/// horizon's windows from step 0), and every row of a window that starts later reset to
/// `start`. The struct is taken apart whole, so a new row does not compile until it is
/// classified here.
fn restart_windows<V: Lanes>(
    acc: &mut Accumulators<InLanes<V>>,
    start: &Accumulators<InLanes<V>>,
    next: &Accumulators<InLanes<V>>,
) {
    let Accumulators {
        // Whole run.
        e_th: _,
        e_em: _,
        e_fr: _,
        e_load: _,
        e_coil: _,
        heat_input: _,
        heat_cool: _,
        heat_inj: _,
        omega_peak: _,
        t_core_min: _,
        omega_clamp_steps: _,
        integrator_held: _,
        // The energy windows: the next horizon's, summed from the start.
        e_th_window,
        e_em_window,
        // [5T/8, T] and the final quarter [3T/4, T]: not begun at the previous horizon.
        late_speed_dev_max,
        fq_steps,
        fq_speed_err_sq,
        fq_omega_sum,
        fq_omega_moment,
        fq_omega_min,
        fq_omega_max,
        fq_wall_sum,
        fq_wall_min,
        fq_in_arc,
        fq_dark,
        fq_em_saturated,
        fq_tau_th_sum,
        fq_tau_th_min,
        fq_tau_th_max,
        fq_e_load,
        fq_e_input,
        fq_omega_start,
    } = acc;
    *e_th_window = next.e_th_window;
    *e_em_window = next.e_em_window;
    *late_speed_dev_max = start.late_speed_dev_max;
    *fq_steps = start.fq_steps;
    *fq_speed_err_sq = start.fq_speed_err_sq;
    *fq_omega_sum = start.fq_omega_sum;
    *fq_omega_moment = start.fq_omega_moment;
    *fq_omega_min = start.fq_omega_min;
    *fq_omega_max = start.fq_omega_max;
    *fq_wall_sum = start.fq_wall_sum;
    *fq_wall_min = start.fq_wall_min;
    *fq_in_arc = start.fq_in_arc;
    *fq_dark = start.fq_dark;
    *fq_em_saturated = start.fq_em_saturated;
    *fq_tau_th_sum = start.fq_tau_th_sum;
    *fq_tau_th_min = start.fq_tau_th_min;
    *fq_tau_th_max = start.fq_tau_th_max;
    *fq_e_load = start.fq_e_load;
    *fq_e_input = start.fq_e_input;
    *fq_omega_start = start.fq_omega_start;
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
