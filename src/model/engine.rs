//! One forward-Euler step of one engine instance, exactly in the order of MODEL.md
//! ("One step, in this order"), generic over the precision.
//!
//! The WGSL kernel (`shaders/engine.wgsl`) is a line-by-line transcription of [`step`]: keep the
//! two in the same order of operations, so that CPU-f32 and the GPU round alike.

use super::params::{Distribution, Injection, Params, MAX_CHAMBERS};
use super::pulse::pulse;
use super::real::{CompensatedSum, Real};

/// Below this Σw (N m/s) the slope rule falls back to the proportional rule (MODEL.md step 6).
pub const SLOPE_WEIGHT_EPS: f64 = 1e-9;
/// Below this Στ_th (N m) the proportional rule falls back to an equal split (MODEL.md step 6).
pub const PROPORTIONAL_EPS: f64 = 1e-12;

/// The parameters of one instance, rounded to the integration precision, plus the few derived
/// constants every backend computes on the host in f64 (so they round once, identically).
#[derive(Clone, Debug)]
pub struct Coeffs<R> {
    pub n_chambers: usize,
    /// 2π/N: chamber i's injection point is θ_0,i = i·delta_theta (i from 0).
    pub delta_theta: R,
    pub two_pi: R,
    pub theta_pw: R,
    pub r_rotor: R,
    pub a_vane: R,
    pub v_ch: R,
    pub t_source: R,
    pub t_amb: R,
    pub t_inj: R,
    pub t_min: R,
    pub m_inj: R,
    pub k_cw: R,
    pub k_cool: R,
    pub k_input: R,
    pub c_wall: R,
    pub c_core: R,
    pub eta_th: R,
    pub p_max: R,
    pub c_water: R,
    pub h_vap: R,
    pub per_event_injection: bool,
    pub inertia: R,
    pub k_drag: R,
    pub k_bearing: R,
    pub tau0: R,
    pub k_load: R,
    pub tau_em_max: R,
    pub kp: R,
    pub kd: R,
    pub kw: R,
    pub tau_target: R,
    pub omega_target: R,
    pub slope_distribution: bool,
    /// Per-coil cap; `None` means uncapped.
    pub tau_coil_max: Option<R>,
    /// α = dt/(kd_filter_tau + dt) of the derivative filter (1 for the paper's raw difference).
    pub deriv_alpha: R,
    pub dt: R,
    pub n_steps: u32,
    /// First step of the window [T/4, 5T/8): ceil(n/4).
    pub window1_start: u32,
    /// First step of the window [5T/8, T]: ceil(5n/8).
    pub window2_start: u32,
    /// First step of the final quarter [3T/4, T]: ceil(3n/4).
    pub final_quarter_start: u32,
}

/// First step k whose start time k·dt lies at or after `num/den` of the horizon (n steps).
pub fn window_start(n_steps: u32, num: u64, den: u64) -> u32 {
    ((n_steps as u64 * num).div_ceil(den)) as u32
}

impl<R: Real> Coeffs<R> {
    pub fn new(p: &Params) -> Self {
        let n = p.n_steps();
        let l = R::lit;
        Coeffs {
            n_chambers: p.n_chambers as usize,
            delta_theta: l(std::f64::consts::TAU / p.n_chambers as f64),
            two_pi: l(std::f64::consts::TAU),
            theta_pw: l(p.theta_pw()),
            r_rotor: l(p.r_rotor),
            a_vane: l(p.a_vane),
            v_ch: l(p.v_ch),
            t_source: l(p.t_source),
            t_amb: l(p.t_amb),
            t_inj: l(p.t_inj),
            t_min: l(p.t_min),
            m_inj: l(p.m_inj),
            k_cw: l(p.k_cw),
            k_cool: l(p.k_cool),
            k_input: l(p.k_input),
            c_wall: l(p.c_wall),
            c_core: l(p.c_core),
            eta_th: l(p.eta_th),
            p_max: l(p.p_max),
            c_water: l(p.c_water),
            h_vap: l(p.h_vap),
            per_event_injection: p.injection == Injection::PerEvent,
            inertia: l(p.inertia),
            k_drag: l(p.k_drag),
            k_bearing: l(p.k_bearing),
            tau0: l(p.tau0),
            k_load: l(p.k_load),
            tau_em_max: l(p.tau_em_max),
            kp: l(p.kp),
            kd: l(p.kd),
            kw: l(p.kw),
            tau_target: l(p.tau_target),
            omega_target: l(p.omega_target),
            slope_distribution: p.distribution == Distribution::Slope,
            tau_coil_max: p.tau_coil_max.map(l),
            deriv_alpha: l(p.dt / (p.kd_filter_tau + p.dt)),
            dt: l(p.dt),
            n_steps: n,
            window1_start: window_start(n, 1, 4),
            window2_start: window_start(n, 5, 8),
            final_quarter_start: window_start(n, 3, 4),
        }
    }
}

/// The state of one instance between steps.
#[derive(Clone, Debug)]
pub struct State<R> {
    /// Index k of the next step; step k covers [k·dt, (k+1)·dt).
    pub step: u32,
    /// Rotor angle θ, wrapped into [0, 2π).
    pub theta: R,
    /// Whole revolutions completed, so that θ keeps its precision in f32.
    pub revolutions: u32,
    pub omega: R,
    pub t_wall: [R; MAX_CHAMBERS],
    pub t_core: R,
    pub tau_base_prev: R,
    /// The derivative d of step 5 from the previous step (the filter's memory).
    pub deriv_prev: R,
    pub tau_th_prev: [R; MAX_CHAMBERS],
}

impl<R: Real> State<R> {
    pub fn initial(p: &Params) -> Self {
        let mut t_wall = [R::zero(); MAX_CHAMBERS];
        for t in t_wall.iter_mut().take(p.n_chambers as usize) {
            *t = R::lit(p.t_wall_initial());
        }
        State {
            step: 0,
            theta: R::zero(),
            revolutions: 0,
            omega: R::lit(p.omega0),
            t_wall,
            t_core: R::lit(p.t_core_initial()),
            tau_base_prev: R::zero(),
            deriv_prev: R::zero(),
            tau_th_prev: [R::zero(); MAX_CHAMBERS],
        }
    }

    /// Whether every state variable that feeds the next step is a finite number.
    pub fn is_finite(&self, n_chambers: usize) -> bool {
        self.omega.is_finite()
            && self.theta.is_finite()
            && self.t_core.is_finite()
            && self.tau_base_prev.is_finite()
            && self.deriv_prev.is_finite()
            && self.t_wall[..n_chambers].iter().all(|t| t.is_finite())
    }
}

/// Running sums and extremes of one instance, from which the summary record is made.
#[derive(Clone, Debug)]
pub struct Accumulators<R> {
    pub e_th: CompensatedSum<R>,
    pub e_em: CompensatedSum<R>,
    pub e_fr: CompensatedSum<R>,
    pub e_load: CompensatedSum<R>,
    pub e_th_window: [CompensatedSum<R>; 3],
    pub e_em_window: [CompensatedSum<R>; 3],
    pub e_coil: [CompensatedSum<R>; MAX_CHAMBERS],
    /// Heat ledger, J: what the source delivered, what the walls lost to ambient and to the
    /// injected water.
    pub heat_input: CompensatedSum<R>,
    pub heat_cool: CompensatedSum<R>,
    pub heat_inj: CompensatedSum<R>,
    // Final quarter [3T/4, T].
    pub fq_steps: u32,
    pub fq_speed_err_sq: CompensatedSum<R>,
    pub fq_omega_sum: CompensatedSum<R>,
    pub fq_omega_min: R,
    pub fq_omega_max: R,
    pub fq_wall_sum: CompensatedSum<R>,
    pub fq_wall_min: R,
    pub fq_in_arc: u32,
    pub fq_dark: u32,
    pub fq_em_saturated: u32,
    pub fq_tau_th_sum: CompensatedSum<R>,
    pub fq_tau_th_min: R,
    pub fq_tau_th_max: R,
    // Whole run.
    pub omega_peak: R,
    pub t_core_min: R,
    /// Steps on which ω' = max(0, ·) clipped: the only steps where the work–energy balance
    /// does not hold to rounding.
    pub omega_clamp_steps: u32,
}

impl<R: Real> Accumulators<R> {
    pub fn new(state: &State<R>) -> Self {
        let z = CompensatedSum::default();
        Accumulators {
            e_th: z,
            e_em: z,
            e_fr: z,
            e_load: z,
            e_th_window: [z; 3],
            e_em_window: [z; 3],
            e_coil: [z; MAX_CHAMBERS],
            heat_input: z,
            heat_cool: z,
            heat_inj: z,
            fq_steps: 0,
            fq_speed_err_sq: z,
            fq_omega_sum: z,
            fq_omega_min: R::infinity(),
            fq_omega_max: R::neg_infinity(),
            fq_wall_sum: z,
            fq_wall_min: R::infinity(),
            fq_in_arc: 0,
            fq_dark: 0,
            fq_em_saturated: 0,
            fq_tau_th_sum: z,
            fq_tau_th_min: R::infinity(),
            fq_tau_th_max: R::neg_infinity(),
            omega_peak: state.omega,
            t_core_min: state.t_core,
            omega_clamp_steps: 0,
        }
    }
}

/// What one step computed, for the dense trace. Torques in N m, all at the step's start state.
#[derive(Clone, Copy, Debug)]
pub struct StepTorques<R> {
    pub tau_th: R,
    /// The EM torque that acts on the rotor (after the per-coil cap, if any).
    pub tau_em: R,
    /// The controller's clamped command τ_EM of step 5.
    pub tau_em_cmd: R,
    pub tau_fr: R,
    pub tau_load: R,
}

/// Advances `s` by one step and adds the step to `acc`. Statistics use the values at the start
/// of the step (MODEL.md step 11).
#[inline(always)]
pub fn step<R: Real>(c: &Coeffs<R>, s: &mut State<R>, acc: &mut Accumulators<R>) -> StepTorques<R> {
    let n = c.n_chambers;
    let first = s.step == 0;
    let zero = R::zero();

    // 1–3: thermal torque per chamber.
    let mut tau_th_i = [zero; MAX_CHAMBERS];
    let mut active = [false; MAX_CHAMBERS];
    let mut q_event = [zero; MAX_CHAMBERS];
    let mut tau_th = zero;
    let mut in_arc_count = 0u32;
    let mut dark_count = 0u32;
    for i in 0..n {
        let theta0 = R::lit(i as f64) * c.delta_theta;
        let mut dtheta = s.theta - theta0;
        if dtheta < zero {
            dtheta = dtheta + c.two_pi;
        }
        let in_arc = dtheta < c.theta_pw;
        let hot = s.t_wall[i] > c.t_min;
        in_arc_count += in_arc as u32;
        dark_count += (in_arc && !hot) as u32;
        if in_arc && hot {
            let q = c.m_inj * (c.c_water * (s.t_wall[i] - c.t_inj) + c.h_vap);
            let p_peak = (c.eta_th * q / c.v_ch).min(c.p_max);
            let t = p_peak * pulse(dtheta / c.theta_pw) * c.a_vane * c.r_rotor;
            active[i] = true;
            q_event[i] = q;
            tau_th_i[i] = t;
            tau_th = tau_th + t;
        }
    }

    // 4: friction, load, base torque.
    let omega = s.omega;
    let tau_fr = c.k_drag * omega * omega.abs() + c.k_bearing * omega;
    let tau_load = c.tau0 + c.k_load * omega;
    let tau_base = tau_th - tau_fr - tau_load;

    // 5: controller with the (optionally filtered) backward difference.
    let deriv_raw = if first {
        zero
    } else {
        (tau_base - s.tau_base_prev) / c.dt
    };
    let deriv = s.deriv_prev + c.deriv_alpha * (deriv_raw - s.deriv_prev);
    let tau_em_raw = c.kp * (c.tau_target - tau_base) + c.kw * (c.omega_target - omega)
        - c.kd * deriv;
    let em_saturated = tau_em_raw >= c.tau_em_max;
    let tau_em = tau_em_raw.max(zero).min(c.tau_em_max);

    // 6: distribution over coils.
    let mut weight = [zero; MAX_CHAMBERS];
    let mut weight_sum = zero;
    if !first {
        for i in 0..n {
            let w = (-(tau_th_i[i] - s.tau_th_prev[i]) / c.dt).max(zero);
            weight[i] = w;
            weight_sum = weight_sum + w;
        }
    }
    let mut tau_em_coil = [zero; MAX_CHAMBERS];
    if c.slope_distribution && weight_sum > R::lit(SLOPE_WEIGHT_EPS) {
        for i in 0..n {
            tau_em_coil[i] = tau_em * weight[i] / weight_sum;
        }
    } else if tau_th > R::lit(PROPORTIONAL_EPS) {
        for i in 0..n {
            tau_em_coil[i] = tau_em * tau_th_i[i] / tau_th;
        }
    } else {
        let share = tau_em / R::lit(n as f64);
        for t in tau_em_coil.iter_mut().take(n) {
            *t = share;
        }
    }
    let tau_em_acting = match c.tau_coil_max {
        Some(cap) => {
            let mut sum = zero;
            for t in tau_em_coil.iter_mut().take(n) {
                *t = t.min(cap);
                sum = sum + *t;
            }
            sum
        }
        None => tau_em,
    };

    // 7: heat flows, W.
    let mut q_cw_sum = zero;
    let mut q_cool_sum = zero;
    let mut q_inj_sum = zero;
    let mut dt_wall = [zero; MAX_CHAMBERS];
    for i in 0..n {
        let q_cw = c.k_cw * (s.t_core - s.t_wall[i]).max(zero);
        let q_cool = c.k_cool * (s.t_wall[i] - c.t_amb);
        let q_inj = if !active[i] {
            zero
        } else if c.per_event_injection {
            q_event[i] * omega / c.theta_pw
        } else {
            q_event[i]
        };
        dt_wall[i] = c.dt * (q_cw - q_cool - q_inj) / c.c_wall;
        q_cw_sum = q_cw_sum + q_cw;
        q_cool_sum = q_cool_sum + q_cool;
        q_inj_sum = q_inj_sum + q_inj;
    }
    let q_input = c.k_input * (c.t_source - s.t_core);

    // 8: rotor.
    let tau_net = tau_th + tau_em_acting - tau_fr - tau_load;
    let mut omega_next = omega + c.dt * tau_net / c.inertia;
    if omega_next < zero {
        omega_next = zero;
        acc.omega_clamp_steps += 1;
    }
    let dtheta_step = c.dt * (omega + omega_next) * R::lit(0.5);
    let mut theta_next = s.theta + dtheta_step;
    if theta_next >= c.two_pi {
        theta_next = theta_next - c.two_pi;
        s.revolutions = s.revolutions.wrapping_add(1);
        if theta_next >= c.two_pi {
            // More than a turn in one step: only for absurd speeds, kept exact anyway.
            let turns = (theta_next / c.two_pi).floor();
            theta_next = theta_next - turns * c.two_pi;
            s.revolutions = s.revolutions.wrapping_add(turns.to_u32().unwrap_or(0));
        }
    }

    // 9: energies as angular integrals with the same Δθ.
    let window = if s.step < c.window1_start {
        0
    } else if s.step < c.window2_start {
        1
    } else {
        2
    };
    let e_th = tau_th * dtheta_step;
    let e_em = tau_em_acting * dtheta_step;
    acc.e_th.add(e_th);
    acc.e_em.add(e_em);
    acc.e_fr.add(tau_fr * dtheta_step);
    acc.e_load.add(tau_load * dtheta_step);
    acc.e_th_window[window].add(e_th);
    acc.e_em_window[window].add(e_em);
    for i in 0..n {
        if tau_em_coil[i] != zero {
            acc.e_coil[i].add(tau_em_coil[i] * dtheta_step);
        }
    }
    acc.heat_input.add(q_input * c.dt);
    acc.heat_cool.add(q_cool_sum * c.dt);
    acc.heat_inj.add(q_inj_sum * c.dt);

    // 11: statistics over the start-of-step values.
    if s.step >= c.final_quarter_start {
        let err = omega - c.omega_target;
        acc.fq_steps += 1;
        acc.fq_speed_err_sq.add(err * err);
        acc.fq_omega_sum.add(omega);
        acc.fq_omega_min = acc.fq_omega_min.min(omega);
        acc.fq_omega_max = acc.fq_omega_max.max(omega);
        let mut wall_sum = zero;
        for i in 0..n {
            wall_sum = wall_sum + s.t_wall[i];
            acc.fq_wall_min = acc.fq_wall_min.min(s.t_wall[i]);
        }
        acc.fq_wall_sum.add(wall_sum / R::lit(n as f64));
        acc.fq_in_arc += in_arc_count;
        acc.fq_dark += dark_count;
        acc.fq_em_saturated += em_saturated as u32;
        acc.fq_tau_th_sum.add(tau_th);
        acc.fq_tau_th_min = acc.fq_tau_th_min.min(tau_th);
        acc.fq_tau_th_max = acc.fq_tau_th_max.max(tau_th);
    }
    acc.t_core_min = acc.t_core_min.min(s.t_core);

    // 10: temperatures, and the memory of this step for the next one.
    for i in 0..n {
        s.t_wall[i] = s.t_wall[i] + dt_wall[i];
        s.tau_th_prev[i] = tau_th_i[i];
    }
    s.t_core = s.t_core + c.dt * (q_input - q_cw_sum) / c.c_core;
    s.omega = omega_next;
    s.theta = theta_next;
    s.tau_base_prev = tau_base;
    s.deriv_prev = deriv;
    s.step += 1;
    acc.omega_peak = acc.omega_peak.max(omega_next);
    acc.t_core_min = acc.t_core_min.min(s.t_core);

    StepTorques {
        tau_th,
        tau_em: tau_em_acting,
        tau_em_cmd: tau_em,
        tau_fr,
        tau_load,
    }
}
