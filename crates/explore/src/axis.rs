//! One axis of a sweep's grid: a parameter and its values, in order, and how values computed
//! along an axis are tidied so that they print as the user wrote them.

use serde::Serialize;

/// One axis: a parameter and its values, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Axis {
    /// The parameter the axis sweeps (a numeric field of `Params`).
    pub param: String,
    /// Its unit, from the parameter table.
    pub unit: &'static str,
    /// The values, in grid order.
    pub values: Vec<f64>,
}

impl Axis {
    /// "kp (–)", "tau0 (N m)": how plots and CSV headers name the axis.
    pub fn label(&self) -> String {
        format!("{} ({})", self.param, self.unit)
    }

    /// The index of the value nearest to `x`.
    pub fn nearest(&self, x: f64) -> usize {
        let mut best = 0;
        for (i, v) in self.values.iter().enumerate() {
            if (v - x).abs() < (self.values[best] - x).abs() {
                best = i;
            }
        }
        best
    }
}

/// Rounds away the float noise of `from + i·step` (0.1·3 = 0.30000000000000004) so that axis
/// values print and compare as the user wrote them.
pub fn tidy(x: f64) -> f64 {
    let r = (x * 1e9).round() / 1e9;
    if (r - x).abs() <= 1e-12 * x.abs().max(1.0) {
        r
    } else {
        x
    }
}
