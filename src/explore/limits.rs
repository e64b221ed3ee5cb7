//! How large a study may grow on this machine: checked before anything is allocated, so that an
//! oversized grid is an error that names it, never an allocation abort.

use super::run::CurvePoint;
use crate::model::{Predicates, Regime};

/// The most values one sweep axis may have.
pub const MAX_AXIS_VALUES: u64 = 10_000_000;

/// Bytes the sweep keeps per instance until the analysis has run: its regime, predicates and
/// (E_ctrl, ε_ω) pair, and on a one-axis sweep its curve point (explore::run), doubled for
/// the analyses' own working copies (fronts, per-condition tables, boundary columns).
pub const BYTES_PER_INSTANCE: u64 = 2
    * (std::mem::size_of::<Regime>()
        + std::mem::size_of::<Predicates>()
        + std::mem::size_of::<(f64, f64)>()
        + std::mem::size_of::<CurvePoint>()) as u64;

/// The environment variable that sets the memory a study may use, in bytes or with a K, M, G or
/// T suffix (powers of 1024).
pub const MEMORY_LIMIT_VAR: &str = "FRE_MEMORY_LIMIT";

/// Where the memory limit came from.
#[derive(Clone, Debug)]
pub struct MemoryLimit {
    pub bytes: u64,
    pub source: String,
}

impl MemoryLimit {
    /// `None` when `bytes` fit; else why not: "6.0 TiB, more than the 11.3 GiB fre may use
    /// (half of the 22.6 GiB available; …)", for the caller to put after what needs them.
    pub fn exceeded_by(&self, bytes: f64) -> Option<String> {
        (bytes > self.bytes as f64).then(|| {
            format!(
                "{}, more than the {} fre may use ({})",
                human_bytes(bytes.min(u64::MAX as f64) as u64),
                human_bytes(self.bytes),
                self.source
            )
        })
    }
}

/// The memory a study may use: [`MEMORY_LIMIT_VAR`] when set, else half of the memory this
/// machine has available now (`/proc/meminfo`), else 4 GiB. Err names the variable and why
/// its value is not a size.
pub fn memory_limit() -> Result<MemoryLimit, String> {
    if let Ok(text) = std::env::var(MEMORY_LIMIT_VAR) {
        let bytes = parse_size(&text).ok_or_else(|| {
            format!("{MEMORY_LIMIT_VAR}={text}: not a size (bytes, or a number with K, M, G or T)")
        })?;
        return Ok(MemoryLimit {
            bytes,
            source: format!("{MEMORY_LIMIT_VAR}={text}"),
        });
    }
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kib| kib * 1024)
    });
    Ok(match available {
        Some(b) => MemoryLimit {
            bytes: b / 2,
            source: format!(
                "half of the {} available; set {MEMORY_LIMIT_VAR} to change",
                human_bytes(b)
            ),
        },
        None => MemoryLimit {
            bytes: 4 << 30,
            source: format!("default; set {MEMORY_LIMIT_VAR} to change"),
        },
    })
}

/// "16G", "512M", "1000000": a size in bytes.
pub fn parse_size(text: &str) -> Option<u64> {
    let t = text.trim();
    let (digits, shift) = match t.chars().last()?.to_ascii_uppercase() {
        'K' => (&t[..t.len() - 1], 10),
        'M' => (&t[..t.len() - 1], 20),
        'G' => (&t[..t.len() - 1], 30),
        'T' => (&t[..t.len() - 1], 40),
        _ => (t, 0),
    };
    let v: f64 = digits.trim().parse().ok()?;
    let bytes = v * (1u64 << shift) as f64;
    (v.is_finite() && v > 0.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// "1.5 GiB".
pub fn human_bytes(b: u64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b as f64;
    let mut k = 0;
    while v >= 1024.0 && k + 1 < units.len() {
        v /= 1024.0;
        k += 1;
    }
    format!("{v:.1} {}", units[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_and_without_suffix() {
        assert_eq!(parse_size("1000"), Some(1000));
        assert_eq!(parse_size("2K"), Some(2048));
        assert_eq!(parse_size("1.5g"), Some(3 << 29));
        assert_eq!(parse_size("0"), None);
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size(""), None);
        assert_eq!(parse_size("99999999T"), None);
    }
}
