//! The paper's claims as one table: each claim's id, section, statement, target and measure,
//! written once. A target is one or more parts, each a measured value and what it must be; the
//! measure reads those values from the experiments' records ([`ClaimRecords`]).
//!
//! - `fre reproduce` measures each claim on the report's grids and calls it met when every part
//!   scores 0 ([`ClaimSpec::met`]); REPORT.md's rows take their statement and tolerance from
//!   here.
//! - The calibration loss measures the claims not marked `not_in_loss` on the calibration's
//!   grids and scores each by its distance from the target in tolerances
//!   ([`ClaimSpec::score`]); the table of targets and scores in REPORT.md is generated from
//!   this one ([`markdown_table`]).
//!
//! Both take the measure, the verdict and the score from the same row, so the two cannot
//! disagree on what a claim asks for or how it is read; they differ only in the grids they run
//! and in how a boundary off the grid is read (`claim_records::OffGrid`).

use std::fmt::Write;

pub use crate::claim_records::truth;
use crate::claim_records::{ClaimRecords, Run};
use fre_model::{Regime, SummaryRecord};

/// Slack for values compared exactly (grid values, counts) against rounding.
const EPS: f64 = 1e-9;

/// What one measured value must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// |x − value| ≤ tol; score (|x − value| − tol)⁺ / tol.
    Near { value: f64, tol: f64 },
    /// x ≤ limit; score (x − limit)⁺ / scale.
    AtMost { limit: f64, scale: f64 },
    /// x ≥ limit; score (limit − x)⁺ / scale.
    AtLeast { limit: f64, scale: f64 },
    /// lo ≤ x ≤ hi; score (distance from [lo, hi]) / scale.
    Between { lo: f64, hi: f64, scale: f64 },
    /// x = 0 for a non-negative x, exactly; score x / scale.
    Zero { scale: f64 },
    /// x = 1 (a property that holds, measured as 1 or 0); score 1 when it does not.
    Holds,
}

/// `(x − limit)⁺ / scale` with [`EPS`] slack; NaN (a failed run's measure) stays NaN.
fn above(x: f64, limit: f64, scale: f64) -> f64 {
    let miss = x - limit;
    // `f64::max` would turn a NaN into 0, a met claim.
    if miss.is_nan() {
        f64::NAN
    } else if miss <= EPS {
        0.0
    } else {
        miss / scale
    }
}

impl Target {
    /// 0 when `x` meets the target, else the miss in units of the target's scale; NaN when
    /// `x` is NaN.
    pub fn score(&self, x: f64) -> f64 {
        match *self {
            Target::Near { value, tol } => above((x - value).abs(), tol, tol),
            Target::AtMost { limit, scale } => above(x, limit, scale),
            Target::AtLeast { limit, scale } => above(limit, x, scale),
            Target::Between { lo, hi, scale } => {
                if x.is_nan() {
                    f64::NAN
                } else {
                    above((lo - x).max(x - hi).max(0.0), 0.0, scale)
                }
            }
            Target::Zero { scale } => x / scale,
            Target::Holds => {
                if x.is_nan() {
                    f64::NAN
                } else {
                    f64::from(u8::from(x != 1.0))
                }
            }
        }
    }

    /// The values that meet the target, [lo, hi] (a bound may be infinite).
    pub fn accepted(&self) -> (f64, f64) {
        match *self {
            Target::Near { value, tol } => (value - tol, value + tol),
            Target::AtMost { limit, .. } => (f64::NEG_INFINITY, limit),
            Target::AtLeast { limit, .. } => (limit, f64::INFINITY),
            Target::Between { lo, hi, .. } => (lo, hi),
            Target::Zero { .. } => (0.0, 0.0),
            Target::Holds => (1.0, 1.0),
        }
    }

    /// The target in words, after the measured value's name.
    fn describe(&self, unit: &str) -> String {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        match *self {
            Target::Near { value, tol } => format!("= {value} ± {tol}{unit}"),
            Target::AtMost { limit, .. } => format!("≤ {limit}{unit}"),
            Target::AtLeast { limit, .. } => format!("≥ {limit}{unit}"),
            Target::Between { lo, hi, .. } => format!("in [{lo}, {hi}]{unit}"),
            Target::Zero { .. } => "= 0".into(),
            Target::Holds => String::new(),
        }
    }

    /// The score as a formula of the measured value x.
    fn formula(&self) -> String {
        match *self {
            Target::Near { value, tol } => format!("(\\|x − {value}\\| − {tol})⁺ / {tol}"),
            Target::AtMost { limit, scale } => format!("(x − {limit})⁺ / {scale}"),
            Target::AtLeast { limit, scale } => format!("({limit} − x)⁺ / {scale}"),
            Target::Between { lo, hi, scale } => {
                format!("distance of x from [{lo}, {hi}] / {scale}")
            }
            Target::Zero { scale } => format!("x / {scale}"),
            Target::Holds => "1 unless it holds".into(),
        }
    }
}

/// One measured part of a claim.
#[derive(Clone, Copy, Debug)]
pub struct Part {
    /// What is measured.
    pub what: &'static str,
    pub unit: &'static str,
    pub target: Target,
}

/// How a claim is measured.
#[derive(Clone, Copy, Debug)]
pub enum Measure {
    /// From the design's own run alone (10.1's group, 6.4's recommended gains): a jittered or
    /// single run can be judged without the scans.
    Run(fn(&Run) -> Vec<f64>),
    /// From the experiments' scans and runs.
    Records(fn(&ClaimRecords) -> Vec<f64>),
}

/// A claim of the paper, by name: one per row of [`CLAIMS`], in the table's order (a test holds
/// the two in step), so that a claim named in code is checked by the compiler, never looked up
/// by a string that could be misspelt.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ClaimId {
    SpeedBand,
    FEmStart,
    FEmMiddle,
    Walls,
    Core,
    Collapse,
    SourceMid,
    SourceHigh,
    Stall,
    EtaRising,
    EtaPeak,
    FEmRise,
    Knee,
    Recommended,
    CappedSlope,
    UncappedSame,
    KpOscillation,
    KdSluggish,
    KdSmallOscillation,
    KwDroop,
}

impl ClaimId {
    /// The claim's short name: REPORT.md, the calibration file's priorities and the scores'
    /// columns use it.
    pub fn name(self) -> &'static str {
        match self {
            ClaimId::SpeedBand => "speed_band",
            ClaimId::FEmStart => "f_em_start",
            ClaimId::FEmMiddle => "f_em_middle",
            ClaimId::Walls => "walls",
            ClaimId::Core => "core",
            ClaimId::Collapse => "collapse",
            ClaimId::SourceMid => "source_mid",
            ClaimId::SourceHigh => "source_high",
            ClaimId::Stall => "stall",
            ClaimId::EtaRising => "eta_rising",
            ClaimId::EtaPeak => "eta_peak",
            ClaimId::FEmRise => "f_em_rise",
            ClaimId::Knee => "knee",
            ClaimId::Recommended => "recommended",
            ClaimId::CappedSlope => "capped_slope",
            ClaimId::UncappedSame => "uncapped_same",
            ClaimId::KpOscillation => "kp_oscillation",
            ClaimId::KdSluggish => "kd_sluggish",
            ClaimId::KdSmallOscillation => "kd_small_oscillation",
            ClaimId::KwDroop => "kw_droop",
        }
    }

    /// The claim named `name`, if the table has one (a name read from a file).
    pub fn from_name(name: &str) -> Option<ClaimId> {
        CLAIMS.iter().map(|c| c.id).find(|c| c.name() == name)
    }
}

impl std::fmt::Display for ClaimId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One claim of the paper.
#[derive(Clone, Copy, Debug)]
pub struct ClaimSpec {
    /// Which claim: its name is [`ClaimId::name`].
    pub id: ClaimId,
    /// Paper section, e.g. "10.1".
    pub section: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// Every part must meet its target.
    pub parts: &'static [Part],
    /// How each part's value is read from the experiments' records: `fre reproduce`'s verdict
    /// and the calibration's score both call it ([`ClaimSpec::measured`]).
    pub measure: Measure,
    /// `None`: part of the calibration loss. `Some(why)`: measured by `fre reproduce` only.
    pub not_in_loss: Option<&'static str>,
}

impl ClaimSpec {
    /// Σ of the parts' scores for measured values `x` (one per part).
    pub fn score(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.parts.len(), "{}: one value per part", self.id);
        self.parts
            .iter()
            .zip(x)
            .map(|(p, &x)| p.target.score(x))
            .sum()
    }

    /// Whether every part meets its target.
    pub fn met(&self, x: &[f64]) -> bool {
        self.score(x) == 0.0
    }

    /// The claim's measured parts on `records`, one value per part.
    pub fn measured(&self, records: &ClaimRecords) -> Vec<f64> {
        let x = match self.measure {
            Measure::Run(f) => f(&records.baseline),
            Measure::Records(f) => f(records),
        };
        assert_eq!(x.len(), self.parts.len(), "{}: one value per part", self.id);
        x
    }

    /// Whether the claim holds on `records`: the verdict of `fre reproduce`.
    pub fn met_on(&self, records: &ClaimRecords) -> bool {
        self.met(&self.measured(records))
    }

    /// The claim's measured parts on one run alone; `None` for a claim that needs the scans.
    pub fn measured_on_run(&self, run: &Run) -> Option<Vec<f64>> {
        match self.measure {
            Measure::Run(f) => Some(f(run)),
            Measure::Records(_) => None,
        }
    }

    /// The tolerance as REPORT.md prints it: every part and its target.
    pub fn tolerance(&self) -> String {
        self.parts
            .iter()
            .map(|p| {
                let target = p.target.describe(p.unit);
                if target.is_empty() {
                    p.what.to_string()
                } else {
                    format!("{} {target}", p.what)
                }
            })
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The calibration score as a formula, part by part.
    pub fn formula(&self) -> String {
        self.parts
            .iter()
            .map(|p| p.target.formula())
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

const fn part(what: &'static str, unit: &'static str, target: Target) -> Part {
    Part { what, unit, target }
}

const fn holds(what: &'static str) -> Part {
    part(what, "", Target::Holds)
}

/// A share of points, from (met, points).
fn share((met, points): (usize, usize)) -> f64 {
    met as f64 / points as f64
}

/// Why the controller claims are not part of the loss.
const CONTROLLER_ONLY: &str =
    "a qualitative controller claim on a sweep of its own; the calibrated values do not target it";

/// Every claim, in REPORT.md's order.
pub const CLAIMS: &[ClaimSpec] = &[
    ClaimSpec {
        id: ClaimId::SpeedBand,
        section: "10.1",
        statement: "after t = 5 s the speed stays within 0.4 rad/s of ω_target",
        parts: &[part(
            "max |ω − ω_target| over [5T/8, T]",
            "rad/s",
            Target::AtMost {
                limit: 0.4,
                scale: 0.4,
            },
        )],
        measure: Measure::Run(|b| vec![b.record.late_speed_dev_max]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::FEmStart,
        section: "10.1",
        statement: "f_EM ≈ 0.55 over 0–2 s",
        parts: &[part(
            "f_EM[0, T/4)",
            "",
            Target::Near {
                value: 0.55,
                tol: 0.05,
            },
        )],
        measure: Measure::Run(|b| vec![b.record.f_em_window(0)]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::FEmMiddle,
        section: "10.1",
        statement: "f_EM ≈ 0.28 over 2–5 s",
        parts: &[part(
            "f_EM[T/4, 5T/8)",
            "",
            Target::Near {
                value: 0.28,
                tol: 0.05,
            },
        )],
        measure: Measure::Run(|b| vec![b.record.f_em_window(1)]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Walls,
        section: "10.1",
        statement: "walls settle near 420 °C",
        parts: &[part(
            "final-quarter mean wall temperature",
            "°C",
            Target::Near {
                value: 420.0,
                tol: 15.0,
            },
        )],
        measure: Measure::Run(|b| vec![b.record.t_wall_mean]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Core,
        section: "10.1",
        statement: "core settles near 480 °C",
        parts: &[part(
            "final core temperature",
            "°C",
            Target::Near {
                value: 480.0,
                tol: 10.0,
            },
        )],
        measure: Measure::Run(|b| vec![b.record.t_core_final]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Collapse,
        section: "10.2",
        statement: "thermal collapse below ≈ 350 °C",
        parts: &[part(
            "lowest source that does not collapse, above one that does",
            "°C",
            Target::Near {
                value: 350.0,
                tol: 25.0,
            },
        )],
        measure: Measure::Records(|e| vec![e.lowest_alive_source()]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::SourceMid,
        section: "10.2",
        statement: "350–450 °C: steady, with f_EM > 0.40",
        parts: &[part(
            "share of the 350–450 °C points steady with f_EM > 0.40",
            "",
            Target::AtLeast {
                limit: 0.8,
                scale: 0.2,
            },
        )],
        measure: Measure::Records(|e| vec![share(e.source_share(350.0, 450.0, |r, g| g == Regime::Steady && r.f_em() > 0.40))]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::SourceHigh,
        section: "10.2",
        statement: "above 450 °C: steady, with f_EM < 0.35",
        parts: &[part(
            "share of the points from 450 °C up steady with f_EM < 0.35",
            "",
            Target::AtLeast {
                limit: 0.8,
                scale: 0.2,
            },
        )],
        measure: Measure::Records(|e| vec![share(e.source_share(450.0, 701.0, |r, g| g == Regime::Steady && r.f_em() < 0.35))]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Stall,
        section: "10.3",
        statement: "stall boundary at ≈ 7.5 N m",
        parts: &[part(
            "stall boundary",
            "N m",
            Target::Near {
                value: 7.5,
                tol: 0.5,
            },
        )],
        measure: Measure::Records(|e| vec![e.stall_boundary()]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::EtaRising,
        section: "10.3",
        statement: "below 3 N m, efficiency rises with load",
        parts: &[part(
            "summed decreases of η_settled between neighbouring loads over 0.5–3 N m",
            "",
            Target::Zero { scale: 0.01 },
        )],
        measure: Measure::Records(|e| vec![e.eta_decrease_below_3()]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::EtaPeak,
        section: "10.3",
        statement: "3–6 N m: efficiency peaks, f_EM stable",
        parts: &[
            part(
                "load of the η_settled peak among the loads that do not stall",
                "N m",
                Target::Between {
                    lo: 3.0,
                    hi: 6.0,
                    scale: 0.5,
                },
            ),
            part(
                "f_EM range over 3–6 N m",
                "",
                Target::AtMost {
                    limit: 0.05,
                    scale: 0.05,
                },
            ),
        ],
        measure: Measure::Records(|e| {
            let (lo, hi) = e.load.range(&e.load.within(3.0, 6.0), SummaryRecord::f_em);
            vec![e.eta_peak().map_or(0.0, |i| e.load.at[i]), hi - lo]
        }),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::FEmRise,
        section: "10.3",
        statement: "above 6 N m, f_EM rises sharply",
        parts: &[part(
            "f_EM rise from 6 N m to the last load that does not stall",
            "",
            Target::AtLeast {
                limit: 0.10,
                scale: 0.05,
            },
        )],
        measure: Measure::Records(|e| {
            let f_em = |i: usize| e.load.records[i].f_em();
            vec![f_em(e.last_running_load()) - f_em(e.load_6())]
        }),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Knee,
        section: "10.4",
        statement: "the gain grid's Pareto knee is near Kp = 0.8, Kd = 0.15",
        parts: &[
            part(
                "Kp of the knee of the steady pairs' front",
                "",
                Target::Near {
                    value: 0.8,
                    tol: 0.2,
                },
            ),
            part(
                "its Kd",
                "",
                Target::Near {
                    value: 0.15,
                    tol: 0.05,
                },
            ),
        ],
        measure: Measure::Records(|e| match e.gain_front().2 {
            Some(k) => vec![e.gains.at[k.index].0, e.gains.at[k.index].1],
            None => vec![f64::NAN; 2],
        }),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::Recommended,
        section: "6.4",
        statement: "Kp = 0.8, Kd = 0.2, Kw = 0.5 give a steady run with f_EM < 0.35",
        parts: &[
            holds("the baseline run is steady"),
            part(
                "its f_EM",
                "",
                Target::AtMost {
                    limit: 0.35,
                    scale: 0.05,
                },
            ),
        ],
        measure: Measure::Run(|b| vec![truth(b.regime() == Regime::Steady), b.record.f_em()]),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::CappedSlope,
        section: "7.2",
        statement: "with a per-coil cap, slope-based distribution reaches a given smoothness with less E_EM than proportional",
        parts: &[
            part(
                "capped slope E_EM / proportional E_EM − 1",
                "",
                Target::AtMost {
                    limit: 0.0,
                    scale: 0.02,
                },
            ),
            part(
                "capped slope ε_ω / proportional ε_ω − 1",
                "",
                Target::AtMost {
                    limit: 0.0,
                    scale: 0.02,
                },
            ),
        ],
        measure: Measure::Records(|e| {
            let [s, p] = e.capped;
            vec![s.e_em / p.e_em - 1.0, s.eps_omega / p.eps_omega - 1.0]
        }),
        not_in_loss: None,
    },
    ClaimSpec {
        id: ClaimId::UncappedSame,
        section: "7.2 / MODEL.md",
        statement: "without a cap the two distributions give the same rotor motion",
        parts: &[holds("final ω, E_EM and ε_ω identical")],
        measure: Measure::Records(|e| e.uncapped_same()),
        not_in_loss: Some("it holds for every parameter set by the contract (MODEL.md)"),
    },
    ClaimSpec {
        id: ClaimId::KpOscillation,
        section: "6.4",
        statement: "Kp too large causes oscillation",
        parts: &[
            holds("an oscillatory run at some Kp above the recommended"),
            holds("the detrended swing at the largest Kp exceeds the recommended Kp's"),
        ],
        measure: Measure::Records(|e| e.kp_oscillation()),
        not_in_loss: Some(CONTROLLER_ONLY),
    },
    ClaimSpec {
        id: ClaimId::KdSluggish,
        section: "6.4",
        statement: "Kd too large makes the response sluggish",
        parts: &[holds(
            "rise time at Kd = 1.6 at least 10 % longer than at the recommended Kd",
        )],
        measure: Measure::Records(|e| e.kd_sluggish()),
        not_in_loss: Some(CONTROLLER_ONLY),
    },
    ClaimSpec {
        id: ClaimId::KdSmallOscillation,
        section: "9.2",
        statement: "Kd small relative to Kp gives sustained oscillation",
        parts: &[
            holds("oscillatory runs exist"),
            holds("all at smaller Kd/Kp than every run that does not oscillate"),
        ],
        measure: Measure::Records(|e| e.kd_small_oscillation()),
        not_in_loss: Some(CONTROLLER_ONLY),
    },
    ClaimSpec {
        id: ClaimId::KwDroop,
        section: "Prop. 6.2",
        statement: "ω* approaches ω_target as Kω grows",
        parts: &[
            holds("settled offset non-increasing in Kω (0.01 rad/s slack)"),
            holds("at most half the smallest Kω's offset at the largest"),
        ],
        measure: Measure::Records(|e| e.kw_droop()),
        not_in_loss: Some(CONTROLLER_ONLY),
    },
];

/// The claim `id`'s row of the table: row `id as usize` (the table is in the enum's order).
pub fn claim(id: ClaimId) -> &'static ClaimSpec {
    &CLAIMS[id as usize]
}

/// The claims of the calibration loss, in the loss's order.
pub fn loss_claims() -> impl Iterator<Item = &'static ClaimSpec> {
    CLAIMS.iter().filter(|c| c.not_in_loss.is_none())
}

/// The table as markdown: each claim, its target, and its calibration score (REPORT.md).
pub fn markdown_table() -> String {
    let mut out = String::from("| id | § | target | calibration score |\n|---|---|---|---|\n");
    for c in CLAIMS {
        let score = match c.not_in_loss {
            None => c.formula(),
            Some(why) => format!("not in the loss: {why}"),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            c.id,
            c.section,
            c.tolerance().replace('|', "\\|"),
            score
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_claim_has_its_row_in_order_and_every_row_a_part() {
        // Row i is claim i, and the last claim is the last row: every claim has exactly one
        // row, which `claim` finds by position.
        for (i, c) in CLAIMS.iter().enumerate() {
            assert_eq!(c.id as usize, i, "{} is row {i}", c.id);
            assert_eq!(ClaimId::from_name(c.id.name()), Some(c.id));
        }
        assert_eq!(CLAIMS.len(), ClaimId::KwDroop as usize + 1);
        let names: std::collections::BTreeSet<&str> = CLAIMS.iter().map(|c| c.id.name()).collect();
        assert_eq!(names.len(), CLAIMS.len());
        assert_eq!(ClaimId::from_name("speed band"), None);
        assert!(CLAIMS.iter().all(|c| !c.parts.is_empty()));
        assert_eq!(loss_claims().count(), 15);
    }

    #[test]
    fn each_target_scores_zero_inside_and_its_miss_in_scales_outside() {
        let near = Target::Near {
            value: 420.0,
            tol: 15.0,
        };
        assert_eq!(near.score(435.0), 0.0);
        assert_eq!(near.score(405.0), 0.0);
        assert_eq!(near.score(450.0), 1.0);
        let at_most = Target::AtMost {
            limit: 0.4,
            scale: 0.4,
        };
        assert_eq!(at_most.score(0.4), 0.0);
        assert!((at_most.score(1.2) - 2.0).abs() < 1e-12);
        let at_least = Target::AtLeast {
            limit: 0.8,
            scale: 0.2,
        };
        assert_eq!(at_least.score(0.8), 0.0);
        assert!((at_least.score(0.4) - 2.0).abs() < 1e-12);
        let between = Target::Between {
            lo: 3.0,
            hi: 6.0,
            scale: 0.5,
        };
        assert_eq!((between.score(3.0), between.score(6.0)), (0.0, 0.0));
        assert_eq!((between.score(2.0), between.score(7.0)), (2.0, 2.0));
        // Zero has no slack: the smallest decrease is a miss.
        let zero = Target::Zero { scale: 0.01 };
        assert_eq!(zero.score(0.0), 0.0);
        assert!(zero.score(1e-12) > 0.0);
        assert!((zero.score(0.02) - 2.0).abs() < 1e-12);
        assert_eq!(
            (Target::Holds.score(1.0), Target::Holds.score(0.0)),
            (0.0, 1.0)
        );
        // A failed run's NaN is never met.
        for t in [near, at_most, at_least, between, zero, Target::Holds] {
            assert!(t.score(f64::NAN).is_nan(), "{t:?}");
        }
    }

    #[test]
    fn a_claim_is_met_when_every_part_is() {
        let knee = claim(ClaimId::Knee);
        assert!(knee.met(&[1.0, 0.2]));
        assert!(!knee.met(&[1.0, 0.25]));
        assert!(!knee.met(&[f64::NAN, f64::NAN]));
        assert!((knee.score(&[1.2, 0.15]) - 1.0).abs() < 1e-12);
        assert_eq!(
            knee.tolerance(),
            "Kp of the knee of the steady pairs' front = 0.8 ± 0.2; its Kd = 0.15 ± 0.05"
        );
        let recommended = claim(ClaimId::Recommended);
        assert!(recommended.met(&[truth(true), 0.3]));
        assert_eq!(recommended.score(&[truth(false), 0.3]), 1.0);
    }

    #[test]
    fn the_markdown_table_has_a_row_per_claim() {
        let table = markdown_table();
        assert_eq!(table.lines().count(), 2 + CLAIMS.len());
        assert!(table.contains("| walls | 10.1 | final-quarter mean wall temperature = 420 ± 15 °C | (\\|x − 420\\| − 15)⁺ / 15 |"));
    }
}
