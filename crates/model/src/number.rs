//! How fre writes a number in a message or a label: to 15 significant digits, so that the
//! float noise of arithmetic (0.1·3 = 0.30000000000000004, a refined step's 0.05000000000000001)
//! does not show, and with an exponent outside 1e-4..1e15, so that 1e308 is not 309 digits.
//! Files keep every digit (records, `summary.json`); this is for what a person reads.

/// `v` as a person reads it (module docs).
pub fn shown(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    // Rounded to 15 significant digits, then written the shortest way that reads back as that.
    let rounded: f64 = format!("{v:.14e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::shown;

    #[test]
    fn numbers_read_as_written_without_noise_or_hundreds_of_digits() {
        for (v, want) in [
            (0.05000000000000001, "0.05"),
            (0.1 * 3.0, "0.3"),
            (1e308, "1e308"),
            (-2.5e-7, "-2.5e-7"),
            (1234.5, "1234.5"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (11.52, "11.52"),
            (1e10, "10000000000"),
            (1e15, "1e15"),
        ] {
            assert_eq!(shown(v), want, "{v:?}");
        }
    }
}
