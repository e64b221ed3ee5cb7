//! How large a study may grow on this machine: checked before anything is allocated, so that an
//! oversized grid is an error that names it, never an allocation abort.

use std::sync::RwLock;

/// The most values one sweep axis may have.
pub const MAX_AXIS_VALUES: u64 = 10_000_000;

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

/// What the program chose ([`choose_memory_limit`]): a limit, and what the default's message
/// tells the user to do to change it.
struct Chosen {
    limit: Option<MemoryLimit>,
    how_to_change: String,
}

static CHOSEN: RwLock<Chosen> = RwLock::new(Chosen {
    limit: None,
    how_to_change: String::new(),
});

/// Makes `limit` the memory a study may use from now on (`None`: the default, half of what is
/// available), and `how_to_change` what the default's messages add ("set FRE_MEMORY_LIMIT to
/// change"). The `fre` binary calls it from its settings before any work.
pub fn choose_memory_limit(limit: Option<MemoryLimit>, how_to_change: &str) {
    let mut chosen = CHOSEN.write().unwrap_or_else(|e| e.into_inner());
    *chosen = Chosen {
        limit,
        how_to_change: how_to_change.to_string(),
    };
}

/// The memory a study may use: the chosen limit ([`choose_memory_limit`]), else half of the
/// memory this machine has available now (`/proc/meminfo`), else 4 GiB.
pub fn memory_limit() -> MemoryLimit {
    let chosen = CHOSEN.read().unwrap_or_else(|e| e.into_inner());
    if let Some(limit) = &chosen.limit {
        return limit.clone();
    }
    let change = match chosen.how_to_change.as_str() {
        "" => String::new(),
        how => format!("; {how}"),
    };
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kib| kib * 1024)
    });
    match available {
        Some(b) => MemoryLimit {
            bytes: b / 2,
            source: format!("half of the {} available{change}", human_bytes(b)),
        },
        None => MemoryLimit {
            bytes: 4 << 30,
            source: format!("default{change}"),
        },
    }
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
