//! The host-side regime classifier (MODEL.md "Regimes"): one function of the summary record,
//! shared by every backend, with thresholds a scenario may override under `"regimes"`.
//!
//! The classifier first evaluates one **predicate** per failure or behaviour, each from its
//! own threshold and each its own column in `records.csv`, so that a boundary can be searched
//! on the predicate that defines it and a run that is, say, both stalled and collapsed shows as
//! both. The regime is then a fixed priority over the predicates: the first that holds names it.
//!
//! 1. **invalid** (`non_finite`): the run went non-finite.
//! 2. **thermal_collapse** (`collapsed`): the thermal side has failed: over the final quarter,
//!    more than `collapse_dark_fraction` of the in-arc chamber time was dark, or the mean wall
//!    temperature is at or below `t_min + collapse_wall_margin`. Before stall because a
//!    collapse usually ends in a stall (Section 9.4); the cause is what a designer needs to see.
//! 3. **stall** (`stalled`): the rotor has (nearly) stopped: the largest ω of the final quarter
//!    is below `stall_speed_fraction · ω_target` (Section 9.3).
//! 4. **transient** (`transient`): the run is still converging at the horizon, so its settled
//!    behaviour cannot be judged from it: over the final quarter ω has a least-squares trend
//!    steeper than `transient_slope`, and that trend accounts for at least
//!    `transient_trend_share` of the peak-to-peak range (|slope|·T/4 ≥ share·(ω_max − ω_min)).
//!    The second condition keeps an oscillation, whose fitted slope over a partial cycle is not
//!    a drift, out of this class. Run such a design longer before judging it.
//! 5. **oscillatory** (`oscillating`): ω still swings by more than `oscillation_p2p`
//!    peak-to-peak over the final quarter once its linear trend is removed (Section 9.2).
//! 6. **overspeed** (`above_band`): settled above the band, mean ω > ω_target + `speed_band`:
//!    the thermal torque alone exceeds the demand and the EM layer cannot brake.
//! 7. **underspeed** (`below_band`): settled below the band, mean ω < ω_target − `speed_band`.
//!    The usual cause is an EM layer at its cap (the record's `em_saturated_fraction` says how
//!    often); the speed term is proportional, so under a torque deficit the governor also
//!    droops below the target without saturating (MODEL.md errata), and that is underspeed too:
//!    the design misses its target either way.
//! 8. **steady**: none of the above, settled within the band (Section 9.1).

use serde::{Deserialize, Serialize};

use super::params::Params;
use super::record::{detrended_swing, SummaryRecord};
use crate::Variants;

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Variants,
)]
#[serde(rename_all = "snake_case")]
/// What a run settled into (module docs: the predicates and their priority).
pub enum Regime {
    /// Settled within the speed band.
    Steady,
    /// Still swinging by more than `oscillation_p2p` once its trend is removed.
    Oscillatory,
    /// The rotor has (nearly) stopped.
    Stall,
    /// The thermal side has failed: chambers dark, or walls at t_min.
    ThermalCollapse,
    /// Settled above the speed band.
    Overspeed,
    /// Settled below the speed band.
    Underspeed,
    /// Still converging at the horizon.
    Transient,
    /// The run went non-finite.
    Invalid,
}

impl Regime {
    /// Every regime, in the order maps and reports list them (a test holds it to
    /// `Self::VARIANTS`: every variant, once).
    pub const ALL: [Regime; Self::VARIANTS.len()] = [
        Regime::Steady,
        Regime::Transient,
        Regime::Oscillatory,
        Regime::Stall,
        Regime::ThermalCollapse,
        Regime::Overspeed,
        Regime::Underspeed,
        Regime::Invalid,
    ];

    /// The regime named `name` (as [`Regime::name`] writes it).
    pub fn from_name(name: &str) -> Option<Regime> {
        Regime::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The regime's name in records, scenarios and plots ("thermal_collapse").
    pub fn name(self) -> &'static str {
        match self {
            Regime::Steady => "steady",
            Regime::Oscillatory => "oscillatory",
            Regime::Stall => "stall",
            Regime::ThermalCollapse => "thermal_collapse",
            Regime::Overspeed => "overspeed",
            Regime::Underspeed => "underspeed",
            Regime::Transient => "transient",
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
    /// A final-quarter trend of ω steeper than this is still converging, rad/s². Default 0.1:
    /// over the paper's 2 s final quarter that is a drift of 0.2 rad/s, half the paper's
    /// 0.4 rad/s band, and over a 30 s run's 7.5 s quarter it is 0.75 rad/s.
    pub transient_slope: f64,
    /// ... and that trend must account for at least this share of the final quarter's
    /// peak-to-peak ω, –. Default 0.5.
    pub transient_trend_share: f64,
    /// A run has **settled** ([`settled`]) only when, beside its speed passing the transient
    /// test, its walls drift by at most this over the final window, K/s: (the end state's mean
    /// wall − the final quarter's mean wall)/(T/8), the slope of a linear drift over the
    /// quarter. Default 0.1: the baseline's walls approach their settled temperature with a
    /// time constant near 10 s, so at this rate about 1 K of warming remains. The speed can
    /// pass the transient test while the walls still warm (and move the regime later); this
    /// test does not change the regime, it says whether the run can be trusted to keep it.
    pub wall_drift_max: f64,
}

impl Default for RegimeThresholds {
    fn default() -> Self {
        RegimeThresholds {
            speed_band: 1.0,
            oscillation_p2p: 2.0,
            stall_speed_fraction: 0.1,
            collapse_dark_fraction: 0.5,
            collapse_wall_margin: 0.0,
            transient_slope: 0.1,
            transient_trend_share: 0.5,
            wall_drift_max: 0.1,
        }
    }
}

/// The predicates of one run, each from its own threshold (rules in the module docs). They can
/// hold together: a run may be both stalled and collapsed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Predicates {
    /// The run went non-finite.
    pub non_finite: bool,
    /// Chambers mostly dark, or walls at or below t_min + margin, over the final quarter.
    pub collapsed: bool,
    /// The final quarter's largest ω is below `stall_speed_fraction · ω_target`.
    pub stalled: bool,
    /// ω still trends over the final quarter, and the trend explains its range.
    pub transient: bool,
    /// ω swings by more than `oscillation_p2p` once its trend is removed.
    pub oscillating: bool,
    /// Mean ω above ω_target + `speed_band`.
    pub above_band: bool,
    /// Mean ω below ω_target − `speed_band`.
    pub below_band: bool,
}

impl Predicates {
    /// (column name, value) of every predicate, in priority order.
    pub fn columns(&self) -> [(&'static str, bool); 7] {
        // Destructured whole: a predicate added to the struct and not here does not compile
        // (else it would be left out of every records file without a word).
        let Predicates {
            non_finite,
            collapsed,
            stalled,
            transient,
            oscillating,
            above_band,
            below_band,
        } = *self;
        [
            ("non_finite", non_finite),
            ("collapsed", collapsed),
            ("stalled", stalled),
            ("transient", transient),
            ("oscillating", oscillating),
            ("above_band", above_band),
            ("below_band", below_band),
        ]
    }

    /// The regime: the first predicate that holds, in the documented priority.
    pub fn regime(&self) -> Regime {
        if self.non_finite {
            Regime::Invalid
        } else if self.collapsed {
            Regime::ThermalCollapse
        } else if self.stalled {
            Regime::Stall
        } else if self.transient {
            Regime::Transient
        } else if self.oscillating {
            Regime::Oscillatory
        } else if self.above_band {
            Regime::Overspeed
        } else if self.below_band {
            Regime::Underspeed
        } else {
            Regime::Steady
        }
    }
}

/// Evaluates every predicate of one run from its record.
pub fn predicates(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> Predicates {
    if !r.is_ok() {
        return Predicates {
            non_finite: true,
            ..Default::default()
        };
    }
    let quarter = p.t_end / 4.0;
    let drift = r.omega_slope.abs() * quarter;
    Predicates {
        non_finite: false,
        collapsed: r.dark_fraction > th.collapse_dark_fraction
            || r.t_wall_mean <= p.t_min + th.collapse_wall_margin,
        stalled: r.omega_max < th.stall_speed_fraction * p.omega_target,
        transient: r.omega_slope.abs() > th.transient_slope
            && drift >= th.transient_trend_share * (r.omega_max - r.omega_min),
        oscillating: detrended_swing(r, p.t_end) > th.oscillation_p2p,
        above_band: r.omega_mean > p.omega_target + th.speed_band,
        below_band: r.omega_mean < p.omega_target - th.speed_band,
    }
}

/// The walls' drift over the final window of a run of horizon `t_end`, K/s: (mean end-state
/// wall − mean final-quarter wall)/(T/8), exact for a linear drift over the quarter.
pub fn wall_drift(r: &SummaryRecord, t_end: f64) -> f64 {
    (r.t_wall_final_mean - r.t_wall_mean) / (t_end / 8.0)
}

/// The settled test: the run ran to its end, its speed is not transient, and its walls drift
/// by at most `wall_drift_max` (see [`RegimeThresholds::wall_drift_max`]). A run that has not
/// settled is run longer where the answer depends on it (`explore::horizon`).
pub fn settled(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> bool {
    let pr = predicates(r, p, th);
    !pr.non_finite && !pr.transient && wall_drift(r, p.t_end).abs() <= th.wall_drift_max
}

/// Names the regime of one run from its record (rules in the module docs).
pub fn classify(r: &SummaryRecord, p: &Params, th: &RegimeThresholds) -> Regime {
    predicates(r, p, th).regime()
}

/// Parses regime names (`feasible`, `--feasible`): every name must be a regime, at least one.
pub fn parse_regimes<S: AsRef<str>>(names: &[S]) -> Result<Vec<Regime>, String> {
    if names.is_empty() {
        return Err("give at least one regime".into());
    }
    let mut out = Vec::new();
    for n in names {
        let n = n.as_ref().trim();
        let r = Regime::from_name(n).ok_or_else(|| {
            format!(
                "`{n}` is not a regime (one of {})",
                Regime::ALL.map(|r| r.name()).join(", ")
            )
        })?;
        if !out.contains(&r) {
            out.push(r);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::RunTotals;
    use crate::Precision;

    #[test]
    fn all_lists_every_regime_once() {
        // ALL is ordered for the reports; VARIANTS is the enum's own list.
        let mut all = Regime::ALL.to_vec();
        all.sort();
        let mut variants = Regime::VARIANTS.to_vec();
        variants.sort();
        assert_eq!(all, variants);
    }

    #[test]
    fn a_regime_prints_as_its_name_and_parses_back() {
        for r in Regime::ALL {
            assert_eq!(r.to_string(), r.name());
            assert_eq!(Regime::from_name(r.name()), Some(r));
        }
        assert_eq!(Regime::ThermalCollapse.to_string(), "thermal_collapse");
        assert_eq!(Regime::from_name("wobbly"), None);
    }

    #[test]
    fn each_column_is_its_own_predicate_in_priority_order() {
        let names: Vec<&str> = Predicates::default().columns().map(|c| c.0).to_vec();
        assert_eq!(
            names,
            [
                "non_finite",
                "collapsed",
                "stalled",
                "transient",
                "oscillating",
                "above_band",
                "below_band"
            ]
        );
        let setters: [fn(&mut Predicates); 7] = [
            |p| p.non_finite = true,
            |p| p.collapsed = true,
            |p| p.stalled = true,
            |p| p.transient = true,
            |p| p.oscillating = true,
            |p| p.above_band = true,
            |p| p.below_band = true,
        ];
        for (k, set) in setters.iter().enumerate() {
            let mut p = Predicates::default();
            set(&mut p);
            let on: Vec<bool> = p.columns().map(|c| c.1).to_vec();
            let want: Vec<bool> = (0..7).map(|j| j == k).collect();
            assert_eq!(on, want, "{}", names[k]);
        }
    }

    /// The shipped baseline and an empty record of it, for predicates on constructed values.
    fn baseline_record() -> (Params, SummaryRecord) {
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let r = SummaryRecord::from_totals(&p, Precision::F64, &RunTotals::default());
        (p, r)
    }

    #[test]
    fn the_trend_is_the_slope_over_the_final_quarter() {
        let (p, mut r) = baseline_record();
        let th = RegimeThresholds::default();
        (r.omega_mean, r.omega_min, r.omega_max) = (25.0, 24.8, 25.3);
        r.t_wall_mean = p.t_min + 100.0;
        // t_end = 8 s: the final quarter is 2 s, so 0.2 rad/s² is a 0.4 rad/s trend, beyond
        // half of the 0.5 rad/s range: still moving.
        r.omega_slope = 0.2;
        assert!(predicates(&r, &p, &th).transient);
        // Exactly the 0.1 rad/s² threshold is not beyond it, even with a trend (0.2 rad/s)
        // beyond half of a 0.3 rad/s range.
        (r.omega_slope, r.omega_min, r.omega_max) = (th.transient_slope, 24.9, 25.2);
        assert!(!predicates(&r, &p, &th).transient);
        r.omega_slope = th.transient_slope + 1e-9;
        assert!(predicates(&r, &p, &th).transient);
        // A stall: the peak of the final quarter under a tenth of ω_target, and only under it.
        r.omega_max = 0.09 * p.omega_target;
        assert!(predicates(&r, &p, &th).stalled);
        r.omega_max = th.stall_speed_fraction * p.omega_target;
        assert!(!predicates(&r, &p, &th).stalled);
        (r.omega_min, r.omega_max) = (24.8, 25.3);
        // A steep slope on a wide swing: the trend (0.3 × 2) is under half of 2 rad/s.
        (r.omega_slope, r.omega_min, r.omega_max) = (0.3, 24.0, 26.0);
        assert!(!predicates(&r, &p, &th).transient);
    }

    #[test]
    fn the_band_and_the_swing_hold_only_beyond_their_thresholds() {
        let (p, mut r) = baseline_record();
        let th = RegimeThresholds::default();
        r.t_wall_mean = p.t_min + 100.0;
        (r.omega_slope, r.omega_min) = (0.0, 24.0);
        r.omega_max = r.omega_min + th.oscillation_p2p;
        for mean in [
            p.omega_target + th.speed_band,
            p.omega_target - th.speed_band,
        ] {
            r.omega_mean = mean;
            let q = predicates(&r, &p, &th);
            assert!(!q.above_band && !q.below_band && !q.oscillating, "{q:?}");
        }
        r.omega_max += 1e-6;
        r.omega_mean = p.omega_target + th.speed_band + 1e-9;
        let q = predicates(&r, &p, &th);
        assert!(q.above_band && q.oscillating, "{q:?}");
        r.omega_mean = p.omega_target - th.speed_band - 1e-9;
        assert!(predicates(&r, &p, &th).below_band);
    }

    #[test]
    fn collapse_holds_beyond_the_dark_share_or_within_the_wall_margin() {
        let (p, mut r) = baseline_record();
        // A wall margin of 5 °C (the default is 0), so that "within it" means something.
        let th = RegimeThresholds {
            collapse_wall_margin: 5.0,
            ..RegimeThresholds::default()
        };
        r.t_wall_mean = p.t_min + 2.0 * th.collapse_wall_margin + 1.0;
        // Exactly the threshold share is not "more than" it.
        r.dark_fraction = th.collapse_dark_fraction;
        assert!(!predicates(&r, &p, &th).collapsed);
        r.dark_fraction = th.collapse_dark_fraction + 1e-9;
        assert!(predicates(&r, &p, &th).collapsed);
        // Walls within the margin above t_min collapse, dark or not.
        r.dark_fraction = 0.0;
        r.t_wall_mean = p.t_min + 0.5 * th.collapse_wall_margin;
        assert!(predicates(&r, &p, &th).collapsed);
        r.t_wall_mean = p.t_min + 1.5 * th.collapse_wall_margin;
        assert!(!predicates(&r, &p, &th).collapsed);
    }
}
