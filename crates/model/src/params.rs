//! The parameters of one engine instance, named as in the model contract (`MODEL.md`) and in
//! scenario files.
//!
//! One table ([`PARAMS`], written by the `params!` rows below) gives each parameter its type,
//! unit, bound, default with provenance and meaning; the struct, its deserialisation, set-by-
//! name, the units and `validate`'s per-field checks are generated from it, and `fre params`
//! prints it. Where the paper gives a value (Section 10.1 and eqs. 14–15), it is the default.
//! Every value the paper leaves open has **no default**: a scenario must give it, so that each
//! calibration choice lives in a scenario file with its provenance (see `scenarios/baseline.json`)
//! and never as an unexplained literal in code.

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
pub enum Provenance {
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
        if value.fract() != 0.0 || !(0.0..=u32::MAX as f64).contains(&value) {
            return Err(format!("{name} must be a whole number, not {value}"));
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
    pub provenance: Provenance,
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

/// Defines [`Params`], its deserialisation with the table's defaults, and [`PARAMS`], from one
/// row per parameter: `name: type [unit, bound] provenance = default => "meaning";`. An open
/// row has no default (a scenario must give it); a default that is a rule of other parameters
/// adds `, rule "text", effective |p| value` (the text for `fre params`, the value in effect).
/// The default is an expression of the field's
/// type (`open` rows have none: a scenario must give them).
macro_rules! params {
    ($(
        $(#[doc = $doc:literal])*
        $name:ident : $ty:ty [$unit:literal, $bound:expr]
            $prov:ident $(= $default:expr)? $(, rule $rule:literal $(, effective $eff:expr)?)?
            => $meaning:literal;
    )*) => {
        /// Every parameter of one engine instance, one row of the table below each. Units are
        /// SI except temperatures (°C) and the pulse width (degrees).
        #[derive(Clone, Debug, PartialEq, Serialize)]
        pub struct Params {
            $(
                #[doc = $meaning]
                $(#[doc = $doc])*
                pub $name: $ty,
            )*
        }

        /// What a scenario's `base` may hold: every field optional, so that a missing one
        /// takes the table's default or, where the paper leaves it open, is an error naming it.
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct RawParams {
            $(
                #[serde(default)]
                $name: Option<$ty>,
            )*
        }

        impl<'de> Deserialize<'de> for Params {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let raw = RawParams::deserialize(d)?;
                Ok(Params {
                    $(
                        $name: match raw.$name {
                            Some(v) => v,
                            None => params!(@default $prov $($default)?)
                                .ok_or_else(|| serde::de::Error::missing_field(stringify!($name)))?,
                        },
                    )*
                })
            }
        }

        /// The parameter table: the one place a parameter's unit, bound, default and meaning
        /// are written. `fre params`, set-by-name, sweep axis units and `validate`'s per-field
        /// checks all read it.
        pub const PARAMS: &[ParamSpec] = &[$(
            ParamSpec {
                name: stringify!($name),
                unit: $unit,
                bound: $bound,
                provenance: Provenance::$prov,
                default: || params!(@shown $ty, $prov $($default)? $(, $rule)?),
                reset: |p: &mut Params| {
                    let d: Option<$ty> = params!(@default $prov $($default)?);
                    d.map(|v| p.$name = v).is_some()
                },
                meaning: $meaning,
                get: |p: &Params| ParamValue::number(&p.$name),
                effective: params!(@effective $name $($($eff)?)?),
                set: |p: &mut Params, v: f64| ParamValue::set_number(&mut p.$name, stringify!($name), v),
            },
        )*];
    };
    (@default Open) => { None };
    (@default $prov:ident $default:expr) => { Some($default) };
    (@shown $ty:ty, Open) => { String::from("required") };
    (@shown $ty:ty, $prov:ident $default:expr) => { ParamValue::shown(&{ let v: $ty = $default; v }) };
    (@shown $ty:ty, $prov:ident $default:expr, $rule:literal) => { String::from($rule) };
    (@effective $name:ident) => { |p: &Params| ParamValue::number(&p.$name) };
    (@effective $name:ident $eff:expr) => { $eff };
}

params! {
    // ---- geometry ----
    n_chambers: u32 ["–", Bound::Chambers] Paper = 6
        => "Number of chambers (and coils), N.";
    r_rotor: f64 ["m", Bound::Positive] Paper = 0.15
        => "Rotor radius at which steam pressure acts.";
    theta_pw_deg: f64 ["deg", Bound::UpTo { max: 360.0, why: "an arc cannot exceed a full turn (360°)" }]
        Paper = 40.0
        => "Expansion arc θ_pw.";
    a_vane: f64 ["m²", Bound::Positive] Open
        => "Effective vane area A_vane.";
    v_ch: f64 ["m³", Bound::Positive] Open
        => "Chamber volume V_ch.";
    // ---- thermal ----
    t_source: f64 ["°C", Bound::Temperature] Paper = 500.0
        => "Source temperature.";
    t_amb: f64 ["°C", Bound::Temperature] Open
        => "Ambient temperature for wall cooling.";
    t_inj: f64 ["°C", Bound::Temperature] Open
        => "Temperature of the injected water.";
    t_min: f64 ["°C", Bound::Temperature] Paper = 200.0
        => "Minimum wall temperature for flash injection.";
    m_inj: f64 ["kg", Bound::NonNegative] Paper = 0.002
        => "Injected water per event (a flow in kg/s under injection = paper).";
    k_cw: f64 ["W/K", Bound::NonNegative] Open
        => "Core-to-wall conductance per chamber.";
    k_cool: f64 ["W/K", Bound::NonNegative] Open
        => "Wall-to-ambient conductance per chamber.";
    k_input: f64 ["W/K", Bound::NonNegative] Open
        => "Source-to-core conductance.";
    c_wall: f64 ["J/K", Bound::Positive] Open
        => "Heat capacity of one chamber wall.";
    c_core: f64 ["J/K", Bound::Positive] Open
        => "Heat capacity of the shared core.";
    eta_th: f64 ["–", Bound::UpTo { max: 1.0, why: "an efficiency cannot exceed 1" }]
        Paper = 0.25
        => "Volumetric efficiency of the flash, eq. (15).";
    p_max: f64 ["Pa", Bound::Positive] Paper = 8.0e6
        => "Chamber pressure cap.";
    c_water: f64 ["J/(kg K)", Bound::Positive] Paper = 4186.0
        => "Specific heat of water.";
    h_vap: f64 ["J/kg", Bound::NonNegative] Paper = 2.257e6
        => "Enthalpy of vaporisation.";
    injection: Injection ["", Bound::Choice(Injection::NAMES)]
        Fre = Injection::Paper
        => "Reading of eq. (3)'s heat sink (MODEL.md): a flow while in the arc, or once per arc.";
    // ---- mechanical ----
    inertia: f64 ["kg m²", Bound::Positive] Paper = 0.8
        => "Rotor moment of inertia.";
    k_drag: f64 ["N m s²", Bound::NonNegative] Open
        => "Aerodynamic drag coefficient.";
    k_bearing: f64 ["N m s", Bound::NonNegative] Open
        => "Bearing friction coefficient.";
    tau0: f64 ["N m", Bound::NonNegative] Paper = 2.0
        => "Constant load torque τ0.";
    k_load: f64 ["N m s", Bound::NonNegative] Paper = 0.08
        => "Speed-proportional load coefficient.";
    // ---- control ----
    tau_em_max: f64 ["N m", Bound::NonNegative] Open
        => "EM torque cap τ_EM^max.";
    kp: f64 ["–", Bound::NonNegative] Paper = 0.8
        => "Proportional gain on the torque error.";
    kd: f64 ["s", Bound::NonNegative] Paper = 0.2
        => "Derivative gain on τ̇_base.";
    kw: f64 ["N m s", Bound::NonNegative] Paper = 0.5
        => "Speed gain.";
    tau_target: f64 ["N m", Bound::Finite] Open
        => "Torque target τ_target of eq. (22).";
    omega_target: f64 ["rad/s", Bound::Positive] Paper = 25.0
        => "Speed target ω_target.";
    distribution: Distribution ["", Bound::Choice(Distribution::NAMES)]
        Paper = Distribution::Slope
        => "Coil distribution rule: slope-based (Section 7.2) or proportional (eq. 27).";
    tau_coil_max: Option<f64> ["N m", Bound::Positive] Fre = None, rule "none: no per-coil cap"
        => "Per-coil torque cap (leave it out for none).";
    kd_filter_tau: f64 ["s", Bound::NonNegative] Fre = 0.0
        => "Time constant of the derivative filter (0: the paper's raw difference).";
    /// MODEL.md step 12: the integrator is held on a step where the command is saturated and
    /// the speed error would drive it further out (conditional integration, anti-windup).
    ki: f64 ["N m/rad", Bound::NonNegative] Fre = 0.0
        => "Integral gain on the speed error (0: the paper's governor, without integral action).";
    // ---- initial state ----
    omega0: f64 ["rad/s", Bound::NonNegative] Open
        => "Initial speed (\"a small seed velocity\").";
    t_wall0: Option<f64> ["°C", Bound::Temperature] Paper = None, rule "0.8·t_source", effective |p: &Params| Some(p.t_wall_initial())
        => "Initial wall temperature.";
    /// The paper states only the walls' start; one uniform initial temperature is its most
    /// direct reading.
    t_core0: Option<f64> ["°C", Bound::Temperature] Fre = None, rule "t_wall0", effective |p: &Params| Some(p.t_core_initial())
        => "Initial core temperature.";
    // ---- numerics ----
    dt: f64 ["s", Bound::Positive] Paper = 1.0e-3
        => "Time step (small enough for forward Euler: see validate).";
    t_end: f64 ["s", Bound::Positive] Paper = 8.0
        => "Horizon T.";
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
