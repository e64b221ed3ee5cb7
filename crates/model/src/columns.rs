//! The summary record's columns: one per value a run reports, with its unit and how it responds
//! to rounding. The table itself is the record's (`record::record_table!`, which generates
//! [`COLUMNS`] with the record's fields). The records' CSV header and rows, the Parquet schema,
//! and every test that must reach each field (the record against its trace, CPU against GPU)
//! read [`COLUMNS`], so a new field is written out and tested without another list to keep in
//! step.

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
            "rad" => "_rad",
            other => unreachable!("unit {other} has no CSV suffix"),
        };
        format!("{}{suffix}", self.name)
    }
}

/// The column named `name`; `None` if the table has none.
pub fn column(name: &str) -> Option<&'static Column> {
    COLUMNS.iter().find(|c| c.name == name)
}

pub use super::record::COLUMNS;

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
