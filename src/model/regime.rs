//! The host-side regime classifier (MODEL.md "Regimes"): one function of the summary record,
//! shared by every backend, with thresholds a scenario may override under `"regimes"`.
//!
//! Rules, checked in this order (the first that holds names the regime):
//!
//! 1. **invalid**: the run went non-finite.
//! 2. **thermal_collapse**: the thermal side has failed: over the final quarter, more than
//!    `collapse_dark_fraction` of the in-arc chamber time was dark, or the mean wall temperature
//!    is at or below `t_min + collapse_wall_margin`. Checked before stall because a collapse
//!    usually ends in a stall (Section 9.4); the cause is what a designer needs to see.
//! 3. **stall**: the rotor has (nearly) stopped with the chambers still hot: the largest ω of the
//!    final quarter is below `stall_speed_fraction · ω_target` (Section 9.3).
//! 4. **oscillatory**: ω still swings by more than `oscillation_p2p` peak-to-peak over the final
//!    quarter once its linear trend is removed (Section 9.2). The trend is taken out so that a
//!    run still creeping towards its settled speed is judged by where it settles, not called
//!    an oscillation.
//! 5. **overspeed**: settled above the band, mean ω > ω_target + `speed_band`: the thermal torque
//!    alone exceeds the demand and the EM layer cannot brake.
//! 6. **underspeed**: settled below the band, mean ω < ω_target − `speed_band`, chambers hot. The
//!    usual cause is an EM layer at its cap (the record's `em_saturated_fraction` says how
//!    often); a proportional-only speed loop with too little `kw` can also settle low without
//!    saturating, and that is underspeed too: the design misses its target either way.
//! 7. **steady**: otherwise, settled within the band (Section 9.1).

use serde::{Deserialize, Serialize};

use super::params::Params;
use super::record::{detrended_swing, SummaryRecord};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    Steady,
    Oscillatory,
    Stall,
    ThermalCollapse,
    Overspeed,
    Underspeed,
    Invalid,
}

impl Regime {
    pub const ALL: [Regime; 7] = [
        Regime::Steady,
        Regime::Oscillatory,
        Regime::Stall,
        Regime::ThermalCollapse,
        Regime::Overspeed,
        Regime::Underspeed,
        Regime::Invalid,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Regime::Steady => "steady",
            Regime::Oscillatory => "oscillatory",
            Regime::Stall => "stall",
            Regime::ThermalCollapse => "thermal_collapse",
            Regime::Overspeed => "overspeed",
            Regime::Underspeed => "underspeed",
            Regime::Invalid => "invalid",
        }
    }
}

impl std::fmt::Display for Regime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Classifier thresholds; a scenario's `"regimes"` object overrides any of them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegimeThresholds {
    /// Half-width of the settled band around ω_target, rad/s. Default 1.0 (4 % of the paper's
    /// 25 rad/s: wider than the paper's 0.4 rad/s claim, which is checked separately, so that
    /// the proportional speed loop's small offset still counts as regulated).
    pub speed_band: f64,
    /// Detrended peak-to-peak ω over the final quarter above which a run is oscillatory,
    /// rad/s. Default 2.0: well above the per-pulse ripple of a settled run (~0.5 rad/s for the
    /// baseline).
    pub oscillation_p2p: f64,
    /// A run whose largest final-quarter ω is below this fraction of ω_target has stalled, –.
    /// Default 0.1.
    pub stall_speed_fraction: f64,
    /// Fraction of in-arc chamber time dark above which the thermal side has collapsed, –.
    /// Default 0.5.
    pub collapse_dark_fraction: f64,
    /// The thermal side has collapsed when the final-quarter mean wall temperature is at or
    /// below t_min plus this margin, °C. Default 0.
    pub collapse_wall_margin: f64,
}

impl Default for RegimeThresholds {
    fn default() -> Self {
        RegimeThresholds {
            speed_band: 1.0,
            oscillation_p2p: 2.0,
            stall_speed_fraction: 0.1,
            collapse_dark_fraction: 0.5,
            collapse_wall_margin: 0.0,
        }
    }
}

/// Names the regime of one run from its record (rules in the module docs).
pub fn classify(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> Regime {
    if !r.is_ok() {
        return Regime::Invalid;
    }
    if r.dark_fraction > th.collapse_dark_fraction
        || r.t_wall_mean <= p.t_min + th.collapse_wall_margin
    {
        return Regime::ThermalCollapse;
    }
    if r.omega_max < th.stall_speed_fraction * p.omega_target {
        return Regime::Stall;
    }
    if detrended_swing(r, p.t_end) > th.oscillation_p2p {
        return Regime::Oscillatory;
    }
    if r.omega_mean > p.omega_target + th.speed_band {
        return Regime::Overspeed;
    }
    if r.omega_mean < p.omega_target - th.speed_band {
        return Regime::Underspeed;
    }
    Regime::Steady
}
