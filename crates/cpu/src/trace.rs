//! Dense-trace mode for one instance: every k-th step's start state and torques.

use serde::Serialize;

use super::integrate::{integrate, StepView};
use fre_model::lanes::{HasLanes, Lanes};
use fre_model::{Params, Precision, Real, SummaryRecord};

/// One row of the dense trace: the state at the start of a step and what the step computed.
#[derive(Clone, Debug, Serialize)]
pub struct TraceSample {
    /// Time, s.
    pub t: f64,
    /// Unwrapped rotor angle, rad.
    pub theta: f64,
    pub omega: f64,
    pub tau_th: f64,
    /// EM torque acting on the rotor.
    pub tau_em: f64,
    /// The controller's clamped command τ_EM of step 5 (before any per-coil cap).
    pub tau_em_cmd: f64,
    /// The command u before the clamp (step 5, with the integral term), N m.
    pub command: f64,
    /// The governor's integral I at the start of the step, rad (step 12).
    pub integral: f64,
    /// Whether the integrator was held on this step (its anti-windup).
    pub integrator_held: bool,
    /// Each chamber's thermal torque τ_th,i and each coil's EM torque τ_EM,i (after the cap).
    pub tau_th_i: Vec<f64>,
    pub tau_em_coil: Vec<f64>,
    pub tau_fr: f64,
    pub tau_load: f64,
    /// Wall temperatures T_1..T_N, °C.
    pub t_wall: Vec<f64>,
    pub t_core: f64,
    /// Cumulative energies at the start of the step, J.
    pub e_th: f64,
    pub e_em: f64,
    pub e_fr: f64,
    pub e_load: f64,
}

/// A dense trace and the run's record (the same record the ensemble gives).
#[derive(Clone, Debug)]
pub struct Trace {
    pub n_chambers: usize,
    pub every: u32,
    pub samples: Vec<TraceSample>,
    pub record: SummaryRecord,
}

/// The traced instance runs alone in lane 0 of its precision's vector type: the same code, and
/// so the same record, as in an ensemble.
const LANE: usize = 0;

fn sample<V: Lanes>(v: StepView<'_, V>, n: usize) -> TraceSample {
    let s = v.state;
    let get = |x: V| x.lane(LANE).wide();
    let turn = std::f64::consts::TAU;
    TraceSample {
        t: s.step as f64 * get(v.dt),
        theta: get(s.revolutions) * turn + get(s.theta),
        omega: get(s.omega),
        tau_th: get(v.torques.tau_th),
        tau_em: get(v.torques.tau_em),
        tau_em_cmd: get(v.torques.tau_em_cmd),
        command: get(v.torques.command),
        integral: get(s.integral),
        // A true lane is all ones: NaN as a float.
        integrator_held: get(v.torques.integrator_held).is_nan(),
        tau_th_i: v.scratch.tau_th_i()[..n].iter().map(|&t| get(t)).collect(),
        tau_em_coil: v.scratch.tau_em_coil()[..n]
            .iter()
            .map(|&t| get(t))
            .collect(),
        tau_fr: get(v.torques.tau_fr),
        tau_load: get(v.torques.tau_load),
        t_wall: s.t_wall[..n].iter().map(|&t| get(t)).collect(),
        t_core: get(s.t_core),
        e_th: get(v.sums.e_th.value()),
        e_em: get(v.sums.e_em.value()),
        e_fr: get(v.sums.e_fr.value()),
        e_load: get(v.sums.e_load.value()),
    }
}

fn trace_in<R: HasLanes>(p: &Params, every: u32) -> Trace {
    let n = p.n_chambers as usize;
    let every = every.max(1);
    let mut samples = Vec::with_capacity((p.n_steps() / every) as usize + 1);
    let record = integrate::<R::Vector>(std::slice::from_ref(p), every, |v| {
        samples.push(sample(v, n))
    })
    .remove(LANE);
    Trace {
        n_chambers: n,
        every,
        samples,
        record,
    }
}

/// The most rows a dense trace keeps (about 60 MB of CSV at six chambers): a longer run keeps
/// every k-th step, the smallest k that fits (see [`bounded_every`]).
pub const MAX_TRACE_ROWS: u32 = 200_000;

/// The stride of a trace of `p` asked to keep every `every`-th step: `every`, or the smallest
/// larger stride that keeps the trace within [`MAX_TRACE_ROWS`].
pub fn bounded_every(p: &Params, every: u32) -> u32 {
    every.max(1).max(p.n_steps().div_ceil(MAX_TRACE_ROWS))
}

/// Runs one instance and keeps every `every`-th step (`every` ≥ 1).
pub fn simulate_traced(p: &Params, precision: Precision, every: u32) -> Trace {
    match precision {
        Precision::F32 => trace_in::<f32>(p, every),
        Precision::F64 => trace_in::<f64>(p, every),
    }
}
