//! The parameters of one engine instance, named as in the model contract (`MODEL.md`) and in
//! scenario files.
//!
//! One table, the fields of [`Params`] with their `#[param]` attributes, gives each parameter its
//! type, unit, bound, default with provenance and meaning; the table [`PARAMS`] and the
//! deserialisation are derived from it, set-by-name, the units and `validate`'s per-field checks
//! read it, and `fre params` prints it. Where the paper gives a value (Section 10.1 and eqs. 14–15), it is the default.
//! Every value the paper leaves open has **no default**: a scenario must give it, so that each
//! calibration choice lives in a scenario file with its provenance (see `scenarios/baseline.json`)
//! and never as an unexplained literal in code.

use fre_derive::ParamTable;
use serde::{Deserialize, Serialize};

/// The most chambers one instance may have; fixes the size of the per-chamber state arrays on
/// every backend.
pub const MAX_CHAMBERS: usize = 32;

/// Declares a parameter's choice enum with the name each variant has in scenario files, so that
/// serde, `fre params`' range and validation read the names from one place.
macro_rules! choice_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $text:literal,)* }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
        pub enum $name {
            $($(#[$vmeta])* #[serde(rename = $text)] $variant,)*
        }

        impl $name {
            /// Every variant's name in scenario files, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),*];

            /// This variant's name in scenario files.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)*
                }
            }
        }
    };
}

choice_enum! {
    /// Reading of the injection heat sink, eq. (3); see MODEL.md "Errata and decisions".
    pub enum Injection {
        /// The paper's continuous-time reading: `m_inj` acts as a mass flow (kg/s) while the
        /// chamber is in its arc, so Q̇_inj = Q_i.
        Paper = "paper",
        /// Each full arc removes Q_i once: Q̇_inj = Q_i·ω/θ_pw while in the arc.
        PerEvent = "per_event",
    }
}

choice_enum! {
    /// How the total EM torque is split over the coils (Section 7).
    pub enum Distribution {
        /// Slope-based predictive distribution, eqs. (28–29), falling back to `Proportional`.
        Slope = "slope",
        /// Magnitude-proportional distribution, eq. (27), falling back to an equal split.
        Proportional = "proportional",
    }
}

/// Where a parameter's default comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DefaultSource {
    /// Section 10.1 or eqs. (14–15) of the paper.
    Paper,
    /// The paper leaves it open: a scenario must give it (see `scenarios/baseline.json`).
    Open,
    /// A choice of fre's where the paper is silent (MODEL.md "Errata and decisions").
    Fre,
}

/// The values a parameter may take, checked by `validate` (which adds the cross-field checks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Any finite value.
    Finite,
    /// > 0.
    Positive,
    /// ≥ 0.
    NonNegative,
    /// A temperature: ≥ −273.15 °C.
    Temperature,
    /// In (0, max]; `why` says what exceeding it would mean.
    UpTo {
        /// The largest value allowed.
        max: f64,
        /// What exceeding it would mean.
        why: &'static str,
    },
    /// A whole number in 1..=MAX_CHAMBERS.
    Chambers,
    /// Not a number: one of the variant names (the enum's `NAMES`).
    Choice(&'static [&'static str]),
}

/// Absolute zero in °C: no temperature of the model may lie below it.
pub const ABSOLUTE_ZERO_C: f64 = -273.15;

impl Bound {
    /// Whether every allowed value is a whole number (a count).
    pub fn is_whole(&self) -> bool {
        matches!(self, Bound::Chambers)
    }

    /// Whether `value` is allowed; Err is the reason, as `validate` reports it.
    pub fn check(&self, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err("must be finite".into());
        }
        match *self {
            Bound::Finite | Bound::Choice(_) => Ok(()),
            Bound::Positive if value <= 0.0 => Err("must be > 0".into()),
            Bound::NonNegative if value < 0.0 => Err("must be ≥ 0".into()),
            Bound::Temperature if value < ABSOLUTE_ZERO_C => {
                Err("below absolute zero (−273.15 °C)".into())
            }
            Bound::UpTo { .. } if value <= 0.0 => Err("must be > 0".into()),
            Bound::UpTo { max, why } if value > max => Err(why.into()),
            Bound::Chambers if !(1.0..=MAX_CHAMBERS as f64).contains(&value) => {
                Err(format!("must be in 1..={MAX_CHAMBERS}"))
            }
            _ => Ok(()),
        }
    }

    /// The interval a number must lie in, its ends as `(lowest, highest)` (±∞ where it is
    /// unbounded; an end the bound excludes, as 0 of "> 0", is given as it is): what an
    /// optimiser's box is clipped to. `None` for a choice.
    pub fn limits(&self) -> Option<(f64, f64)> {
        match *self {
            Bound::Finite => Some((f64::NEG_INFINITY, f64::INFINITY)),
            Bound::Positive | Bound::NonNegative => Some((0.0, f64::INFINITY)),
            Bound::Temperature => Some((ABSOLUTE_ZERO_C, f64::INFINITY)),
            Bound::UpTo { max, .. } => Some((0.0, max)),
            Bound::Chambers => Some((1.0, MAX_CHAMBERS as f64)),
            Bound::Choice(_) => None,
        }
    }

    /// "> 0", "[−273.15, ∞) °C", "1..=32": the range as `fre params` prints it.
    pub fn describe(&self) -> String {
        match *self {
            Bound::Finite => "any finite".into(),
            Bound::Positive => "> 0".into(),
            Bound::NonNegative => "≥ 0".into(),
            Bound::Temperature => "≥ −273.15".into(),
            Bound::UpTo { max, .. } => format!("(0, {max}]"),
            Bound::Chambers => format!("1..={MAX_CHAMBERS}"),
            Bound::Choice(names) => names.join(" | "),
        }
    }
}

/// How a field's type reads and writes as a number (sweep axes, overrides, validation).
pub trait ParamValue {
    /// The value as a number; `None` for an unset option or a choice.
    fn number(&self) -> Option<f64>;
    /// Sets the value from a number; Err names what is wrong.
    fn set_number(&mut self, name: &str, value: f64) -> Result<(), String>;
    /// The value as `fre params` prints a default.
    fn shown(&self) -> String;
}

impl ParamValue for f64 {
    fn number(&self) -> Option<f64> {
        Some(*self)
    }
    fn set_number(&mut self, _: &str, value: f64) -> Result<(), String> {
        *self = value;
        Ok(())
    }
    fn shown(&self) -> String {
        format!("{self}")
    }
}

impl ParamValue for u32 {
    fn number(&self) -> Option<f64> {
        Some(*self as f64)
    }
    fn set_number(&mut self, name: &str, value: f64) -> Result<(), String> {
        let shown = crate::number::shown(value);
        if value.fract() != 0.0 {
            return Err(format!("{name} must be a whole number, not {shown}"));
        }
        if !(0.0..=u32::MAX as f64).contains(&value) {
            return Err(format!(
                "{name} = {shown} is out of range: a count from 0 to {}",
                u32::MAX
            ));
        }
        *self = value as u32;
        Ok(())
    }
    fn shown(&self) -> String {
        format!("{self}")
    }
}

impl ParamValue for Option<f64> {
    fn number(&self) -> Option<f64> {
        *self
    }
    fn set_number(&mut self, _: &str, value: f64) -> Result<(), String> {
        *self = Some(value);
        Ok(())
    }
    fn shown(&self) -> String {
        self.map_or_else(|| "unset".into(), |v| format!("{v}"))
    }
}

macro_rules! choice_value {
    ($t:ty) => {
        impl ParamValue for $t {
            fn number(&self) -> Option<f64> {
                None
            }
            fn set_number(&mut self, name: &str, _: f64) -> Result<(), String> {
                Err(format!("`{name}` is not a numeric parameter"))
            }
            fn shown(&self) -> String {
                self.name().into()
            }
        }
    };
}
choice_value!(Injection);
choice_value!(Distribution);

/// One row of the parameter table.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    /// The field's name in scenario files and `--set`.
    pub name: &'static str,
    /// "kg m²", "°C"; "–" for a dimensionless number, "" for a choice.
    pub unit: &'static str,
    /// The values `validate` accepts.
    pub bound: Bound,
    /// Where the default comes from.
    pub provenance: DefaultSource,
    /// The paper leaves its value open: a scenario gives it, calibrated (`fre calibrate`), and
    /// the decision's model check jitters it. Every `open` parameter, and those with a default
    /// of fre's the paper does not state (`t_core0`).
    pub left_open: bool,
    /// The default as `fre params` prints it: the value, or the rule that gives it
    /// ("0.8·t_source"); "required" for an open parameter.
    pub default: fn() -> String,
    /// Sets the parameter to its default; false (and nothing changed) for an open one.
    pub reset: fn(&mut Params) -> bool,
    /// One line: what the parameter is.
    pub meaning: &'static str,
    /// The value as a number (`None`: unset, or a choice).
    pub get: fn(&Params) -> Option<f64>,
    /// The value in effect, rules applied (t_wall0 unset is 0.8·t_source).
    pub effective: fn(&Params) -> Option<f64>,
    /// Sets the parameter from a number (Err for a choice, or a non-whole chamber count).
    pub set: fn(&mut Params, f64) -> Result<(), String>,
}

impl std::fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamSpec")
            .field("name", &self.name)
            .finish()
    }
}

/// The row of `name`, if it is a parameter.
pub fn param_spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|s| s.name == name)
}

/// Every parameter of one engine instance, one field each. Units are SI except temperatures
/// (°C) and the pulse width (degrees).
///
/// Each field is a row of the parameter table: its `#[param]` attribute gives the unit, the
/// bound `validate` checks, and the default with its provenance (`paper = …`, `fre = …`, or
/// `open`: a scenario must give it; `left_open` marks a value the paper leaves open that has a
/// default of fre's all the same, as `t_core0`; a default that is a rule of other parameters adds `rule`,
/// the text `fre params` prints, and `effective`, the value in effect); the first line of its
/// doc is the meaning `fre params` prints. `#[derive(ParamTable)]` makes [`PARAMS`] and the
/// deserialisation with the table's defaults of them.
#[derive(Clone, Debug, PartialEq, Serialize, ParamTable)]
pub struct Params {
    // ---- geometry ----
    /// Number of chambers (and coils), N.
    #[param(unit = "–", bound = Bound::Chambers, paper = 6)]
    pub n_chambers: u32,
    /// Rotor radius at which steam pressure acts.
    #[param(unit = "m", bound = Bound::Positive, paper = 0.15)]
    pub r_rotor: f64,
    /// Expansion arc θ_pw.
    #[param(unit = "deg", bound = Bound::UpTo { max: 360.0, why: "an arc cannot exceed a full turn (360°)" }, paper = 40.0)]
    pub theta_pw_deg: f64,
    /// Effective vane area A_vane.
    #[param(unit = "m²", bound = Bound::Positive, open)]
    pub a_vane: f64,
    /// Chamber volume V_ch.
    #[param(unit = "m³", bound = Bound::Positive, open)]
    pub v_ch: f64,
    // ---- thermal ----
    /// Source temperature.
    #[param(unit = "°C", bound = Bound::Temperature, paper = 500.0)]
    pub t_source: f64,
    /// Ambient temperature for wall cooling.
    #[param(unit = "°C", bound = Bound::Temperature, open)]
    pub t_amb: f64,
    /// Temperature of the injected water.
    #[param(unit = "°C", bound = Bound::Temperature, open)]
    pub t_inj: f64,
    /// Minimum wall temperature for flash injection.
    #[param(unit = "°C", bound = Bound::Temperature, paper = 200.0)]
    pub t_min: f64,
    /// Injected water per event (a flow in kg/s under injection = paper).
    #[param(unit = "kg", bound = Bound::NonNegative, paper = 0.002)]
    pub m_inj: f64,
    /// Core-to-wall conductance per chamber.
    #[param(unit = "W/K", bound = Bound::NonNegative, open)]
    pub k_cw: f64,
    /// Wall-to-ambient conductance per chamber.
    #[param(unit = "W/K", bound = Bound::NonNegative, open)]
    pub k_cool: f64,
    /// Source-to-core conductance.
    #[param(unit = "W/K", bound = Bound::NonNegative, open)]
    pub k_input: f64,
    /// Heat capacity of one chamber wall.
    #[param(unit = "J/K", bound = Bound::Positive, open)]
    pub c_wall: f64,
    /// Heat capacity of the shared core.
    #[param(unit = "J/K", bound = Bound::Positive, open)]
    pub c_core: f64,
    /// Volumetric efficiency of the flash, eq. (15).
    #[param(unit = "–", bound = Bound::UpTo { max: 1.0, why: "an efficiency cannot exceed 1" }, paper = 0.25)]
    pub eta_th: f64,
    /// Chamber pressure cap.
    #[param(unit = "Pa", bound = Bound::Positive, paper = 8.0e6)]
    pub p_max: f64,
    /// Specific heat of water.
    #[param(unit = "J/(kg K)", bound = Bound::Positive, paper = 4186.0)]
    pub c_water: f64,
    /// Enthalpy of vaporisation.
    #[param(unit = "J/kg", bound = Bound::NonNegative, paper = 2.257e6)]
    pub h_vap: f64,
    /// Reading of eq. (3)'s heat sink (MODEL.md): a flow while in the arc, or once per arc.
    #[param(unit = "", bound = Bound::Choice(Injection::NAMES), fre = Injection::Paper)]
    pub injection: Injection,
    // ---- mechanical ----
    /// Rotor moment of inertia.
    #[param(unit = "kg m²", bound = Bound::Positive, paper = 0.8)]
    pub inertia: f64,
    /// Aerodynamic drag coefficient.
    #[param(unit = "N m s²", bound = Bound::NonNegative, open)]
    pub k_drag: f64,
    /// Bearing friction coefficient.
    #[param(unit = "N m s", bound = Bound::NonNegative, open)]
    pub k_bearing: f64,
    /// Constant load torque τ0.
    #[param(unit = "N m", bound = Bound::NonNegative, paper = 2.0)]
    pub tau0: f64,
    /// Speed-proportional load coefficient.
    #[param(unit = "N m s", bound = Bound::NonNegative, paper = 0.08)]
    pub k_load: f64,
    // ---- control ----
    /// EM torque cap τ_EM^max.
    #[param(unit = "N m", bound = Bound::NonNegative, open)]
    pub tau_em_max: f64,
    /// Proportional gain on the torque error.
    #[param(unit = "–", bound = Bound::NonNegative, paper = 0.8)]
    pub kp: f64,
    /// Derivative gain on τ̇_base.
    #[param(unit = "s", bound = Bound::NonNegative, paper = 0.2)]
    pub kd: f64,
    /// Speed gain.
    #[param(unit = "N m s", bound = Bound::NonNegative, paper = 0.5)]
    pub kw: f64,
    /// Torque target τ_target of eq. (22).
    #[param(unit = "N m", bound = Bound::Finite, open)]
    pub tau_target: f64,
    /// Speed target ω_target.
    #[param(unit = "rad/s", bound = Bound::Positive, paper = 25.0)]
    pub omega_target: f64,
    /// Coil distribution rule: slope-based (Section 7.2) or proportional (eq. 27).
    #[param(unit = "", bound = Bound::Choice(Distribution::NAMES), paper = Distribution::Slope)]
    pub distribution: Distribution,
    /// Per-coil torque cap (leave it out for none).
    #[param(unit = "N m", bound = Bound::Positive, fre = None, rule = "none: no per-coil cap")]
    pub tau_coil_max: Option<f64>,
    /// Time constant of the derivative filter (0: the paper's raw difference).
    #[param(unit = "s", bound = Bound::NonNegative, fre = 0.0)]
    pub kd_filter_tau: f64,
    /// Integral gain on the speed error (0: the paper's governor, without integral action).
    ///
    /// MODEL.md step 12: the integrator is held on a step where the command is saturated and
    /// the speed error would drive it further out (conditional integration, anti-windup).
    #[param(unit = "N m/rad", bound = Bound::NonNegative, fre = 0.0)]
    pub ki: f64,
    // ---- initial state ----
    /// Initial speed ("a small seed velocity").
    #[param(unit = "rad/s", bound = Bound::NonNegative, open)]
    pub omega0: f64,
    /// Initial wall temperature.
    #[param(unit = "°C", bound = Bound::Temperature, paper = None, rule = "0.8·t_source", effective = |p: &Params| Some(p.t_wall_initial()))]
    pub t_wall0: Option<f64>,
    /// Initial core temperature.
    ///
    /// The paper states only the walls' start; one uniform initial temperature is its most
    /// direct reading.
    #[param(unit = "°C", bound = Bound::Temperature, fre = None, rule = "t_wall0", effective = |p: &Params| Some(p.t_core_initial()), left_open)]
    pub t_core0: Option<f64>,
    // ---- numerics ----
    /// Time step (small enough for forward Euler: see validate).
    #[param(unit = "s", bound = Bound::Positive, paper = 1.0e-3)]
    pub dt: f64,
    /// Horizon T.
    #[param(unit = "s", bound = Bound::Positive, paper = 8.0)]
    pub t_end: f64,
    // ---- sampling ----
    /// The governor's sample period, a whole multiple of dt (leave it out: every step).
    ///
    /// MODEL.md "The governor as a sampled controller": the governor computes its command on
    /// every n_s-th step, n_s = round(t_s/dt), and holds it between. Absent, the governor
    /// samples every step (t_s = dt, the paper's reading, in which halving dt also doubles the
    /// controller's rate). Left out of a scenario's JSON when unset, so that the identity of
    /// every study without it is what it was.
    #[param(unit = "s", bound = Bound::Positive, fre = None, rule = "dt: the governor samples every step")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_s: Option<f64>,
}

/// The parameter table: the one place a parameter's unit, bound, default and meaning are
/// written (the fields of [`Params`]). `fre params`, set-by-name, sweep axis units and
/// `validate`'s per-field checks all read it.
pub const PARAMS: &[ParamSpec] = Params::TABLE;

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

    /// n_s, the steps per governor sample: round(t_s/dt), 1 without `t_s` (MODEL.md "The
    /// governor as a sampled controller"; `validate` holds t_s to a whole multiple of dt).
    pub fn steps_per_sample(&self) -> u32 {
        match self.t_s {
            None => 1,
            Some(t_s) => (t_s / self.dt).round().clamp(1.0, u32::MAX as f64) as u32,
        }
    }

    /// The period the governor's derivative and integral are taken over: t_s, or dt where
    /// n_s = 1, so that a t_s equal to dt within the contract's 1e-9 gives the paper
    /// governor's bits exactly.
    pub fn sample_period(&self) -> f64 {
        match self.t_s {
            Some(t_s) if self.steps_per_sample() > 1 => t_s,
            _ => self.dt,
        }
    }

    /// How many of the first `steps` steps are sample steps (k mod n_s = 0).
    pub fn sample_steps_in(&self, steps: u32) -> u32 {
        steps.div_ceil(self.steps_per_sample())
    }

    /// Sets the numeric parameter `name` to `value` (a sweep axis). `n_chambers` takes an
    /// integral value; `t_wall0`, `t_core0` and `tau_coil_max` become set. Err names what is
    /// wrong; the result still has to pass `validate`.
    pub fn set_numeric(&mut self, name: &str, value: f64) -> Result<(), String> {
        match param_spec(name) {
            Some(spec) => (spec.set)(self, value),
            None => Err(format!("`{name}` is not a numeric parameter")),
        }
    }

    /// The unit of a parameter, for axis labels and CSV headers ("" for an unknown name).
    pub fn unit_of(name: &str) -> &'static str {
        param_spec(name).map_or("", |s| s.unit)
    }

    /// Every numeric parameter in effect, by its scenario name (rules applied; an unset
    /// per-coil cap left out), for overrides, sweeps and error messages.
    pub fn numeric_fields(&self) -> Vec<(&'static str, f64)> {
        PARAMS
            .iter()
            .filter_map(|s| (s.effective)(self).map(|v| (s.name, v)))
            .collect()
    }
}
