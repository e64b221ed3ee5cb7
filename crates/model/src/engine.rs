//! One forward-Euler step of a vector of engine instances (one per SIMD lane), in the order of
//! MODEL.md ("One step, in this order"), generic over the precision through [`Lanes`].
//!
//! The WGSL kernel (`shaders/engine.wgsl`) transcribes [`step`] for one instance per
//! invocation: keep the two in the same order of operations, so that CPU-f32 and the GPU round
//! alike. The contract's branches are lane masks here (`select`), plain `if`s there. One
//! difference of form, not of value: where arcs cannot overlap, this step evaluates the flash
//! energy, the peak pressure and the pulse once per lane, for the one chamber in its arc, the
//! kernel once per chamber in its arc; each chamber's torque and injected heat are the same
//! expressions of the same operands either way.

use super::accumulators::{Accumulators, InLanes};
use super::coefficients::{Coefficients, Switches, Windows};
use super::lanes::Lanes;
use super::params::{Params, MAX_CHAMBERS};
use super::pulse::pulse;
use super::real::Real;
use super::state::{lane_params, State};

/// The integer shape every instance of one vector shares: the chamber count and the step grid.
/// Everything else may differ from lane to lane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shape {
    pub n_chambers: usize,
    pub n_steps: u32,
    /// n_s: the governor samples on steps k with k mod n_s = 0 (1: every step).
    pub steps_per_sample: u32,
}

impl Shape {
    pub fn of(p: &Params) -> Self {
        Shape {
            n_chambers: p.n_chambers as usize,
            n_steps: p.n_steps(),
            steps_per_sample: p.steps_per_sample(),
        }
    }

    /// Whether step `k` is a sample step, on which the governor computes a new command.
    #[inline(always)]
    pub fn is_sample_step(&self, k: u32) -> bool {
        self.steps_per_sample == 1 || k.is_multiple_of(self.steps_per_sample)
    }
}

/// The parameters of the instances of one vector: the [`Coefficients`] every backend derives
/// on the host in f64, rounded to the lane precision, with the lanes' switches as masks and
/// the shape and windows they share. Derefs to the coefficients, so the step reads `c.kp`.
#[derive(Clone, Debug)]
pub struct LaneParams<V> {
    pub shape: Shape,
    pub windows: Windows,
    pub k: Coefficients<V>,
    /// Lane mask: injection = "per_event".
    pub per_event_injection: V,
    /// Lane mask: distribution = "slope".
    pub slope_distribution: V,
    /// Lane mask: a per-coil cap is set.
    pub has_coil_cap: V,
    /// Some lane's governor has integral action (ki > 0): the step then runs MODEL.md step 12
    /// (a lane with ki = 0 adds 0·I, with I = 0 held there); without any, it skips it, so that
    /// the paper's governor costs nothing more and keeps its bits.
    pub has_integral: bool,
    /// Lane mask: ki > 0.
    pub integral_lanes: V,
    /// Chamber i's injection point θ_0,i = i·Δθ, in the lane precision (entries 0..N).
    pub theta0: [V; MAX_CHAMBERS],
}

impl<V> std::ops::Deref for LaneParams<V> {
    type Target = Coefficients<V>;
    fn deref(&self) -> &Coefficients<V> {
        &self.k
    }
}

impl<V: Lanes> LaneParams<V> {
    /// Packs up to `V::WIDTH` parameter sets of one [`Shape`]; missing lanes repeat the last.
    pub fn new(params: &[Params]) -> Self {
        assert!(!params.is_empty() && params.len() <= V::WIDTH);
        let shape = Shape::of(&params[0]);
        assert!(
            params.iter().all(|p| Shape::of(p) == shape),
            "lanes of one vector must share a shape"
        );
        let lanes: Vec<&Params> = (0..V::WIDTH).map(|i| lane_params(params, i)).collect();
        let sets: Vec<Coefficients<f64>> = lanes.iter().map(|p| Coefficients::of(p)).collect();
        let k = Coefficients::gather(&sets, |xs| {
            let rounded: Vec<V::Scalar> = xs.iter().map(|&x| V::Scalar::lit(x)).collect();
            V::from_lanes(&rounded)
        });
        let theta0 = std::array::from_fn(|i| V::lit(i as f64) * k.delta_theta);
        let switches: Vec<Switches> = lanes.iter().map(|p| Switches::of(p)).collect();
        let mask =
            |f: fn(&Switches) -> bool| V::mask_from(&switches.iter().map(f).collect::<Vec<bool>>());
        LaneParams {
            shape,
            windows: Windows::of(shape.n_steps),
            k,
            per_event_injection: mask(|s| s.per_event_injection),
            slope_distribution: mask(|s| s.slope_distribution),
            has_coil_cap: mask(|s| s.has_coil_cap),
            has_integral: switches.iter().any(|s| s.has_integral),
            integral_lanes: mask(|s| s.has_integral),
            theta0,
        }
    }
}

/// What one step computed, for the dense trace. Torques in N m, at the step's start state.
#[derive(Clone, Copy, Debug)]
pub struct StepTorques<V> {
    pub tau_th: V,
    /// The EM torque that acts on the rotor (after the per-coil cap, if any).
    pub tau_em: V,
    /// The controller's clamped command τ_EM of step 5.
    pub tau_em_cmd: V,
    /// Its command before the clamp, u of step 5 (with the integral term).
    pub command: V,
    /// Lane mask: the integrator was held on this step (step 12).
    pub integrator_held: V,
    pub tau_fr: V,
    pub tau_load: V,
    /// The step's thermal and acting EM energies τ·Δθ, J: the terms its report window adds,
    /// which a run continued past its horizon adds to the windows of its later horizons too.
    pub e_th: V,
    pub e_em: V,
}

/// Per-chamber values that live within one step. Kept outside [`step`] so that they are not
/// zeroed on every step (for 32 chambers that would be kilobytes per step); every pass writes
/// entries 0..N before it reads them.
#[derive(Clone, Debug)]
pub struct Scratch<V> {
    tau_th_i: [V; MAX_CHAMBERS],
    drop_i: [V; MAX_CHAMBERS],
    tau_em_coil: [V; MAX_CHAMBERS],
    dtheta_i: [V; MAX_CHAMBERS],
    active_i: [V; MAX_CHAMBERS],
    q_rate_i: [V; MAX_CHAMBERS],
    p_peak_i: [V; MAX_CHAMBERS],
}

impl<V> Scratch<V> {
    /// The thermal torque τ_th,i of each chamber in the last step (entries 0..N).
    pub fn tau_th_i(&self) -> &[V] {
        &self.tau_th_i
    }

    /// The EM torque τ_EM,i of each coil in the last step, after the per-coil cap (0..N).
    pub fn tau_em_coil(&self) -> &[V] {
        &self.tau_em_coil
    }
}

impl<V: Lanes> Default for Scratch<V> {
    fn default() -> Self {
        let z = V::lit(0.0);
        Scratch {
            tau_th_i: [z; MAX_CHAMBERS],
            drop_i: [z; MAX_CHAMBERS],
            tau_em_coil: [z; MAX_CHAMBERS],
            dtheta_i: [z; MAX_CHAMBERS],
            active_i: [z; MAX_CHAMBERS],
            q_rate_i: [z; MAX_CHAMBERS],
            p_peak_i: [z; MAX_CHAMBERS],
        }
    }
}

/// Advances every lane by one step and adds the step to `acc`. Statistics use the values at the
/// start of the step (MODEL.md step 11).
///
/// The contract's steps are fused into passes over the chambers where their data allow it (the
/// wall update of step 10 reads only start-of-step values, so it runs in the first pass); the
/// arithmetic is the contract's.
#[inline(always)]
pub fn step<V: Lanes>(
    c: &LaneParams<V>,
    s: &mut State<V>,
    acc: &mut Accumulators<InLanes<V>>,
    scratch: &mut Scratch<V>,
) -> StepTorques<V> {
    let n = c.shape.n_chambers;
    let first = s.step == 0;
    let in_final_quarter = s.step >= c.windows.final_quarter_start;
    let zero = V::lit(0.0);
    let omega = s.omega;

    // Pass 1 over the chambers: which chamber of each lane is in its arc (step 1), with the
    // start-of-step counts of step 11.
    let t_wall = &mut s.t_wall[..n];
    let tau_th_prev = &mut s.tau_th_prev[..n];
    let tau_th_i = &mut scratch.tau_th_i[..n];
    let drop_i = &mut scratch.drop_i[..n];
    let tau_em_coil = &mut scratch.tau_em_coil[..n];
    let dtheta_i = &mut scratch.dtheta_i[..n];
    let active_i = &mut scratch.active_i[..n];
    let q_rate_i = &mut scratch.q_rate_i[..n];
    let p_peak_i = &mut scratch.p_peak_i[..n];
    let one = V::lit(1.0);
    // The arc offset and the wall temperature of the chamber of each lane in its arc (0 and
    // the first wall's where none is), and how many are.
    let mut dtheta_active = zero;
    let mut t_active = t_wall[0];
    let mut n_active = zero;
    // The final quarter's start-of-step statistics (step 11): chambers in their arc, dark
    // chambers (counted here and added to the sums once per step), the walls' sum and minimum.
    let mut in_arc_count = V::Count::default();
    let mut dark_count = V::Count::default();
    let mut wall_sum = zero;
    let mut wall_min = V::lit(f64::INFINITY);
    for i in 0..n {
        let t_i = t_wall[i];
        let mut dtheta = s.theta - c.theta0[i];
        dtheta = V::select(dtheta.lt(zero), dtheta + c.two_pi, dtheta);
        let in_arc = dtheta.lt(c.theta_pw);
        let active = in_arc & t_i.gt(c.t_min);
        if in_final_quarter {
            V::count(&mut in_arc_count, in_arc);
            V::count(&mut dark_count, in_arc & t_i.le(c.t_min));
            wall_sum = wall_sum + t_i;
            wall_min = wall_min.min(t_i);
        }
        dtheta_i[i] = dtheta;
        active_i[i] = active;
        dtheta_active = V::select(active, dtheta, dtheta_active);
        t_active = V::select(active, t_i, t_active);
        n_active = n_active + V::select(active, one, zero);
    }
    if in_final_quarter {
        V::add_counts(&mut acc.fq_in_arc, in_arc_count);
        V::add_counts(&mut acc.fq_dark, dark_count);
    }

    // Steps 2–3 (flash energy, peak pressure, pulse) and the injected heat of step 7. Arcs no
    // wider than the chamber spacing never overlap, so a lane has at most one chamber in its
    // arc: its energy, pressure and pulse are computed once, from that chamber's wall
    // temperature and arc offset, and are the same bits as per chamber. Overlapping arcs take
    // them per chamber.
    let one_pulse = V::all(n_active.le(one));
    let q_of = |t: V| c.m_inj * (c.c_water * (t - c.t_inj) + c.h_vap);
    let q_rate_of = |q: V| V::select(c.per_event_injection, q * omega * c.inv_theta_pw, q);
    let p_peak_of = |q: V| (c.eta_th_over_v_ch * q).min(c.p_max);
    let (q_rate_one, tau_one) = if one_pulse {
        let q = q_of(t_active);
        let f = pulse(dtheta_active * c.inv_theta_pw);
        (q_rate_of(q), p_peak_of(q) * f * c.a_vane_r_rotor)
    } else {
        for i in 0..n {
            let q = q_of(t_wall[i]);
            q_rate_i[i] = q_rate_of(q);
            p_peak_i[i] = p_peak_of(q);
        }
        (zero, zero)
    };

    // Pass 2: the thermal torque of each chamber and the slope weights of step 6 (as torque
    // drops Δ_i = max(τ_prev,i − τ_th,i, 0) = w_i·dt), step 7 (heat flows) and the wall update
    // of step 10.
    let mut tau_th = zero;
    let mut drop_sum = zero;
    let mut q_cw_sum = zero;
    let mut q_cool_sum = zero;
    let mut q_inj_sum = zero;
    for i in 0..n {
        let t_i = t_wall[i];
        let (q_rate, tau_active) = if one_pulse {
            (q_rate_one, tau_one)
        } else {
            let f = pulse(dtheta_i[i] * c.inv_theta_pw);
            (q_rate_i[i], p_peak_i[i] * f * c.a_vane_r_rotor)
        };
        let tau = V::select(active_i[i], tau_active, zero);
        tau_th_i[i] = tau;
        tau_th = tau_th + tau;
        let drop = if first {
            zero
        } else {
            (tau_th_prev[i] - tau).max(zero)
        };
        drop_i[i] = drop;
        drop_sum = drop_sum + drop;
        tau_th_prev[i] = tau;

        let q_inj = V::select(active_i[i], q_rate, zero);
        let q_cw = c.k_cw * (s.t_core - t_i).max(zero);
        let q_cool = c.k_cool * (t_i - c.t_amb);
        q_cw_sum = q_cw_sum + q_cw;
        q_cool_sum = q_cool_sum + q_cool;
        q_inj_sum = q_inj_sum + q_inj;
        t_wall[i] = t_i + c.dt_over_c_wall * (q_cw - q_cool - q_inj);
    }
    let q_input = c.k_input * (c.t_source - s.t_core);

    // Step 4: friction, load, base torque.
    let tau_fr = c.k_drag * omega * omega.abs() + c.k_bearing * omega;
    let tau_load = c.tau0 + c.k_load * omega;
    let tau_base = tau_th - tau_fr - tau_load;

    // Steps 5 and 12 run on sample steps only (every step without `t_s`): the governor is a
    // sampled controller whose command u is held between samples (MODEL.md "The governor as a
    // sampled controller"); its derivative is taken between sample steps, over t_s.
    let (tau_em_raw, integrator_held) = if c.shape.is_sample_step(s.step) {
        // Step 5: controller with the (optionally filtered) backward difference.
        let deriv_raw = if first {
            zero
        } else {
            (tau_base - s.tau_base_prev) * c.inv_t_s
        };
        let deriv = s.deriv_prev + c.deriv_alpha * (deriv_raw - s.deriv_prev);
        let speed_error = c.omega_target - omega;
        let proportional = c.kp * (c.tau_target - tau_base) + c.kw * speed_error;
        // Step 12, the integral option: the command takes ki·I with this step's start I, then
        // I integrates the start-of-step speed error unless the command is saturated and the
        // error would drive it further out (conditional integration). Skipped where no lane
        // has ki > 0: the paper's governor, its expression and its bits unchanged.
        let command = if c.has_integral {
            let u = proportional + c.ki * s.integral - c.kd * deriv;
            let held = c.integral_lanes
                & ((u.gt(c.tau_em_max) & speed_error.gt(zero))
                    | (u.lt(zero) & speed_error.lt(zero)));
            // Lanes without integral action keep I = 0, so that a record does not depend on
            // the lanes it ran beside.
            let integrated = V::select(held, s.integral, s.integral + c.t_s * speed_error);
            s.integral = V::select(c.integral_lanes, integrated, s.integral);
            V::count(&mut acc.integrator_held, held);
            (u, held)
        } else {
            // A false mask is all zero bits.
            (proportional - c.kd * deriv, zero)
        };
        s.tau_base_prev = tau_base;
        s.deriv_prev = deriv;
        s.command_held = command.0;
        command
    } else {
        // Between samples: the held command, and no change to I or the derivative's memory.
        (s.command_held, zero)
    };
    let em_saturated = tau_em_raw.ge(c.tau_em_max);
    let tau_em = tau_em_raw.max(zero).min(c.tau_em_max);

    // Step 6, pass 2: the share of each coil, τ_EM,i = scale·basis_i, and the per-coil cap.
    // Σw > ε ⇔ ΣΔ > ε·dt, and w_i/Σw = Δ_i/ΣΔ: the 1/dt of the weights cancels. Unused
    // branches may divide by zero in their lanes; the selects discard those lanes.
    let use_slope = c.slope_distribution & drop_sum.gt(c.slope_eps_dt);
    let use_proportional = tau_th.gt(c.proportional_eps);
    let scale = V::select(
        use_slope,
        tau_em / drop_sum,
        V::select(use_proportional, tau_em / tau_th, tau_em * c.inv_n_chambers),
    );
    let mut coil_sum = zero;
    for i in 0..n {
        let basis = V::select(
            use_slope,
            drop_i[i],
            V::select(use_proportional, tau_th_i[i], one),
        );
        let t = (scale * basis).min(c.tau_coil_max);
        tau_em_coil[i] = t;
        coil_sum = coil_sum + t;
    }
    let tau_em_acting = V::select(c.has_coil_cap, coil_sum, tau_em);

    // Step 8: rotor.
    let tau_net = tau_th + tau_em_acting - tau_fr - tau_load;
    let omega_free = omega + c.dt_over_inertia * tau_net;
    let clamped = omega_free.lt(zero);
    V::count(&mut acc.omega_clamp_steps, clamped);
    let omega_next = V::select(clamped, zero, omega_free);
    let dtheta_step = c.half_dt * (omega + omega_next);
    let mut theta_next = s.theta + dtheta_step;
    let wrapped = theta_next.ge(c.two_pi);
    theta_next = V::select(wrapped, theta_next - c.two_pi, theta_next);
    s.revolutions = s.revolutions + V::select(wrapped, one, zero);
    let more = theta_next.ge(c.two_pi);
    if V::any(more) {
        // More than a turn in one step: only for absurd speeds, kept exact anyway.
        let turns = (theta_next / c.two_pi).floor();
        theta_next = V::select(more, theta_next - turns * c.two_pi, theta_next);
        s.revolutions = s.revolutions + V::select(more, turns, zero);
    }

    // Step 9: energies as angular integrals with the same Δθ; pass 3 for the coils.
    let window = c.windows.window_of(s.step);
    let e_th = tau_th * dtheta_step;
    let e_em = tau_em_acting * dtheta_step;
    acc.e_th.add(e_th);
    acc.e_em.add(e_em);
    acc.e_fr.add(tau_fr * dtheta_step);
    acc.e_load.add(tau_load * dtheta_step);
    acc.e_th_window[window].add(e_th);
    acc.e_em_window[window].add(e_em);
    for (e, &t) in acc.e_coil[..n].iter_mut().zip(tau_em_coil.iter()) {
        e.add(t * dtheta_step);
    }
    acc.heat_input.add(q_input * c.dt);
    acc.heat_cool.add(q_cool_sum * c.dt);
    acc.heat_inj.add(q_inj_sum * c.dt);
    if s.step >= c.windows.window2_start {
        acc.late_speed_dev_max = acc.late_speed_dev_max.max((omega - c.omega_target).abs());
    }

    // Step 11: statistics over the start-of-step values.
    if in_final_quarter {
        if acc.fq_steps == 0 {
            acc.fq_omega_start = omega;
        }
        acc.fq_e_load.add(tau_load * dtheta_step);
        acc.fq_e_input.add(e_th + e_em);
        let err = omega - c.omega_target;
        acc.fq_speed_err_sq.add(err * err);
        acc.fq_omega_sum.add(omega);
        acc.fq_omega_moment.add(V::lit(acc.fq_steps as f64) * omega);
        acc.fq_steps += 1;
        acc.fq_omega_min = acc.fq_omega_min.min(omega);
        acc.fq_omega_max = acc.fq_omega_max.max(omega);
        acc.fq_wall_sum.add(wall_sum * c.inv_n_chambers);
        acc.fq_wall_min = acc.fq_wall_min.min(wall_min);
        V::count(&mut acc.fq_em_saturated, em_saturated);
        acc.fq_tau_th_sum.add(tau_th);
        acc.fq_tau_th_min = acc.fq_tau_th_min.min(tau_th);
        acc.fq_tau_th_max = acc.fq_tau_th_max.max(tau_th);
    }

    // Step 10 for the core, and the memory of this step for the next one.
    s.t_core = s.t_core + c.dt_over_c_core * (q_input - q_cw_sum);
    s.omega = omega_next;
    s.theta = theta_next;
    s.step += 1;
    acc.omega_peak = acc.omega_peak.max(omega_next);
    acc.t_core_min = acc.t_core_min.min(s.t_core);

    StepTorques {
        tau_th,
        tau_em: tau_em_acting,
        tau_em_cmd: tau_em,
        command: tau_em_raw,
        integrator_held,
        tau_fr,
        tau_load,
        e_th,
        e_em,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::HasLanes;

    /// `State::finite` clears exactly the lane whose state variable is NaN or ±∞, for each
    /// variable that feeds the next step, keeps the largest finite values finite, and ignores
    /// walls past the chamber count.
    #[test]
    fn finite_marks_exactly_the_lanes_with_a_non_finite_variable() {
        type V = <f32 as HasLanes>::Vector;
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let n = p.n_chambers as usize;
        let fresh = || State::<V>::initial(std::slice::from_ref(&p));
        let with_lane = |v: V, lane: usize, x: f32| {
            let mut a: Vec<f32> = (0..V::WIDTH).map(|i| v.lane(i)).collect();
            a[lane] = x;
            V::from_lanes(&a)
        };
        let flags = |m: V| {
            (0..V::WIDTH)
                .map(|i| m.lane(i).is_nan())
                .collect::<Vec<_>>()
        };
        type Field = fn(&mut State<V>) -> &mut V;
        let setters: Vec<(&str, Field)> = vec![
            ("omega", |s| &mut s.omega),
            ("theta", |s| &mut s.theta),
            ("t_core", |s| &mut s.t_core),
            ("tau_base_prev", |s| &mut s.tau_base_prev),
            ("deriv_prev", |s| &mut s.deriv_prev),
            ("t_wall[0]", |s| &mut s.t_wall[0]),
            ("t_wall[N-1]", |s| &mut s.t_wall[5]),
        ];
        assert_eq!(n, 6, "the baseline has six chambers");
        // A true lane is all ones: NaN as a float.
        assert_eq!(flags(fresh().finite(n)), vec![true; V::WIDTH]);
        for (name, field) in &setters {
            for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                let lane = 3;
                let mut s = fresh();
                let v = field(&mut s);
                *v = with_lane(*v, lane, bad);
                let expected: Vec<bool> = (0..V::WIDTH).map(|i| i != lane).collect();
                assert_eq!(flags(s.finite(n)), expected, "{name} = {bad}");
            }
            let mut s = fresh();
            let v = field(&mut s);
            *v = with_lane(*v, 1, -f32::MAX);
            assert_eq!(flags(s.finite(n)), vec![true; V::WIDTH], "{name} = -MAX");
        }
        let mut s = fresh();
        s.t_wall[n] = V::lit(f64::NAN);
        assert_eq!(flags(s.finite(n)), vec![true; V::WIDTH], "a wall past N");
    }
}
