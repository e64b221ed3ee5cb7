//! Where a result came from, as every `summary.json` (and `records.parquet`'s metadata) records
//! it: the fre version and commit, the scenario file, the `--set` overrides and the parameters
//! they resolved to, a hash of the grid, and when the command started and finished, so that a
//! result can be rerun exactly and two results compared.

use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

use fre_explore::fingerprint::grid_hash;
use fre_model::{Params, Scenario};

#[derive(Serialize)]
pub struct Provenance<'a> {
    pub fre_version: &'static str,
    /// The commit fre was built from, when it was built in a git checkout (`build.rs`).
    pub git_commit: Option<&'static str>,
    pub scenario_file: &'a str,
    pub overrides: &'a [String],
    /// The base parameters after `extends` and the overrides (a sweep's axes vary some).
    pub params: &'a Params,
    /// FNV-1a (64 bits, hex) of the grid as JSON: the base parameters and every axis's values.
    /// Two results with the same hash ran the same instances.
    pub grid_hash: String,
    /// The SIMD path the CPU backend ran on (`avx512`, `avx2`, `sse2`, `neon`): every path
    /// gives the same bits, so this says only how fast it could have been.
    pub cpu_simd: &'static str,
    /// When the command started and when it wrote this, UTC (RFC 3339).
    pub started_utc: String,
    pub finished_utc: Option<String>,
}

impl<'a> Provenance<'a> {
    /// The provenance of a command on `scenario` over `grid` (what defines its instances: the
    /// parameters, and a sweep's axes), started now.
    pub fn of(scenario: &'a Scenario, grid: &impl Serialize) -> Self {
        Provenance {
            fre_version: env!("CARGO_PKG_VERSION"),
            git_commit: option_env!("FRE_GIT_COMMIT"),
            scenario_file: &scenario.origin,
            overrides: &scenario.overrides,
            params: &scenario.params,
            grid_hash: grid_hash(grid),
            cpu_simd: fre_explore::backend::SimdPath::current().name(),
            started_utc: utc(SystemTime::now()),
            finished_utc: None,
        }
    }

    /// Marks the results as written now.
    pub fn finish(&mut self) {
        self.finished_utc = Some(utc(SystemTime::now()));
    }
}

/// `t` as RFC 3339 UTC to the second ("2026-12-16T21:50:55Z").
pub fn utc(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn utc_writes_the_civil_date() {
        assert_eq!(utc(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        let at = |s: u64| utc(UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(1_700_000_000), "2023-11-14T22:13:20Z");
        // A leap day and the turn of a century year that is a leap year.
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(4_107_542_399), "2100-02-28T23:59:59Z");
    }
}
