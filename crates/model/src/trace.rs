//! What a dense trace of one run holds: every k-th step's start state and what the step
//! computed, with the run's record. The CPU backend makes it (`fre_cpu::simulate_traced`);
//! `fre run` writes it as `trace.csv` and the reports draw it.

use serde::Serialize;

use super::params::Params;
use super::record::SummaryRecord;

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

/// The most rows a dense trace keeps (about 60 MB of CSV at six chambers): a longer run keeps
/// every k-th step, the smallest k that fits (see [`bounded_every`]).
pub const MAX_TRACE_ROWS: u32 = 200_000;

/// The stride of a trace of `p` asked to keep every `every`-th step: `every`, or the smallest
/// larger stride that keeps the trace within [`MAX_TRACE_ROWS`].
pub fn bounded_every(p: &Params, every: u32) -> u32 {
    every.max(1).max(p.n_steps().div_ceil(MAX_TRACE_ROWS))
}
