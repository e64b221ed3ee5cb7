//! The derived coefficients of one instance, written once: each is an f64 expression of the
//! parameters, computed on the host so that every backend rounds it once, identically (the hot
//! loop multiplies by reciprocals instead of dividing).
//!
//! The CPU's `LaneParams<V>` holds them splatted per lane (`Coefficients<V>`), the GPU's `GpuParams`
//! holds them cast to f32 (`Coefficients::values`), and the WGSL `struct Params` is generated
//! from [`COEFFICIENT_NAMES`] (`gpu::layout::wgsl_prelude`). A new coefficient is a field of
//! [`Coefficients`], its value in [`Coefficients::of`], and its use in each step.

use fre_derive::CoefficientTable;

use super::params::{Distribution, Injection, Params};

/// Below this Σw (N m/s) the slope rule falls back to the proportional rule (MODEL.md step 6).
pub const SLOPE_WEIGHT_EPS: f64 = 1e-9;
/// Below this Στ_th (N m) the proportional rule falls back to an equal split (MODEL.md step 6).
pub const PROPORTIONAL_EPS: f64 = 1e-12;

/// The derived coefficients of one instance (`T` = f64), or of a vector of instances (`T` = a
/// lane type), or their f32 casts for the GPU. Each field is one coefficient, its value in
/// [`Coefficients::of`]; `#[derive(CoefficientTable)]` gives the names in declaration order
/// (the order of the GPU's `Params`) and the element-wise maps.
#[derive(Clone, Copy, Debug, PartialEq, CoefficientTable)]
pub struct Coefficients<T> {
    /// 2π/N: chamber i's injection point is θ_0,i = i·delta_theta (i from 0).
    pub delta_theta: T,
    pub two_pi: T,
    pub theta_pw: T,
    pub inv_theta_pw: T,
    /// a_vane·r_rotor, m³: pressure to torque, eq. (17).
    pub a_vane_r_rotor: T,
    /// eta_th/v_ch, 1/m³: flash energy to pressure, eq. (15).
    pub eta_th_over_v_ch: T,
    pub t_source: T,
    pub t_amb: T,
    pub t_inj: T,
    pub t_min: T,
    pub m_inj: T,
    pub k_cw: T,
    pub k_cool: T,
    pub k_input: T,
    pub p_max: T,
    pub c_water: T,
    pub h_vap: T,
    pub k_drag: T,
    pub k_bearing: T,
    pub tau0: T,
    pub k_load: T,
    pub tau_em_max: T,
    pub kp: T,
    pub kd: T,
    pub kw: T,
    pub tau_target: T,
    /// The integral gain of MODEL.md step 12 (0: no integral action).
    pub ki: T,
    pub omega_target: T,
    /// The per-coil cap (+∞ without one).
    pub tau_coil_max: T,
    /// α = t_s/(kd_filter_tau + t_s) of the derivative filter (1 for the paper's raw
    /// difference), over the governor's sample period t_s (dt without one).
    pub deriv_alpha: T,
    pub dt: T,
    /// The governor's sample period t_s (`Params::sample_period`: dt without one), over which
    /// the integral advances.
    pub t_s: T,
    /// 1/t_s: the backward difference of τ_base between sample steps.
    pub inv_t_s: T,
    pub half_dt: T,
    pub inv_n_chambers: T,
    pub dt_over_c_wall: T,
    pub dt_over_c_core: T,
    pub dt_over_inertia: T,
    /// The slope rule's threshold on Σw, times dt (compared with ΣΔ_i = Σw·dt).
    pub slope_eps_dt: T,
    /// The proportional rule's threshold on Στ_th.
    pub proportional_eps: T,
}

impl Coefficients<f64> {
    /// The coefficients of `p`, in f64.
    pub fn of(p: &Params) -> Self {
        Coefficients {
            delta_theta: std::f64::consts::TAU / p.n_chambers as f64,
            two_pi: std::f64::consts::TAU,
            theta_pw: p.theta_pw(),
            inv_theta_pw: 1.0 / p.theta_pw(),
            a_vane_r_rotor: p.a_vane * p.r_rotor,
            eta_th_over_v_ch: p.eta_th / p.v_ch,
            t_source: p.t_source,
            t_amb: p.t_amb,
            t_inj: p.t_inj,
            t_min: p.t_min,
            m_inj: p.m_inj,
            k_cw: p.k_cw,
            k_cool: p.k_cool,
            k_input: p.k_input,
            p_max: p.p_max,
            c_water: p.c_water,
            h_vap: p.h_vap,
            k_drag: p.k_drag,
            k_bearing: p.k_bearing,
            tau0: p.tau0,
            k_load: p.k_load,
            tau_em_max: p.tau_em_max,
            kp: p.kp,
            kd: p.kd,
            kw: p.kw,
            tau_target: p.tau_target,
            ki: p.ki,
            omega_target: p.omega_target,
            tau_coil_max: p.tau_coil_max.unwrap_or(f64::INFINITY),
            deriv_alpha: p.sample_period() / (p.kd_filter_tau + p.sample_period()),
            dt: p.dt,
            t_s: p.sample_period(),
            inv_t_s: 1.0 / p.sample_period(),
            half_dt: 0.5 * p.dt,
            inv_n_chambers: 1.0 / p.n_chambers as f64,
            dt_over_c_wall: p.dt / p.c_wall,
            dt_over_c_core: p.dt / p.c_core,
            dt_over_inertia: p.dt / p.inertia,
            slope_eps_dt: SLOPE_WEIGHT_EPS * p.dt,
            proportional_eps: PROPORTIONAL_EPS,
        }
    }
}

/// The coefficients' names in declaration order: the order of the GPU's `Params`.
pub const COEFFICIENT_NAMES: &[&str] = Coefficients::<f64>::NAMES;

/// How many coefficients there are.
pub const COEFFICIENT_COUNT: usize = Coefficients::<f64>::COUNT;

/// The contract's discrete choices of one instance: masks on the CPU, flag bits on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Switches {
    /// injection = "per_event".
    pub per_event_injection: bool,
    /// distribution = "slope".
    pub slope_distribution: bool,
    /// A per-coil cap is set.
    pub has_coil_cap: bool,
    /// The governor has integral action (ki > 0, MODEL.md step 12).
    pub has_integral: bool,
}

impl Switches {
    pub fn of(p: &Params) -> Self {
        Switches {
            per_event_injection: p.injection == Injection::PerEvent,
            slope_distribution: p.distribution == Distribution::Slope,
            has_coil_cap: p.tau_coil_max.is_some(),
            has_integral: p.ki != 0.0,
        }
    }
}

/// The first steps of the record's windows on a grid of `n_steps` steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Windows {
    /// First step of the window [T/4, 5T/8): ceil(n/4).
    pub window1_start: u32,
    /// First step of the window [5T/8, T]: ceil(5n/8).
    pub window2_start: u32,
    /// First step of the final quarter [3T/4, T]: ceil(3n/4).
    pub final_quarter_start: u32,
}

impl Windows {
    pub fn of(n_steps: u32) -> Self {
        Windows {
            window1_start: window_start(n_steps, 1, 4),
            window2_start: window_start(n_steps, 5, 8),
            final_quarter_start: window_start(n_steps, 3, 4),
        }
    }

    /// The report window (0, 1 or 2) that step `k` adds its energies to.
    #[inline(always)]
    pub fn window_of(&self, k: u32) -> usize {
        if k < self.window1_start {
            0
        } else if k < self.window2_start {
            1
        } else {
            2
        }
    }
}

/// First step k whose start time k·dt lies at or after `num/den` of the horizon (n steps).
pub fn window_start(n_steps: u32, num: u64, den: u64) -> u32 {
    ((n_steps as u64 * num).div_ceil(den)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_evaluates_each_expression_and_keeps_declaration_order() {
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let k = Coefficients::of(&p);
        assert_eq!(k.inv_t_s, 1.0 / p.dt);
        assert_eq!(k.dt_over_inertia, p.dt / p.inertia);
        assert_eq!(k.delta_theta, std::f64::consts::TAU / p.n_chambers as f64);
        let array = k.values();
        assert_eq!(array.len(), COEFFICIENT_NAMES.len());
        let kp_at = COEFFICIENT_NAMES.iter().position(|n| *n == "kp").unwrap();
        assert_eq!(array[kp_at], p.kp);
        let doubled = k.map(|x| 2.0 * x);
        assert_eq!(Coefficients::gather(&[k, doubled], |xs| xs[0]), k);
        assert_eq!(Coefficients::gather(&[k, doubled], |xs| xs[1]), doubled);
    }

    /// MODEL.md step 6: the slope rule falls back to the proportional one when Σw ≤ 1e-9
    /// N m/s. The step compares ΣΔ_i = Σw·dt, so its threshold is 1e-9 N m/s times dt, at any
    /// dt (the rule's fallback is rarely near its threshold in a run, so no run tests this).
    #[test]
    fn the_slope_rule_s_threshold_is_the_contract_s_at_any_step() {
        let base = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        for dt in [1e-3, 2.5e-4] {
            let p = Params { dt, ..base.clone() };
            let per_second = Coefficients::of(&p).slope_eps_dt / dt;
            assert!((per_second - 1e-9).abs() < 1e-21, "dt = {dt}: {per_second}");
        }
        assert_eq!(Coefficients::of(&base).proportional_eps, 1e-12);
    }

    #[test]
    fn windows_start_at_the_first_step_at_or_after_their_fraction() {
        let w = Windows::of(8000);
        assert_eq!((w.window1_start, w.window2_start), (2000, 5000));
        assert_eq!(w.final_quarter_start, 6000);
        assert_eq!(Windows::of(9).window2_start, 6); // ceil(45/8)
    }
}
