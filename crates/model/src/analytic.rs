//! Closed-form results of the paper that tests and boundary plots compare simulations with.

use super::params::Params;
use super::pulse::pulse_arc_mean;

/// Flash energy of one injection at wall temperature `t_wall`, eq. (14), J.
pub fn flash_energy(p: &Params, t_wall: f64) -> f64 {
    p.m_inj * (p.c_water * (t_wall - p.t_inj) + p.h_vap)
}

/// Peak chamber pressure at wall temperature `t_wall`, eq. (15), Pa.
pub fn peak_pressure(p: &Params, t_wall: f64) -> f64 {
    (p.eta_th * flash_energy(p, t_wall) / p.v_ch).min(p.p_max)
}

/// Cycle-averaged thermal torque τ̄_th with every wall at `t_wall`, N m:
/// P·a_vane·r_rotor·mean(f)·θ_pw/(2π/N), zero when the walls are not above t_min.
pub fn mean_thermal_torque(p: &Params, t_wall: f64) -> f64 {
    if t_wall <= p.t_min {
        return 0.0;
    }
    let duty = p.theta_pw() / (std::f64::consts::TAU / p.n_chambers as f64);
    peak_pressure(p, t_wall) * p.a_vane * p.r_rotor * pulse_arc_mean() * duty
}

/// Proposition 4.1: the equilibrium speed of a purely thermal drive, the positive root of
/// τ̄_th = k_drag·ω² + (k_bearing + k_load)·ω + τ0. `None` when τ̄_th ≤ τ0 (no positive root).
pub fn thermal_equilibrium_speed(p: &Params, tau_th_mean: f64) -> Option<f64> {
    let excess = tau_th_mean - p.tau0;
    if excess <= 0.0 {
        return None;
    }
    let b = p.k_bearing + p.k_load;
    if p.k_drag == 0.0 {
        return (b > 0.0).then(|| excess / b);
    }
    // Citardauq form: no cancellation when k_drag·excess ≪ b².
    Some(2.0 * excess / (b + (b * b + 4.0 * p.k_drag * excess).sqrt()))
}

/// Stall condition (40): even at full EM assist the constant load cannot be overcome,
/// τ̄_th + τ_EM^max < τ0.
pub fn stalls(p: &Params, tau_th_mean: f64) -> bool {
    tau_th_mean + p.tau_em_max < p.tau0
}

/// Total friction and load torque at speed ω, eqs. (9–10), N m.
pub fn demand_torque(p: &Params, omega: f64) -> f64 {
    p.k_drag * omega * omega.abs() + p.k_bearing * omega + p.tau0 + p.k_load * omega
}

/// Settled wall and core temperatures of a turning rotor (Section 9.1), °C: the heat balances
/// (4)–(6) with their time derivatives zero and the injection sink averaged over a revolution.
/// Every chamber spends θ_pw/2π of the time in its arc; there it draws Q_i (paper reading: m_inj
/// as kg/s) or Q_i·ω/θ_pw at ω = ω_target (per event). Q_i is linear in T_i, so the balance
/// is linear: T_w·(k_cw + k_cool + g − N·k_cw²/K) = k_cw·k_input·T_s/K + k_cool·T_amb − q0 with
/// K = k_input + N·k_cw, g + q0/T_w the averaged sink. Chambers that would settle at or below
/// t_min stop injecting; this estimate does not model that gate (it marks the collapse side).
pub fn equilibrium_temperatures(p: &Params) -> (f64, f64) {
    let (g, q0) = injection_sink(p);
    let n = p.n_chambers as f64;
    let k = p.k_input + n * p.k_cw;
    let t_wall = (p.k_cw * p.k_input * p.t_source / k + p.k_cool * p.t_amb - q0)
        / (p.k_cw + p.k_cool + g - n * p.k_cw * p.k_cw / k);
    let t_core = (p.k_input * p.t_source + n * p.k_cw * t_wall) / k;
    (t_wall, t_core)
}

/// How many °C the settled walls gain per °C of source, dT_w/dT_s of
/// [`equilibrium_temperatures`]: k_cw·k_input / (k_input·(k_cw + k_cool + g) + N·k_cw·(k_cool + g)),
/// which is at most 1 for any non-negative conductances and sink slope g (the denominator is
/// k_input·k_cw plus non-negative terms). So a drop of ΔT in the source cools the settled
/// walls by at most ΔT.
pub fn wall_source_slope(p: &Params) -> f64 {
    let (g, _) = injection_sink(p);
    let n = p.n_chambers as f64;
    p.k_cw * p.k_input / (p.k_input * (p.k_cw + p.k_cool + g) + n * p.k_cw * (p.k_cool + g))
}

/// The revolution-averaged injection sink of one chamber as g·T_w + q0 (W).
fn injection_sink(p: &Params) -> (f64, f64) {
    let in_arc = p.theta_pw() / std::f64::consts::TAU;
    let rate = match p.injection {
        super::params::Injection::Paper => in_arc,
        super::params::Injection::PerEvent => p.omega_target / std::f64::consts::TAU,
    };
    let g = rate * p.m_inj * p.c_water;
    let q0 = rate * p.m_inj * (p.h_vap - p.c_water * p.t_inj);
    (g, q0)
}

/// The source temperature at which the settled walls reach t_min: below it the chambers go dark
/// (thermal collapse, Section 9.4), °C.
pub fn collapse_source_temperature(p: &Params) -> f64 {
    let (g, q0) = injection_sink(p);
    let n = p.n_chambers as f64;
    let k = p.k_input + n * p.k_cw;
    (p.t_min * (p.k_cw + p.k_cool + g - n * p.k_cw * p.k_cw / k) - p.k_cool * p.t_amb + q0) * k
        / (p.k_cw * p.k_input)
}

/// Stall condition (40) at the settled wall temperature: the constant load above which even
/// full EM assist cannot turn the rotor, τ0* = τ̄_th(T_w,eq) + τ_EM^max, N m.
pub fn stall_load(p: &Params) -> f64 {
    mean_thermal_torque(p, equilibrium_temperatures(p).0) + p.tau_em_max
}

/// Section 9.1's first steady-state condition solved for the load: the largest τ0 at which
/// thermal torque plus full EM assist still meets the demand at ω_target, N m.
pub fn steady_state_load(p: &Params) -> f64 {
    let demand_without_tau0 = demand_torque(p, p.omega_target) - p.tau0;
    stall_load(p) - demand_without_tau0
}
