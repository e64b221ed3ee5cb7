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
