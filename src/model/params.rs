//! The parameters of one engine instance, named as in the model contract (`MODEL.md`) and in
//! scenario files.
//!
//! Where the paper gives a value (Section 10.1 and eqs. 14–15), it is the serde default here.
//! Every value the paper leaves open has **no default**: a scenario must give it, so that each
//! calibration choice lives in a scenario file with its provenance (see `scenarios/baseline.json`)
//! and never as an unexplained literal in code.

use serde::{Deserialize, Serialize};

/// The most chambers one instance may have; fixes the size of the per-chamber state arrays on
/// every backend.
pub const MAX_CHAMBERS: usize = 32;

/// Reading of the injection heat sink, eq. (3); see MODEL.md "Errata and decisions".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Injection {
    /// The paper's continuous-time reading: `m_inj` acts as a mass flow (kg/s) while the chamber
    /// is in its arc, so Q̇_inj = Q_i.
    Paper,
    /// Each full arc removes Q_i once: Q̇_inj = Q_i·ω/θ_pw while in the arc.
    PerEvent,
}

/// How the total EM torque is split over the coils (Section 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Slope-based predictive distribution, eqs. (28–29), falling back to `Proportional`.
    Slope,
    /// Magnitude-proportional distribution, eq. (27), falling back to an equal split.
    Proportional,
}

fn d_n_chambers() -> u32 {
    6
}
fn d_r_rotor() -> f64 {
    0.15
}
fn d_theta_pw_deg() -> f64 {
    40.0
}
fn d_t_source() -> f64 {
    500.0
}
fn d_t_min() -> f64 {
    200.0
}
fn d_m_inj() -> f64 {
    0.002
}
fn d_eta_th() -> f64 {
    0.25
}
fn d_p_max() -> f64 {
    8.0e6
}
fn d_c_water() -> f64 {
    4186.0
}
fn d_h_vap() -> f64 {
    2.257e6
}
fn d_injection() -> Injection {
    Injection::Paper
}
fn d_inertia() -> f64 {
    0.8
}
fn d_tau0() -> f64 {
    2.0
}
fn d_k_load() -> f64 {
    0.08
}
fn d_kp() -> f64 {
    0.8
}
fn d_kd() -> f64 {
    0.2
}
fn d_kw() -> f64 {
    0.5
}
fn d_omega_target() -> f64 {
    25.0
}
fn d_distribution() -> Distribution {
    Distribution::Slope
}
fn d_dt() -> f64 {
    1.0e-3
}
fn d_t_end() -> f64 {
    8.0
}

/// Every parameter of one engine instance. Units are SI except temperatures (°C) and the pulse
/// width (degrees). "Default: paper" marks values from Section 10.1 / eqs. (14–15); "required"
/// marks values the paper leaves open.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    // ---- geometry ----
    /// Number of chambers (and coils), N. Range 1..=32. Default: paper, 6.
    #[serde(default = "d_n_chambers")]
    pub n_chambers: u32,
    /// Rotor radius at which steam pressure acts, m. > 0. Default: paper, 0.15.
    #[serde(default = "d_r_rotor")]
    pub r_rotor: f64,
    /// Expansion arc θ_pw, degrees. (0, 360]. Default: paper, 40.
    #[serde(default = "d_theta_pw_deg")]
    pub theta_pw_deg: f64,
    /// Effective vane area A_vane, m². > 0. Required.
    pub a_vane: f64,
    /// Chamber volume V_ch, m³. > 0. Required.
    pub v_ch: f64,

    // ---- thermal ----
    /// Source temperature, °C. Default: paper, 500.
    #[serde(default = "d_t_source")]
    pub t_source: f64,
    /// Ambient temperature for wall cooling, °C. Required.
    pub t_amb: f64,
    /// Temperature of the injected water, °C. Required.
    pub t_inj: f64,
    /// Minimum wall temperature for flash injection, °C. Default: paper, 200.
    #[serde(default = "d_t_min")]
    pub t_min: f64,
    /// Injected water per event, kg (a flow in kg/s under `injection = "paper"`). ≥ 0.
    /// Default: paper, 0.002.
    #[serde(default = "d_m_inj")]
    pub m_inj: f64,
    /// Core-to-wall conductance per chamber, W/K. ≥ 0. Required.
    pub k_cw: f64,
    /// Wall-to-ambient conductance per chamber, W/K. ≥ 0. Required.
    pub k_cool: f64,
    /// Source-to-core conductance, W/K. ≥ 0. Required.
    pub k_input: f64,
    /// Heat capacity of one chamber wall, J/K. > 0. Required.
    pub c_wall: f64,
    /// Heat capacity of the shared core, J/K. > 0. Required.
    pub c_core: f64,
    /// Volumetric efficiency of the flash, eq. (15). (0, 1]. Default: paper, 0.25.
    #[serde(default = "d_eta_th")]
    pub eta_th: f64,
    /// Chamber pressure cap, Pa. > 0. Default: paper, 8e6.
    #[serde(default = "d_p_max")]
    pub p_max: f64,
    /// Specific heat of water, J/(kg K). > 0. Default: paper, 4186.
    #[serde(default = "d_c_water")]
    pub c_water: f64,
    /// Enthalpy of vaporisation, J/kg. ≥ 0. Default: paper, 2.257e6.
    #[serde(default = "d_h_vap")]
    pub h_vap: f64,
    /// Reading of eq. (3). Default: `paper` (MODEL.md).
    #[serde(default = "d_injection")]
    pub injection: Injection,

    // ---- mechanical ----
    /// Rotor moment of inertia, kg m². > 0. Default: paper, 0.8.
    #[serde(default = "d_inertia")]
    pub inertia: f64,
    /// Aerodynamic drag coefficient, N m s². ≥ 0. Required.
    pub k_drag: f64,
    /// Bearing friction coefficient, N m s. ≥ 0. Required.
    pub k_bearing: f64,
    /// Constant load torque τ0, N m. ≥ 0. Default: paper, 2.
    #[serde(default = "d_tau0")]
    pub tau0: f64,
    /// Speed-proportional load coefficient, N m s. ≥ 0. Default: paper, 0.08.
    #[serde(default = "d_k_load")]
    pub k_load: f64,

    // ---- control ----
    /// EM torque cap τ_EM^max, N m. ≥ 0. Required.
    pub tau_em_max: f64,
    /// Proportional gain on the torque error, –. ≥ 0. Default: paper, 0.8.
    #[serde(default = "d_kp")]
    pub kp: f64,
    /// Derivative gain on τ̇_base, s. ≥ 0. Default: paper, 0.2.
    #[serde(default = "d_kd")]
    pub kd: f64,
    /// Speed gain, N m s. ≥ 0. Default: paper, 0.5.
    #[serde(default = "d_kw")]
    pub kw: f64,
    /// Torque target τ_target of eq. (22), N m. Any finite value. Required.
    pub tau_target: f64,
    /// Speed target ω_target, rad/s. > 0. Default: paper, 25.
    #[serde(default = "d_omega_target")]
    pub omega_target: f64,
    /// Coil distribution rule. Default: `slope` (the paper's Section 7.2 strategy).
    #[serde(default = "d_distribution")]
    pub distribution: Distribution,
    /// Per-coil torque cap, N m. > 0 when present; absent (the default) means no cap.
    #[serde(default)]
    pub tau_coil_max: Option<f64>,
    /// Time constant of the derivative filter, s. ≥ 0. Default 0: the paper's raw difference.
    #[serde(default)]
    pub kd_filter_tau: f64,

    // ---- initial state ----
    /// Initial speed ("a small seed velocity"), rad/s. ≥ 0. Required.
    pub omega0: f64,
    /// Initial wall temperature, °C. Default: paper, 0.8·t_source.
    #[serde(default)]
    pub t_wall0: Option<f64>,
    /// Initial core temperature, °C. Default: the initial wall temperature (the paper states
    /// only the walls' start; one uniform initial temperature is its most direct reading).
    #[serde(default)]
    pub t_core0: Option<f64>,

    // ---- numerics ----
    /// Time step, s. 0 < dt ≤ t_end, and small enough for forward Euler (see `validate`).
    /// Default: paper, 1e-3.
    #[serde(default = "d_dt")]
    pub dt: f64,
    /// Horizon T, s. > 0. Default: paper, 8.
    #[serde(default = "d_t_end")]
    pub t_end: f64,
}

impl Params {
    /// Initial wall temperature with the paper's rule applied.
    pub fn t_wall_initial(&self) -> f64 {
        self.t_wall0.unwrap_or(0.8 * self.t_source)
    }

    /// Initial core temperature with the default rule applied.
    pub fn t_core_initial(&self) -> f64 {
        self.t_core0.unwrap_or_else(|| self.t_wall_initial())
    }

    /// θ_pw in radians.
    pub fn theta_pw(&self) -> f64 {
        self.theta_pw_deg.to_radians()
    }

    /// Number of steps, round(t_end/dt).
    pub fn n_steps(&self) -> u32 {
        (self.t_end / self.dt).round() as u32
    }

    /// Sets the numeric parameter `name` to `value` (a sweep axis). `n_chambers` takes an
    /// integral value; `t_wall0`, `t_core0` and `tau_coil_max` become set. Err names what is
    /// wrong; the result still has to pass `validate`.
    pub fn set_numeric(&mut self, name: &str, value: f64) -> Result<(), String> {
        let slot: &mut f64 = match name {
            "n_chambers" => {
                if value.fract() != 0.0 || !(0.0..=u32::MAX as f64).contains(&value) {
                    return Err(format!("n_chambers must be a whole number, not {value}"));
                }
                self.n_chambers = value as u32;
                return Ok(());
            }
            "t_wall0" => self.t_wall0.insert(value),
            "t_core0" => self.t_core0.insert(value),
            "tau_coil_max" => self.tau_coil_max.insert(value),
            "r_rotor" => &mut self.r_rotor,
            "theta_pw_deg" => &mut self.theta_pw_deg,
            "a_vane" => &mut self.a_vane,
            "v_ch" => &mut self.v_ch,
            "t_source" => &mut self.t_source,
            "t_amb" => &mut self.t_amb,
            "t_inj" => &mut self.t_inj,
            "t_min" => &mut self.t_min,
            "m_inj" => &mut self.m_inj,
            "k_cw" => &mut self.k_cw,
            "k_cool" => &mut self.k_cool,
            "k_input" => &mut self.k_input,
            "c_wall" => &mut self.c_wall,
            "c_core" => &mut self.c_core,
            "eta_th" => &mut self.eta_th,
            "p_max" => &mut self.p_max,
            "c_water" => &mut self.c_water,
            "h_vap" => &mut self.h_vap,
            "inertia" => &mut self.inertia,
            "k_drag" => &mut self.k_drag,
            "k_bearing" => &mut self.k_bearing,
            "tau0" => &mut self.tau0,
            "k_load" => &mut self.k_load,
            "tau_em_max" => &mut self.tau_em_max,
            "kp" => &mut self.kp,
            "kd" => &mut self.kd,
            "kw" => &mut self.kw,
            "tau_target" => &mut self.tau_target,
            "omega_target" => &mut self.omega_target,
            "kd_filter_tau" => &mut self.kd_filter_tau,
            "omega0" => &mut self.omega0,
            "dt" => &mut self.dt,
            "t_end" => &mut self.t_end,
            _ => return Err(format!("`{name}` is not a numeric parameter")),
        };
        *slot = value;
        Ok(())
    }

    /// The unit of a numeric parameter, for axis labels and CSV headers.
    pub fn unit_of(name: &str) -> &'static str {
        match name {
            "n_chambers" | "eta_th" | "kp" => "–",
            "r_rotor" => "m",
            "theta_pw_deg" => "deg",
            "a_vane" => "m²",
            "v_ch" => "m³",
            "t_source" | "t_amb" | "t_inj" | "t_min" | "t_wall0" | "t_core0" => "°C",
            "m_inj" => "kg",
            "k_cw" | "k_cool" | "k_input" => "W/K",
            "c_wall" | "c_core" => "J/K",
            "p_max" => "Pa",
            "c_water" => "J/(kg K)",
            "h_vap" => "J/kg",
            "inertia" => "kg m²",
            "k_drag" => "N m s²",
            "k_bearing" | "k_load" | "kw" => "N m s",
            "tau0" | "tau_em_max" | "tau_target" | "tau_coil_max" => "N m",
            "kd" | "kd_filter_tau" | "dt" | "t_end" => "s",
            "omega_target" | "omega0" => "rad/s",
            _ => "",
        }
    }

    /// Every numeric parameter by its scenario name, for overrides, sweeps and error messages.
    pub fn numeric_fields(&self) -> Vec<(&'static str, f64)> {
        let mut v = vec![
            ("n_chambers", self.n_chambers as f64),
            ("r_rotor", self.r_rotor),
            ("theta_pw_deg", self.theta_pw_deg),
            ("a_vane", self.a_vane),
            ("v_ch", self.v_ch),
            ("t_source", self.t_source),
            ("t_amb", self.t_amb),
            ("t_inj", self.t_inj),
            ("t_min", self.t_min),
            ("m_inj", self.m_inj),
            ("k_cw", self.k_cw),
            ("k_cool", self.k_cool),
            ("k_input", self.k_input),
            ("c_wall", self.c_wall),
            ("c_core", self.c_core),
            ("eta_th", self.eta_th),
            ("p_max", self.p_max),
            ("c_water", self.c_water),
            ("h_vap", self.h_vap),
            ("inertia", self.inertia),
            ("k_drag", self.k_drag),
            ("k_bearing", self.k_bearing),
            ("tau0", self.tau0),
            ("k_load", self.k_load),
            ("tau_em_max", self.tau_em_max),
            ("kp", self.kp),
            ("kd", self.kd),
            ("kw", self.kw),
            ("tau_target", self.tau_target),
            ("omega_target", self.omega_target),
            ("kd_filter_tau", self.kd_filter_tau),
            ("omega0", self.omega0),
            ("t_wall0", self.t_wall_initial()),
            ("t_core0", self.t_core_initial()),
            ("dt", self.dt),
            ("t_end", self.t_end),
        ];
        if let Some(cap) = self.tau_coil_max {
            v.push(("tau_coil_max", cap));
        }
        v
    }
}
