//! Dense-trace mode for one instance: every k-th step's start state and torques.

use serde::Serialize;

use super::integrate::{integrate, StepView};
use crate::model::{Params, Precision, Real, SummaryRecord};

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

fn sample<R: Real>(v: StepView<'_, R>, n: usize) -> TraceSample {
    let s = v.state;
    let turn = std::f64::consts::TAU;
    TraceSample {
        t: s.step as f64 * v.dt.wide(),
        theta: s.revolutions as f64 * turn + s.theta.wide(),
        omega: s.omega.wide(),
        tau_th: v.torques.tau_th.wide(),
        tau_em: v.torques.tau_em.wide(),
        tau_fr: v.torques.tau_fr.wide(),
        tau_load: v.torques.tau_load.wide(),
        t_wall: s.t_wall[..n].iter().map(|t| t.wide()).collect(),
        t_core: s.t_core.wide(),
        e_th: v.sums.e_th.value().wide(),
        e_em: v.sums.e_em.value().wide(),
        e_fr: v.sums.e_fr.value().wide(),
        e_load: v.sums.e_load.value().wide(),
    }
}

fn trace_in<R: Real>(p: &Params, every: u32) -> Trace {
    let n = p.n_chambers as usize;
    let every = every.max(1);
    let mut samples = Vec::with_capacity((p.n_steps() / every) as usize + 1);
    let record = integrate::<R>(p, every, |v| samples.push(sample(v, n)));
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
