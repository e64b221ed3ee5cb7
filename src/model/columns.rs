//! The summary record as a table of columns: one row per value a run reports, with its unit and
//! how it responds to rounding. The records' CSV header and rows, and every test that must reach
//! each field (the record against its trace, CPU against GPU), read this one table, so a new
//! field added here is written out and tested without another list to keep in step.

use super::record::SummaryRecord;

/// How a column responds to the rounding of the backend that computed it: the rule the
/// cross-backend tests hold it to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensitivity {
    /// An integral or mean of slowly varying quantities (temperatures, E_th, E_load): f32 and
    /// f64 agree within 1e-3 relative.
    Smooth,
    /// Follows the switched EM layer or samples a rippling signal (a point value, an extreme,
    /// a count of gated steps): held to the model's own rounding spread.
    Rippling,
    /// The same on every backend: the step count and the status.
    Exact,
}

/// One column of the record.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// The field's name (the CSV header appends the unit's suffix).
    pub name: &'static str,
    /// SI unit as printed; "" for a ratio or a count.
    pub unit: &'static str,
    pub sensitivity: Sensitivity,
    /// A function of other columns (a ratio such as f_EM) rather than a quantity a backend
    /// accumulates: tested through the columns it is made of.
    pub derived: bool,
    pub value: fn(&SummaryRecord) -> f64,
}

impl Column {
    /// The CSV header: the name with the unit as a suffix (`e_th_J`, `omega_slope_rad_s2`).
    pub fn header(&self) -> String {
        let suffix = match self.unit {
            "" => "",
            "J" => "_J",
            "rad/s" => "_rad_s",
            "rad/s²" => "_rad_s2",
            "°C" => "_C",
            "N m" => "_Nm",
            other => unreachable!("unit {other} has no CSV suffix"),
        };
        format!("{}{suffix}", self.name)
    }
}

/// The column named `name`; `None` if the table has none.
pub fn column(name: &str) -> Option<&'static Column> {
    COLUMNS.iter().find(|c| c.name == name)
}

macro_rules! columns {
    ($($name:literal $unit:literal $sens:ident $($derived:ident)? => |$r:ident| $value:expr;)*) => {
        /// Every column of the record, in the order of `records.csv`.
        pub const COLUMNS: &[Column] = &[$(Column {
            name: $name,
            unit: $unit,
            sensitivity: Sensitivity::$sens,
            derived: columns!(@derived $($derived)?),
            value: |$r: &SummaryRecord| $value,
        }),*];
    };
    (@derived derived) => { true };
    (@derived) => { false };
}

columns! {
    "non_finite" "" Exact => |r| if r.is_ok() { 0.0 } else { 1.0 };
    "steps_run" "" Exact => |r| r.steps_run as f64;
    "e_th" "J" Smooth => |r| r.e_th;
    "e_em" "J" Rippling => |r| r.e_em;
    "e_fr" "J" Rippling => |r| r.e_fr;
    "e_load" "J" Smooth => |r| r.e_load;
    "ke_0" "J" Smooth => |r| r.ke_0;
    "ke_end" "J" Rippling => |r| r.ke_end;
    "e_th_w0" "J" Smooth => |r| r.e_th_window[0];
    "e_th_w1" "J" Smooth => |r| r.e_th_window[1];
    "e_th_w2" "J" Smooth => |r| r.e_th_window[2];
    "e_em_w0" "J" Rippling => |r| r.e_em_window[0];
    "e_em_w1" "J" Rippling => |r| r.e_em_window[1];
    "e_em_w2" "J" Rippling => |r| r.e_em_window[2];
    "heat_input" "J" Smooth => |r| r.heat_input;
    "heat_cool" "J" Smooth => |r| r.heat_cool;
    "heat_inj" "J" Rippling => |r| r.heat_inj;
    "heat_stored" "J" Rippling => |r| r.heat_stored;
    "eps_omega" "rad/s" Rippling => |r| r.eps_omega;
    "omega_mean" "rad/s" Rippling => |r| r.omega_mean;
    "omega_slope" "rad/s²" Rippling => |r| r.omega_slope;
    "omega_min" "rad/s" Rippling => |r| r.omega_min;
    "omega_max" "rad/s" Rippling => |r| r.omega_max;
    "t_wall_mean" "°C" Smooth => |r| r.t_wall_mean;
    "t_wall_min" "°C" Rippling => |r| r.t_wall_min;
    "dark_fraction" "" Rippling => |r| r.dark_fraction;
    "em_saturated_fraction" "" Rippling => |r| r.em_saturated_fraction;
    "tau_th_max" "N m" Rippling => |r| r.tau_th_max;
    "tau_th_min" "N m" Rippling => |r| r.tau_th_min;
    "tau_th_mean" "N m" Rippling => |r| r.tau_th_mean;
    "omega_peak" "rad/s" Rippling => |r| r.omega_peak;
    "omega_final" "rad/s" Rippling => |r| r.omega_final;
    "t_core_final" "°C" Smooth => |r| r.t_core_final;
    "t_core_min" "°C" Smooth => |r| r.t_core_min;
    "e_coil_max" "J" Rippling => |r| r.e_coil_max;
    "e_coil_min" "J" Rippling => |r| r.e_coil_min;
    "omega_clamp_steps" "" Rippling => |r| r.omega_clamp_steps as f64;
    "late_speed_dev_max" "rad/s" Rippling => |r| r.late_speed_dev_max;
    "t_wall_final_min" "°C" Rippling => |r| r.t_wall_final_min;
    "t_wall_final_max" "°C" Rippling => |r| r.t_wall_final_max;
    "t_wall_final_mean" "°C" Rippling => |r| r.t_wall_final_mean;
    "e_load_fq" "J" Rippling => |r| r.e_load_fq;
    "e_input_fq" "J" Rippling => |r| r.e_input_fq;
    "ke_fq_start" "J" Rippling => |r| r.ke_fq_start;
    "f_em" "" Rippling derived => |r| r.f_em();
    "f_em_w0" "" Rippling derived => |r| r.f_em_window(0);
    "f_em_w1" "" Rippling derived => |r| r.f_em_window(1);
    "f_em_w2" "" Rippling derived => |r| r.f_em_window(2);
    "eta_load" "" Rippling derived => |r| r.eta_load();
    "eta_ke" "" Rippling derived => |r| r.eta_ke();
    "ripple" "" Rippling derived => |r| r.ripple();
    "eta_settled" "" Rippling derived => |r| r.eta_settled();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_are_the_names_with_their_unit_and_all_distinct() {
        assert_eq!(column("e_th").unwrap().header(), "e_th_J");
        assert_eq!(column("eps_omega").unwrap().header(), "eps_omega_rad_s");
        assert_eq!(
            column("omega_slope").unwrap().header(),
            "omega_slope_rad_s2"
        );
        assert_eq!(column("t_wall_min").unwrap().header(), "t_wall_min_C");
        assert_eq!(column("tau_th_max").unwrap().header(), "tau_th_max_Nm");
        assert_eq!(column("dark_fraction").unwrap().header(), "dark_fraction");
        let headers: std::collections::BTreeSet<String> =
            COLUMNS.iter().map(Column::header).collect();
        assert_eq!(headers.len(), COLUMNS.len(), "two columns share a header");
        assert!(column("no_such_column").is_none());
    }
}
