//! The derived coefficients of one instance, written once: each is an f64 expression of the
//! parameters, computed on the host so that every backend rounds it once, identically (the hot
//! loop multiplies by reciprocals instead of dividing).
//!
//! The CPU's `LaneParams<V>` holds them splatted per lane (`Coefficients<V>`), the GPU's `GpuParams`
//! holds them cast to f32 (`Coefficients::values`), and the WGSL `struct Params` is generated
//! from [`COEFFICIENT_NAMES`] (`gpu::layout::wgsl_prelude`). A new coefficient is one row here
//! plus its use in each step.

use super::params::{Distribution, Injection, Params};

/// Below this Σw (N m/s) the slope rule falls back to the proportional rule (MODEL.md step 6).
pub const SLOPE_WEIGHT_EPS: f64 = 1e-9;
/// Below this Στ_th (N m) the proportional rule falls back to an equal split (MODEL.md step 6).
pub const PROPORTIONAL_EPS: f64 = 1e-12;

macro_rules! coefficients {
    ($($(#[$meta:meta])* $name:ident = |$p:ident| $value:expr;)*) => {
        /// The derived coefficients of one instance (`T` = f64), or of a vector of instances
        /// (`T` = a lane type), or their f32 casts for the GPU.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Coefficients<T> {
            $($(#[$meta])* pub $name: T,)*
        }

        /// The coefficients' names in declaration order: the order of the GPU's `Params`.
        pub const COEFFICIENT_NAMES: &[&str] = &[$(stringify!($name)),*];

        impl Coefficients<f64> {
            /// The coefficients of `p`, in f64.
            pub fn of(p: &Params) -> Self {
                Coefficients {
                    $($name: {
                        let $p = p;
                        $value
                    },)*
                }
            }
        }

        impl<T: Copy> Coefficients<T> {
            /// Every coefficient mapped through `f` (a cast to f32, a splat to a lane type).
            pub fn map<U>(&self, f: impl Fn(T) -> U) -> Coefficients<U> {
                Coefficients { $($name: f(self.$name),)* }
            }

            /// One coefficient set whose every field is `f` of that field across `sets` (one
            /// set per lane, packed into a vector).
            pub fn gather<U>(sets: &[Self], f: impl Fn(&[T]) -> U) -> Coefficients<U> {
                Coefficients {
                    $($name: f(&sets.iter().map(|s| s.$name).collect::<Vec<T>>()),)*
                }
            }

            /// The fields in declaration order (the layout of the GPU's `Params`).
            pub fn values(&self) -> [T; COEFFICIENT_COUNT] {
                [$(self.$name),*]
            }
        }
    };
}

coefficients! {
    /// 2π/N: chamber i's injection point is θ_0,i = i·delta_theta (i from 0).
    delta_theta = |p| std::f64::consts::TAU / p.n_chambers as f64;
    two_pi = |_p| std::f64::consts::TAU;
    theta_pw = |p| p.theta_pw();
    inv_theta_pw = |p| 1.0 / p.theta_pw();
    /// a_vane·r_rotor, m³: pressure to torque, eq. (17).
    a_vane_r_rotor = |p| p.a_vane * p.r_rotor;
    /// eta_th/v_ch, 1/m³: flash energy to pressure, eq. (15).
    eta_th_over_v_ch = |p| p.eta_th / p.v_ch;
    t_source = |p| p.t_source;
    t_amb = |p| p.t_amb;
    t_inj = |p| p.t_inj;
    t_min = |p| p.t_min;
    m_inj = |p| p.m_inj;
    k_cw = |p| p.k_cw;
    k_cool = |p| p.k_cool;
    k_input = |p| p.k_input;
    p_max = |p| p.p_max;
    c_water = |p| p.c_water;
    h_vap = |p| p.h_vap;
    k_drag = |p| p.k_drag;
    k_bearing = |p| p.k_bearing;
    tau0 = |p| p.tau0;
    k_load = |p| p.k_load;
    tau_em_max = |p| p.tau_em_max;
    kp = |p| p.kp;
    kd = |p| p.kd;
    kw = |p| p.kw;
    tau_target = |p| p.tau_target;
    /// The integral gain of MODEL.md step 12 (0: no integral action).
    ki = |p| p.ki;
    omega_target = |p| p.omega_target;
    /// The per-coil cap (+∞ without one).
    tau_coil_max = |p| p.tau_coil_max.unwrap_or(f64::INFINITY);
    /// α = dt/(kd_filter_tau + dt) of the derivative filter (1 for the paper's raw difference).
    deriv_alpha = |p| p.dt / (p.kd_filter_tau + p.dt);
    dt = |p| p.dt;
    inv_dt = |p| 1.0 / p.dt;
    half_dt = |p| 0.5 * p.dt;
    inv_n_chambers = |p| 1.0 / p.n_chambers as f64;
    dt_over_c_wall = |p| p.dt / p.c_wall;
    dt_over_c_core = |p| p.dt / p.c_core;
    dt_over_inertia = |p| p.dt / p.inertia;
    /// The slope rule's threshold on Σw, times dt (compared with ΣΔ_i = Σw·dt).
    slope_eps_dt = |p| SLOPE_WEIGHT_EPS * p.dt;
    /// The proportional rule's threshold on Στ_th.
    proportional_eps = |_p| PROPORTIONAL_EPS;
}

/// How many coefficients there are.
pub const COEFFICIENT_COUNT: usize = COEFFICIENT_NAMES.len();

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
        assert_eq!(k.inv_dt, 1.0 / p.dt);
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

    #[test]
    fn windows_start_at_the_first_step_at_or_after_their_fraction() {
        let w = Windows::of(8000);
        assert_eq!((w.window1_start, w.window2_start), (2000, 5000));
        assert_eq!(w.final_quarter_start, 6000);
        assert_eq!(Windows::of(9).window2_start, 6); // ceil(45/8)
    }
}
