//! MODEL.md's step written again, plainly, in f64, for the configurations the governor's tests
//! use (paper injection, no per-coil cap, so that only the total EM torque moves the rotor and
//! the coil distribution does not enter): the independent computation fre's governor is
//! held to. It follows the contract's text, not fre's code: divisions where fre multiplies by
//! reciprocals, one loop per step, the sampled governor of "The governor as a sampled
//! controller" as its own branch (the command held between sample steps, the derivative taken
//! between samples over t_s, the integral advanced only at samples).

use fre::model::Params;

/// What the test's own step computed: per step and as the record reports it.
pub struct LocalRun {
    /// ω at the start of every step.
    pub speeds: Vec<f64>,
    /// The command u in effect on every step (held between samples).
    pub commands: Vec<f64>,
    /// I at the start of every step.
    pub integrals: Vec<f64>,
    /// E_EM, J.
    pub e_em: f64,
    /// I after the last step.
    pub i_final: f64,
    /// Held sample steps over sample steps.
    pub integrator_held_fraction: f64,
    /// Final-quarter steps with u at or above the cap over final-quarter steps.
    pub em_saturated_fraction: f64,
    /// ε_ω of eq. (39) over the final quarter.
    pub eps_omega: f64,
    /// ω after the last step.
    pub omega_final: f64,
}

/// Runs `p` with the contract's step; `hold` false drops the integrator's anti-windup (the
/// variant the contract's governor is compared with).
pub fn local_run(p: &Params, hold: bool) -> LocalRun {
    let n = p.n_chambers as usize;
    let tau = std::f64::consts::TAU;
    let pulse = |phi: f64| 4.0 * phi * (1.0 - phi) * (-2.0 * phi).exp();
    let n_steps = (p.t_end / p.dt).round() as usize;
    // The governor's period and the steps per sample, as MODEL.md defines them.
    let t_s = p.t_s.unwrap_or(p.dt);
    let n_s = ((t_s / p.dt).round() as usize).max(1);
    let t_s = if n_s == 1 { p.dt } else { t_s };
    let alpha = t_s / (p.kd_filter_tau + t_s);
    let final_quarter = (3 * n_steps).div_ceil(4);

    let (mut theta, mut omega, mut integral) = (0.0f64, p.omega0, 0.0f64);
    let mut walls = vec![p.t_wall_initial(); n];
    let mut core = p.t_core_initial();
    let (mut base_at_sample, mut d_prev, mut u_held) = (0.0, 0.0, 0.0);
    let (mut e_em, mut held_samples, mut samples, mut saturated, mut err_sq) =
        (0.0, 0usize, 0usize, 0usize, 0.0);
    let mut run = LocalRun {
        speeds: Vec::new(),
        commands: Vec::new(),
        integrals: Vec::new(),
        e_em: 0.0,
        i_final: 0.0,
        integrator_held_fraction: 0.0,
        em_saturated_fraction: 0.0,
        eps_omega: 0.0,
        omega_final: 0.0,
    };
    for k in 0..n_steps {
        run.speeds.push(omega);
        run.integrals.push(integral);
        let mut tau_i = vec![0.0; n];
        let (mut q_cw_sum, mut new_walls) = (0.0, walls.clone());
        for i in 0..n {
            let t_i = walls[i];
            let dtheta = (theta - i as f64 * tau / n as f64).rem_euclid(tau);
            let active = dtheta < p.theta_pw() && t_i > p.t_min;
            let q = p.m_inj * (p.c_water * (t_i - p.t_inj) + p.h_vap);
            let pressure = (p.eta_th * q / p.v_ch).min(p.p_max);
            if active {
                tau_i[i] = pressure * pulse(dtheta / p.theta_pw()) * p.a_vane * p.r_rotor;
            }
            let q_cw = p.k_cw * (core - t_i).max(0.0);
            let q_cool = p.k_cool * (t_i - p.t_amb);
            let q_inj = if active { q } else { 0.0 };
            q_cw_sum += q_cw;
            new_walls[i] = t_i + p.dt * (q_cw - q_cool - q_inj) / p.c_wall;
        }
        let tau_th: f64 = tau_i.iter().sum();
        let tau_fr = p.k_drag * omega * omega.abs() + p.k_bearing * omega;
        let tau_load = p.tau0 + p.k_load * omega;
        let base = tau_th - tau_fr - tau_load;
        if k % n_s == 0 {
            // A sample step: steps 5 and 12 with t_s in place of dt.
            samples += 1;
            let d_raw = if k == 0 {
                0.0
            } else {
                (base - base_at_sample) / t_s
            };
            let d = d_prev + alpha * (d_raw - d_prev);
            let e = p.omega_target - omega;
            let u = p.kp * (p.tau_target - base) + p.kw * e + p.ki * integral - p.kd * d;
            let held = hold && ((u > p.tau_em_max && e > 0.0) || (u < 0.0 && e < 0.0));
            if p.ki != 0.0 {
                held_samples += held as usize;
                if !held {
                    integral += t_s * e;
                }
            }
            (u_held, base_at_sample, d_prev) = (u, base, d);
        }
        run.commands.push(u_held);
        let tau_em = u_held.clamp(0.0, p.tau_em_max);
        let next = (omega + p.dt * (tau_th + tau_em - tau_fr - tau_load) / p.inertia).max(0.0);
        let dtheta_step = 0.5 * p.dt * (omega + next);
        e_em += tau_em * dtheta_step;
        if k >= final_quarter {
            saturated += (u_held >= p.tau_em_max) as usize;
            err_sq += (omega - p.omega_target).powi(2);
        }
        theta = (theta + dtheta_step).rem_euclid(tau);
        core += p.dt * (p.k_input * (p.t_source - core) - q_cw_sum) / p.c_core;
        walls = new_walls;
        omega = next;
    }
    run.e_em = e_em;
    run.i_final = integral;
    run.integrator_held_fraction = held_samples as f64 / samples as f64;
    run.em_saturated_fraction = saturated as f64 / (n_steps - final_quarter) as f64;
    run.eps_omega = (4.0 / n_steps as f64 * err_sq).sqrt();
    run.omega_final = omega;
    run
}
