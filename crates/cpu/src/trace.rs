//! Dense-trace mode for one instance: every k-th step's start state and torques (the rows
//! `model::trace` describes), on the CPU, the backend that can stop inside a run.

use super::integrate::{integrate, StepView};
use fre_model::lanes::{HasLanes, Lanes};
use fre_model::trace::{Trace, TraceSample};
use fre_model::{Params, Precision, Real};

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

/// Runs one instance and keeps every `every`-th step (`every` ≥ 1).
pub fn simulate_traced(p: &Params, precision: Precision, every: u32) -> Trace {
    match precision {
        Precision::F32 => trace_in::<f32>(p, every),
        Precision::F64 => trace_in::<f64>(p, every),
    }
}
