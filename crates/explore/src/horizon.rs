//! Runs that go on until they have settled or are decided: each instance runs to its own
//! horizon, and one that has neither settled by it ([`fre_model::settled`]: the speed's
//! transient test and the walls' drift) nor been decided goes on to the horizon doubled, up to
//! a maximum.
//!
//! **Decided** means nothing later can change the verdict, by a test on the end state that a
//! longer run cannot undo:
//! - **non-finite**: the run went NaN or infinite;
//! - **stalled**: the rotor is at rest (ω = 0 at the end, stalled by the classifier) and the
//!   largest driving torque it can ever get where it rests is below the load. At rest ω' =
//!   max(0, dt·(τ_th + τ_EM − τ0)/I) (friction and k_load·ω vanish), so the rotor stays at
//!   rest, its angle fixed, on every later step as long as τ_th + τ_EM^max stays below τ0. Two
//!   bounds on the future τ_th, either of which decides ([`thermal_bound_at_rest`]):
//!   - *at its angle*: when the rotor was at rest through the whole final quarter (its ω
//!     max 0, so θ did not move) and every wall stayed hot there (the quarter's coldest wall
//!     above t_min, so every chamber in its arc at that θ was active on every step), each
//!     step's τ_th = Σ_in-arc P(T_i)·f_i·a_vane·r_rotor with P nondecreasing in T, so the
//!     quarter's smallest τ_th bounds Σ f_i·a_vane·r_rotor by τ_th,min / P(T_wall,min); the
//!     future τ_th is at most that times P(T_hot), the pressure of the hottest wall the source
//!     can ever give (walls and core never exceed max(their present temperature, T_source)).
//!     A rotor parked between arcs (τ_th = 0 there) is decided at once by its cap;
//!   - *at any angle*: the chambers that can be in their arcs at once (⌈θ_pw/(2π/N)⌉, at most
//!     N) at the pulse's peak f* and P(T_hot), for a rest the quarter does not pin down.
//!
//!   What it cannot prove: a rotor at rest with a dark wall in its arc in the final quarter
//!   (that chamber's f_i at the resting angle is not in the record) whose any-angle bound
//!   reaches τ0, and any rotor still turning; those are left to the settled test. Both bounds
//!   keep a margin of [`STALL_MARGIN`] of τ0, for the rounding of an f32 run;
//! - **collapsed**: every wall is at or below t_min and the walls could never climb above it
//!   again: a dark wall draws no injection and tends to (k_cw·T_core + k_cool·t_amb)/(k_cw +
//!   k_cool) with T_core ≤ max(T_core now, T_source); where that bound is at most t_min, every
//!   later final quarter is collapsed (with `collapse_wall_margin` ≥ 0).
//!
//! Both tests are sound rather than eager: most stalls and collapses of this model are limit
//! cycles (a dark wall reheats from the core and fires again), which they leave to the settled
//! test. Every record is therefore exactly the record of a direct run of that instance with
//! `t_end` set to the horizon it stopped at (its windows are those of its own horizon), on any
//! backend. An instance that goes on continues from its state at the horizon it passed
//! ([`run_until_settled`]), so it costs exactly its final horizon's steps: on the CPU the
//! instances that go on are moved out of their vectors into full ones at each horizon, so a
//! vector carries no finished instance into the next round; on the GPU they are compacted into
//! the next round's buffers (`fre_gpu::continued`).

use serde::Serialize;

use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::analytic::peak_pressure;
use fre_model::continuation::{continuable, schedule_steps};
use fre_model::pulse::{pulse_f64, PULSE_PEAK_PHI};
use fre_model::{
    predicates, settled, validate, ParamError, Params, RegimeThresholds, SummaryRecord,
};

/// Why an instance stopped where it did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It ran the one fixed horizon (`until: "horizon"`).
    Horizon,
    /// It settled by its horizon.
    Settled,
    /// It is at rest and can never move again (module docs).
    Stalled,
    /// Its walls are dark and can never be hot again (module docs).
    Collapsed,
    /// It went non-finite (nothing later can undo that).
    NonFinite,
    /// It reached the maximum horizon without settling.
    Max,
}

/// A record's horizon, s, and why it stopped there: every record of a sweep with a
/// per-instance horizon (`sweep.horizon`) has one.
pub type Horizon = (f64, StopReason);

impl StopReason {
    /// Every reason, in order.
    pub const ALL: [StopReason; 6] = [
        StopReason::Horizon,
        StopReason::Settled,
        StopReason::Stalled,
        StopReason::Collapsed,
        StopReason::NonFinite,
        StopReason::Max,
    ];

    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Horizon => "horizon",
            StopReason::Settled => "settled",
            StopReason::Stalled => "stalled",
            StopReason::Collapsed => "collapsed",
            StopReason::NonFinite => "non_finite",
            StopReason::Max => "max",
        }
    }

    /// The reason of that name.
    pub fn from_name(name: &str) -> Option<StopReason> {
        Self::ALL.into_iter().find(|r| r.name() == name)
    }
}

/// The share of τ0 the stall test keeps between its bound and the load: far above an f32
/// run's rounding of τ_th and τ_EM (~1e-7 relative), far below any stall margin that matters.
pub const STALL_MARGIN: f64 = 1e-4;

/// Whether a run of `p` that ended with record `r` is decided stalled (module docs).
pub fn decided_stall(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> bool {
    if !(r.is_ok() && r.omega_final == 0.0 && predicates(r, p, th).stalled) {
        return false;
    }
    thermal_bound_at_rest(r, p).max(0.0) + p.tau_em_max < p.tau0 * (1.0 - STALL_MARGIN)
}

/// The largest thermal torque, N m, that a rotor at rest at the end of record `r` can get on
/// any later step while it stays at rest: the smaller of the bound at its angle and the bound
/// at any angle (module docs).
pub fn thermal_bound_at_rest(r: &SummaryRecord, p: &Params) -> f64 {
    let hottest = r.t_wall_final_max.max(r.t_core_final).max(p.t_source);
    let p_hot = peak_pressure(p, hottest);
    let spacing = std::f64::consts::TAU / p.n_chambers as f64;
    let overlap = (p.theta_pw() / spacing)
        .ceil()
        .clamp(1.0, p.n_chambers as f64);
    let any_angle = overlap * p_hot * pulse_f64(PULSE_PEAK_PHI) * p.a_vane * p.r_rotor;
    // P nondecreasing in T needs c_water ≥ 0 (validation allows any sign).
    let pinned = r.omega_max == 0.0 && r.t_wall_min > p.t_min && p.c_water >= 0.0;
    let p_cold = peak_pressure(p, r.t_wall_min);
    if pinned && p_cold > 0.0 && r.tau_th_min >= 0.0 {
        any_angle.min(r.tau_th_min * (p_hot / p_cold))
    } else {
        any_angle
    }
}

/// Whether a run of `p` that ended with record `r` is decided collapsed (module docs).
pub fn decided_collapse(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> bool {
    let conductance = p.k_cw + p.k_cool;
    if !(r.is_ok()
        && th.collapse_wall_margin >= 0.0
        && conductance > 0.0
        && r.t_wall_final_max <= p.t_min
        && predicates(r, p, th).collapsed)
    {
        return false;
    }
    let core = r.t_core_final.max(p.t_source);
    (p.k_cw * core + p.k_cool * p.t_amb) / conductance <= p.t_min
}

/// A sweep's per-instance horizon (`sweep.horizon`): `{"until": "settled", "min_s": A,
/// "max_s": B}` runs each instance from A until it settles or is decided, doubling, up to B;
/// `{"until": "horizon", "max_s": B}` runs every instance to B (stop reason `horizon`), with the
/// same record columns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HorizonSpec {
    /// `settled` or `horizon`.
    pub until: &'static str,
    pub min_s: f64,
    pub max_s: f64,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct HorizonFile {
    until: String,
    #[serde(default)]
    min_s: Option<f64>,
    max_s: f64,
}

impl HorizonSpec {
    /// The `horizon` section `value` of a sweep whose base step is `dt`; `t_end_swept` when an
    /// axis sweeps `t_end` (then a horizon is refused: the two would fight). Err names the field.
    pub fn parse(value: &serde_json::Value, dt: f64, t_end_swept: bool) -> Result<Self, String> {
        let f: HorizonFile = serde_path_to_error::deserialize(value.clone())
            .map_err(|e| format!("horizon.{}: {}", e.path(), e.inner()))?;
        if t_end_swept {
            return Err(
                "horizon: an axis sweeps t_end, and a per-instance horizon would replace it: \
                 give one or the other"
                    .into(),
            );
        }
        let until = match f.until.as_str() {
            "settled" => "settled",
            "horizon" => "horizon",
            other => {
                return Err(format!(
                    "horizon.until: `{other}` is neither `settled` nor `horizon`"
                ))
            }
        };
        let min_s = match (until, f.min_s) {
            ("settled", Some(m)) => m,
            ("settled", None) => return Err("horizon.min_s: `until: settled` needs it".into()),
            (_, Some(m)) if m != f.max_s => {
                return Err(format!(
                    "horizon.min_s: {m} with `until: horizon`, which runs every instance to \
                     max_s = {}: leave it out",
                    f.max_s
                ))
            }
            _ => f.max_s,
        };
        for (name, v) in [("min_s", min_s), ("max_s", f.max_s)] {
            if !(v.is_finite() && v >= dt) {
                return Err(format!(
                    "horizon.{name}: {v} must be finite and at least one step (dt = {dt} s)"
                ));
            }
        }
        if min_s > f.max_s {
            return Err(format!(
                "horizon.min_s: {min_s} is above max_s = {}",
                f.max_s
            ));
        }
        Ok(HorizonSpec {
            until,
            min_s,
            max_s: f.max_s,
        })
    }

    /// The first horizon an instance runs to: `min_s`, or `max_s` for `until: horizon`.
    pub fn first(&self) -> f64 {
        if self.until == "horizon" {
            self.max_s
        } else {
            self.min_s
        }
    }

    /// Checks `p` (its own `t_end` replaced) at every horizon it may run to, with its own `dt`:
    /// the first and `max_s`. The steps only grow between the two, so the report windows'
    /// fewest steps are checked at the first and the step limit and `t_end`'s bound at the
    /// last. Err names the horizon's field, the value and the point's `dt`.
    pub fn check(&self, p: &Params) -> Result<(), ParamError> {
        // `until: horizon` has one horizon, max_s (min_s is set to it): named so.
        let first = (self.first() != self.max_s).then_some(("min_s", self.first()));
        for (name, t_end) in first.into_iter().chain([("max_s", self.max_s)]) {
            let at = Params { t_end, ..p.clone() };
            validate(&at).map_err(|e| ParamError {
                field: format!("horizon.{name}"),
                value: fre_model::number::shown(t_end),
                reason: format!("a run to it with dt = {}: {}", p.dt, e.reason),
            })?;
        }
        Ok(())
    }

    /// Runs `params` (their own `t_end` ignored) by this horizon.
    pub fn run(
        &self,
        params: &[Params],
        thresholds: &RegimeThresholds,
        backend: &Backend,
    ) -> Result<(Vec<Extended>, HorizonCost), BackendError> {
        let start = self.first();
        let params: Vec<Params> = params
            .iter()
            .map(|p| Params {
                t_end: start,
                ..p.clone()
            })
            .collect();
        if self.until == "horizon" {
            let records = backend.run(&params)?;
            let cost = HorizonCost {
                rounds: 1,
                runs: params.len(),
                instance_steps: params.iter().map(|p| p.n_steps() as u64).sum(),
            };
            let ext = records
                .into_iter()
                .map(|record| Extended {
                    stop: if record.is_ok() {
                        StopReason::Horizon
                    } else {
                        StopReason::NonFinite
                    },
                    record,
                    t_end_s: start,
                })
                .collect();
            return Ok((ext, cost));
        }
        run_until_settled(&params, self.max_s, thresholds, backend)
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

/// Why a run of `p` (its `t_end` the horizon it ran to) that ended with record `r` stops there,
/// or `None` when it goes on to a longer horizon (module docs).
pub fn stop_reason(
    r: &SummaryRecord,
    p: &Params,
    thresholds: &RegimeThresholds,
    max_s: f64,
) -> Option<StopReason> {
    if !r.is_ok() {
        Some(StopReason::NonFinite)
    } else if settled(r, p, thresholds) {
        Some(StopReason::Settled)
    } else if decided_stall(r, p, thresholds) {
        Some(StopReason::Stalled)
    } else if decided_collapse(r, p, thresholds) {
        Some(StopReason::Collapsed)
    } else if p.t_end >= max_s {
        Some(StopReason::Max)
    } else {
        None
    }
}

/// The horizons an instance starting at `t_end` may run to: doubled, up to `max_s`.
pub fn schedule(t_end: f64, max_s: f64) -> Vec<f64> {
    let mut horizons = vec![t_end];
    while let Some(&last) = horizons.last().filter(|&&h| h < max_s) {
        horizons.push((2.0 * last).min(max_s));
    }
    horizons
}

/// Runs each of `params` from its own `t_end`, doubling the horizon of those that have not
/// settled up to `max_s` (module docs). Returns each instance's record, horizon and stop, in
/// input order, and what it cost.
///
/// An instance that goes on continues from its state at the horizon it passed
/// ([`Backend::run_continued`]): it never reruns a step, and costs exactly its final horizon's
/// steps. Where a maximum caps a doubling below 1.6× (the last horizon's [5T/8, T] window
/// would begin before the previous horizon), or a schedule is longer than the backend
/// continues at once, the schedule is cut there and the instances left run again from the
/// start through the rest.
pub fn run_until_settled(
    params: &[Params],
    max_s: f64,
    thresholds: &RegimeThresholds,
    backend: &Backend,
) -> Result<(Vec<Extended>, HorizonCost), BackendError> {
    run_schedules(params, max_s, thresholds, backend, None)
}

/// What [`run_past_first`] ran: each instance's record at its own `t_end`, and, for those that
/// went on, where they stopped.
pub struct RunPastFirst {
    pub first: Vec<SummaryRecord>,
    /// `None` for an instance that stopped at its first horizon.
    pub extended: Vec<Option<Extended>>,
    /// The instance-steps run beyond the first horizons: all of `cost`'s but the first
    /// records' own (a segment rerun from the start where a schedule is cut counts here too).
    pub beyond_instance_steps: u64,
    /// Every instance-step, the first horizons' included.
    pub cost: HorizonCost,
}

/// Runs each of `params` to its own `t_end` and, where `goes_on` says so of its record there,
/// on until settled (or decided) up to `max_s`, continued from its state there: one run that
/// gives both the records of a fixed horizon and the longer runs a later question needs of the
/// ones that had not settled (the decision's horizon stage). An instance that goes non-finite
/// stops where it does. Each record is bit for bit a direct run to its own horizon.
pub fn run_past_first(
    params: &[Params],
    max_s: f64,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    goes_on: &(dyn Fn(&SummaryRecord, &Params) -> bool + Sync),
) -> Result<RunPastFirst, BackendError> {
    let first = std::sync::Mutex::new(vec![None; params.len()]);
    let (ext, cost) = run_schedules(params, max_s, thresholds, backend, Some((goes_on, &first)))?;
    let first = first.into_inner().unwrap_or_else(|e| e.into_inner());
    let mut out = RunPastFirst {
        first: Vec::with_capacity(params.len()),
        extended: Vec::with_capacity(params.len()),
        beyond_instance_steps: 0,
        cost,
    };
    for ((p, e), f) in params.iter().zip(ext).zip(first) {
        if e.t_end_s == p.t_end {
            out.first.push(e.record);
            out.extended.push(None);
        } else {
            out.first.push(f.expect("a record at the first horizon"));
            out.extended.push(Some(e));
        }
    }
    let first_steps: u64 = out.first.iter().map(|r| r.steps_run as u64).sum();
    out.beyond_instance_steps = out.cost.instance_steps - first_steps;
    Ok(out)
}

/// The first horizon's rule and its records, for [`run_past_first`].
type FirstHorizon<'a> = (
    &'a (dyn Fn(&SummaryRecord, &Params) -> bool + Sync),
    &'a std::sync::Mutex<Vec<Option<SummaryRecord>>>,
);

/// [`run_until_settled`], or with `first` [`run_past_first`]: at each instance's first
/// horizon `first`'s rule says whether it goes on (in place of [`stop_reason`]), and its
/// record there is kept.
fn run_schedules(
    params: &[Params],
    max_s: f64,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    first: Option<FirstHorizon<'_>>,
) -> Result<(Vec<Extended>, HorizonCost), BackendError> {
    let mut out: Vec<Option<Extended>> = vec![None; params.len()];
    let mut cost = HorizonCost::default();
    // Where an instance stops at its first horizon: `first`'s rule there, else the settled
    // test's reasons.
    let stop_at = |r: &SummaryRecord, p: &Params, at_first: bool| match first {
        Some((goes_on, _)) if at_first => {
            if !r.is_ok() {
                Some(StopReason::NonFinite)
            } else if !goes_on(r, p) {
                Some(StopReason::Settled)
            } else if p.t_end >= max_s {
                Some(StopReason::Max)
            } else {
                None
            }
        }
        _ => stop_reason(r, p, thresholds, max_s),
    };
    // Instances of one schedule of step counts run together, segment by continuable segment.
    let mut groups: std::collections::BTreeMap<Vec<u32>, Vec<usize>> = Default::default();
    for (i, p) in params.iter().enumerate() {
        let steps = schedule_steps(p, &schedule(p.t_end, max_s));
        groups.entry(steps).or_default().push(i);
    }
    let most = backend.continued_horizons();
    for (steps, members) in groups {
        let horizons = schedule(params[members[0]].t_end, max_s);
        let mut left = members;
        let mut from = 0;
        while !left.is_empty() {
            let mut to = from + 1;
            while to < steps.len() && to - from < most && continuable(&steps[from..=to]) {
                to += 1;
            }
            let segment = &horizons[from..to];
            let batch: Vec<Params> = left.iter().map(|&i| params[i].clone()).collect();
            let at = |k: usize, h: usize| Params {
                t_end: segment[h],
                ..batch[k].clone()
            };
            let at_first = |h: usize| from == 0 && h == 0;
            let stop = |k: usize, h: usize, r: &SummaryRecord| {
                if let Some((_, kept)) = first.filter(|_| at_first(h)) {
                    kept.lock().unwrap_or_else(|e| e.into_inner())[left[k]] = Some(r.clone());
                }
                stop_at(r, &at(k, h), at_first(h)).is_some()
            };
            let records = backend.run_continued(&batch, segment, &stop)?;
            cost.rounds += 1;
            cost.runs += batch.len();
            let mut next = Vec::new();
            for (k, (r, h)) in records.into_iter().enumerate() {
                cost.instance_steps += r.steps_run as u64;
                let p = at(k, h);
                match stop_at(&r, &p, at_first(h)) {
                    Some(stop) => {
                        out[left[k]] = Some(Extended {
                            t_end_s: p.t_end,
                            record: r,
                            stop,
                        })
                    }
                    None => next.push(left[k]),
                }
            }
            // The ones left reached the segment's end undecided: on from the next horizon.
            left = next;
            from = to;
        }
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
    use fre_model::{Precision, Scenario};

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
                other => panic!("no run here stops {other:?}"),
            }
        }
        assert!(
            ext[1].t_end_s > 2.0,
            "the cold walls need longer: {:?}",
            ext[1].t_end_s
        );
        // Continued, never rerun: the cost is exactly the steps the records ran, each its
        // final horizon's, in one round.
        let steps: u64 = ext.iter().map(|e| e.record.steps_run as u64).sum();
        assert_eq!(cost.instance_steps, steps);
        let final_steps: u64 = ext
            .iter()
            .map(|e| (e.t_end_s / base.dt).round() as u64)
            .sum();
        assert_eq!(steps, final_steps);
        assert_eq!((cost.rounds, cost.runs), (1, params.len()));
    }
}

#[cfg(test)]
mod past_first_tests {
    use super::*;
    use fre_model::{Precision, Scenario};

    /// One run gives the fixed horizon's records and the longer runs of those that go on: each
    /// first record the direct run at `t_end`, each longer one what running it until settled
    /// from twice `t_end` gives (the decision's rerun), and the steps beyond the first horizons
    /// exactly those the longer runs add.
    #[test]
    fn the_records_at_the_first_horizon_and_the_longer_runs_come_from_one_continued_run() {
        let base = Scenario::builtin_baseline(&["t_end=2".into()])
            .unwrap()
            .params;
        let params = [
            Params {
                t_wall0: Some(300.0),
                ..base.clone()
            },
            Params {
                tau0: 20.0,
                t_core0: None,
                ..base.clone()
            },
            base.clone(),
        ];
        let th = RegimeThresholds::default();
        let backend = Backend::Cpu(Precision::F64);
        // Goes on where the first record is not settled, as the decision asks.
        let goes_on = |r: &SummaryRecord, p: &Params| !settled(r, p, &th);
        let run = run_past_first(&params, 16.0, &th, &backend, &goes_on).unwrap();
        let direct = backend.run(&params).unwrap();
        assert_eq!(run.first, direct);
        let went_on: Vec<Params> = params
            .iter()
            .zip(&run.extended)
            .filter(|(_, e)| e.is_some())
            .map(|(p, _)| Params {
                t_end: 2.0 * p.t_end,
                ..p.clone()
            })
            .collect();
        assert!(!went_on.is_empty(), "some design has not settled at 2 s");
        let (rerun, _) = run_until_settled(&went_on, 16.0, &th, &backend).unwrap();
        let extended: Vec<&Extended> = run.extended.iter().flatten().collect();
        assert_eq!(extended.len(), rerun.len());
        for (e, r) in extended.iter().zip(&rerun) {
            assert_eq!(**e, *r);
        }
        let past: u64 = extended
            .iter()
            .map(|e| (e.record.steps_run - 2000) as u64)
            .sum();
        assert_eq!(run.beyond_instance_steps, past);
    }
}

#[cfg(test)]
mod schedule_tests {
    use super::*;
    use fre_model::{Precision, Scenario};

    #[test]
    fn a_doubling_capped_below_1_6x_reruns_only_the_last_segment() {
        assert_eq!(schedule(1.0, 5.0), [1.0, 2.0, 4.0, 5.0]);
        assert_eq!(schedule(2.0, 2.0), [2.0]);
        assert!(continuable(&[1000, 2000, 4000, 7000]));
        assert!(!continuable(&[1000, 2000, 4000, 5000]));
        let base = Scenario::builtin_baseline(&["t_end=1".into()])
            .unwrap()
            .params;
        let cold = Params {
            t_wall0: Some(300.0),
            ..base.clone()
        };
        let quick = Params {
            t_wall0: Some(411.0),
            t_core0: Some(485.0),
            omega0: 25.0,
            ..base.clone()
        };
        let params = [quick, cold, base];
        let th = RegimeThresholds::default();
        for precision in [Precision::F64, Precision::F32] {
            let backend = Backend::Cpu(precision);
            let (ext, cost) = run_until_settled(&params, 5.0, &th, &backend).unwrap();
            let mut rerun_steps = 0;
            for (p, e) in params.iter().zip(&ext) {
                let at = Params {
                    t_end: e.t_end_s,
                    ..p.clone()
                };
                assert_eq!(backend.run(&[at]).unwrap()[0], e.record, "{} s", e.t_end_s);
                if e.t_end_s == 5.0 {
                    // Through 1, 2 and 4 s continued, then from the start to 5 s.
                    rerun_steps += 4000;
                }
            }
            assert!(
                rerun_steps > 0,
                "one instance must reach the capped horizon"
            );
            let steps: u64 = ext.iter().map(|e| e.record.steps_run as u64).sum();
            assert_eq!(cost.instance_steps, steps + rerun_steps);
            assert_eq!(cost.rounds, 2);
        }
    }
}

#[cfg(test)]
mod stall_tests {
    use super::*;
    use fre_model::{Precision, Scenario};

    /// The baseline with no EM torque, walls that start just above t_min under a hot core, and
    /// per-event injection (a chamber at rest draws no water, so its wall warms toward the
    /// core): a rotor given a small push coasts into an arc and rests there, and whether it
    /// ever moves again depends on how hot its walls can get.
    fn warming_at_rest(tau0: f64, omega0: f64) -> Params {
        Scenario::builtin_baseline(&[
            "tau_em_max=0".into(),
            "injection=per_event".into(),
            "t_wall0=215".into(),
            "t_core0=600".into(),
            "t_source=600".into(),
            format!("tau0={tau0}"),
            format!("omega0={omega0}"),
            "t_end=2".into(),
        ])
        .unwrap()
        .params
    }

    fn run_to(p: &Params, t_end: f64, precision: Precision) -> SummaryRecord {
        Backend::Cpu(precision)
            .run(&[Params { t_end, ..p.clone() }])
            .unwrap()
            .remove(0)
    }

    #[test]
    fn a_rotor_at_rest_that_its_hottest_walls_could_move_is_not_decided_and_does_move() {
        let th = RegimeThresholds::default();
        let p = warming_at_rest(5.0, 0.4);
        for precision in [Precision::F64, Precision::F32] {
            let r = run_to(&p, 2.0, precision);
            // At rest through the final quarter, walls hot, a chamber in its arc: the bound at
            // its angle applies, and it is above τ0 (the walls warm from ~260 °C toward 600).
            assert!(r.omega_max == 0.0 && r.omega_final == 0.0, "{r:?}");
            assert!(r.t_wall_min > p.t_min && r.tau_th_min > 0.0, "{r:?}");
            assert!(
                r.tau_th_min < p.tau0,
                "held by its load now: {}",
                r.tau_th_min
            );
            let bound = thermal_bound_at_rest(&r, &p);
            assert!(bound > p.tau0, "{bound}");
            assert!(!decided_stall(&r, &p, &th), "{precision:?}");
            // And rightly so: by 30 s the warmer walls have moved it.
            let later = run_to(&p, 30.0, precision);
            assert!(later.omega_final > 1.0, "{}", later.omega_final);
        }
    }

    #[test]
    fn a_rotor_at_rest_that_nothing_can_move_stops_stalled_early_and_never_moves() {
        let th = RegimeThresholds::default();
        // Parked between arcs (τ_th = 0 where it rests) with no EM torque; and the baseline's
        // stalls of a 6 × 6 t_source × tau0 grid (tau0 20 N m, above its 11.5 N m cap), which
        // ran to the maximum before this bound.
        let parked = warming_at_rest(5.6, 1.0);
        let mut params = vec![parked];
        for t_source in [460.0, 540.0, 700.0] {
            let p = Scenario::builtin_baseline(&[
                format!("t_source={t_source}"),
                "t_core0=null".into(),
                "tau0=20".into(),
                "t_end=4".into(),
            ])
            .unwrap()
            .params;
            params.push(p);
        }
        for precision in [Precision::F64, Precision::F32] {
            let backend = Backend::Cpu(precision);
            let (ext, _) = run_until_settled(&params, 40.0, &th, &backend).unwrap();
            for (p, e) in params.iter().zip(&ext) {
                assert_eq!(e.stop, StopReason::Stalled, "{precision:?} {e:?}");
                assert!(
                    e.t_end_s < 40.0,
                    "decided before the maximum: {}",
                    e.t_end_s
                );
                assert_eq!(e.record, run_to(p, e.t_end_s, precision));
                // The verdict holds: run directly to the maximum, it is still at rest.
                let max = run_to(p, 40.0, precision);
                assert_eq!(max.omega_final, 0.0, "{precision:?}");
                assert_eq!(max.omega_max, 0.0, "{precision:?}");
            }
        }
    }
}
