//! What cannot be simulated is rejected before any step runs, with the field, its value and
//! the reason; what can be simulated but is probably a mistake is returned as a warning.

use super::params::{Params, PARAMS};

/// A parameter set that cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{field}` = {value}: {reason}")]
pub struct ParamError {
    /// The parameter's name.
    pub field: String,
    /// The offending value, as written.
    pub value: String,
    /// Why it is refused.
    pub reason: String,
}

/// Forward Euler on a linear decay ẋ = −x/τ is stable for dt/τ < 2 and free of sign flips for
/// dt/τ < 1; the model's heat equations are such decays, so their stiffness must stay below 2.
const EULER_STABILITY_LIMIT: f64 = 2.0;

/// The fewest steps a run may have: each of the three energy windows and the final quarter
/// must hold at least one step.
pub const MIN_STEPS: u32 = 8;

/// The most steps a run may have (the step index is a u32 on every backend).
pub const MAX_STEPS: u32 = 1 << 30;

fn invalid(field: &str, value: f64, reason: impl Into<String>) -> ParamError {
    ParamError {
        field: field.to_string(),
        value: crate::number::shown(value),
        reason: reason.into(),
    }
}

/// How far t_s may lie from a whole multiple of dt, relative to t_s (MODEL.md).
pub const SAMPLE_PERIOD_TOLERANCE: f64 = 1e-9;

/// MODEL.md "The governor as a sampled controller": t_s is a whole multiple n_s ≥ 1 of dt
/// within 1e-9·t_s, and (fre's choice) no longer than the run, where the governor would sample
/// once, at t = 0, and hold that command to the end.
fn check_sample_period(p: &Params, t_s: f64) -> Result<(), ParamError> {
    let n_s = (t_s / p.dt).round();
    if n_s < 1.0 {
        return Err(invalid(
            "t_s",
            t_s,
            format!(
                "the governor's sample period must be at least dt = {}",
                crate::number::shown(p.dt)
            ),
        ));
    }
    if (n_s * p.dt - t_s).abs() > SAMPLE_PERIOD_TOLERANCE * t_s {
        return Err(invalid(
            "t_s",
            t_s,
            format!(
                "must be a whole multiple of dt = {} (t_s/dt = {})",
                crate::number::shown(p.dt),
                crate::number::shown(t_s / p.dt)
            ),
        ));
    }
    if t_s > p.t_end {
        return Err(invalid(
            "t_s",
            t_s,
            format!(
                "must not exceed t_end = {}: the governor would sample only at t = 0",
                crate::number::shown(p.t_end)
            ),
        ));
    }
    Ok(())
}

/// Checks that `p` can be simulated. Returns the warnings for what is allowed but suspicious.
///
/// Each field is first held to its own bound from the parameter table (`PARAMS`); the checks
/// that relate fields (steps against t_end, Euler stability, t_min against t_source) follow,
/// written here once.
pub fn validate(p: &Params) -> Result<Vec<String>, ParamError> {
    for spec in PARAMS {
        if let Some(value) = (spec.effective)(p) {
            spec.bound
                .check(value)
                .map_err(|reason| invalid(spec.name, value, reason))?;
        }
    }

    if p.dt > p.t_end {
        return Err(invalid(
            "dt",
            p.dt,
            format!("must not exceed t_end = {}", p.t_end),
        ));
    }
    let steps = (p.t_end / p.dt).round();
    if steps < MIN_STEPS as f64 {
        return Err(invalid(
            "dt",
            p.dt,
            format!(
                "t_end/dt = {steps} steps; at least {MIN_STEPS} are needed for the report windows"
            ),
        ));
    }
    if steps > MAX_STEPS as f64 {
        return Err(invalid(
            "dt",
            p.dt,
            format!("t_end/dt = {steps} steps exceeds the limit of {MAX_STEPS}"),
        ));
    }

    if let Some(t_s) = p.t_s {
        check_sample_period(p, t_s)?;
    }

    // Stiffness of the explicit heat equations. The wall's own decay rate includes the
    // injection sink's dependence on T_i (∂Q̇_inj/∂T_i = m_inj·c_water under the paper's reading,
    // times ω/θ_pw per event, bounded here at ω_target).
    let n = p.n_chambers as f64;
    let inj_rate = match p.injection {
        super::params::Injection::Paper => p.m_inj * p.c_water,
        super::params::Injection::PerEvent => {
            p.m_inj * p.c_water * (2.0 * p.omega_target) / p.theta_pw()
        }
    };
    let wall_stiffness = p.dt * (p.k_cw + p.k_cool + inj_rate) / p.c_wall;
    if wall_stiffness >= EULER_STABILITY_LIMIT {
        return Err(invalid(
            "dt",
            p.dt,
            format!(
                "forward Euler is unstable for the walls: dt·(k_cw + k_cool + ∂Q̇_inj/∂T)/c_wall = {wall_stiffness:.3} ≥ 2; lower dt or raise c_wall"
            ),
        ));
    }
    let core_stiffness = p.dt * (p.k_input + n * p.k_cw) / p.c_core;
    if core_stiffness >= EULER_STABILITY_LIMIT {
        return Err(invalid(
            "dt",
            p.dt,
            format!(
                "forward Euler is unstable for the core: dt·(k_input + N·k_cw)/c_core = {core_stiffness:.3} ≥ 2; lower dt or raise c_core"
            ),
        ));
    }
    // The rotor's own damping at twice the target speed.
    let omega_ref = 2.0 * p.omega_target;
    let rotor_stiffness = p.dt * (2.0 * p.k_drag * omega_ref + p.k_bearing + p.k_load) / p.inertia;
    if rotor_stiffness >= EULER_STABILITY_LIMIT {
        return Err(invalid(
            "dt",
            p.dt,
            format!(
                "forward Euler is unstable for the rotor: dt·(2·k_drag·ω + k_bearing + k_load)/inertia = {rotor_stiffness:.3} ≥ 2 at ω = {omega_ref}; lower dt or raise inertia"
            ),
        ));
    }

    let mut warnings = Vec::new();
    if p.t_min >= p.t_source {
        warnings.push(format!(
            "t_min = {} °C ≥ t_source = {} °C: no wall can stay hot enough to inject once it cools",
            p.t_min, p.t_source
        ));
    }
    if wall_stiffness >= 1.0 || core_stiffness >= 1.0 {
        warnings.push(format!(
            "dt = {} s is close to the Euler limit of the heat equations (stiffness {:.2} walls, {:.2} core): temperatures may ring",
            p.dt, wall_stiffness, core_stiffness
        ));
    }
    let arc_steps = p.theta_pw() / (p.omega_target * p.dt);
    if arc_steps < 10.0 {
        warnings.push(format!(
            "dt = {} s resolves a pulse arc at ω_target with only {arc_steps:.1} steps",
            p.dt
        ));
    }
    Ok(warnings)
}
