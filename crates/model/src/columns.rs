//! What a column of the summary record is: a value a run reports, with its unit and how it
//! responds to rounding. The columns themselves are the record's (`record::COLUMNS`, derived
//! from the `#[column]` attributes of its fields), so this file knows nothing of the record's type:
//! the records' CSV header and rows, the Parquet schema, and every test that must reach each
//! field (the record against its trace, CPU against GPU) read `record::COLUMNS`, so a new field
//! is written out and tested without another list to keep in step.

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

/// One column of records of type `R` (the summary record's: `Column<SummaryRecord>`).
#[derive(Clone, Copy, Debug)]
pub struct Column<R> {
    /// The field's name (the CSV header appends the unit's suffix).
    pub name: &'static str,
    /// SI unit as printed; "" for a ratio or a count.
    pub unit: &'static str,
    pub sensitivity: Sensitivity,
    pub value: fn(&R) -> f64,
    /// Puts a stored value back into a record: how the journal and a shard's part read their
    /// records. `None` for a derived column, a function of other columns (a ratio such as
    /// f_EM) rather than a quantity a backend accumulates: it is not stored, and it is tested
    /// through the columns it is made of.
    pub set: Option<fn(&mut R, f64)>,
    /// Whether every value is a whole number (a count of steps: the field is an integer), so
    /// that a typed table (Python's Arrow records) holds it as an integer.
    pub whole: bool,
}

impl<R> Column<R> {
    /// Whether the column is a function of other columns (it has no setter).
    pub fn is_derived(&self) -> bool {
        self.set.is_none()
    }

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
            "W" => "_W",
            other => unreachable!("unit {other} has no CSV suffix"),
        };
        format!("{}{suffix}", self.name)
    }
}
