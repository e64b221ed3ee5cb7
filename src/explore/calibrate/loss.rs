//! The calibration loss: each claim of the paper measured on a candidate's records
//! ([`ClaimMeasures`]), turned into a score that is zero when the claim holds within the
//! tolerance `fre reproduce` uses and grows with the miss, in units of that tolerance
//! ([`ClaimMeasures::scores`]). The loss is the sum of the scores, each capped at [`SCORE_CAP`] so that one
//! claim the model cannot reach does not drown the others.
//!
//! Each claim's target and score formula live in the claims table (`explore::claims`, printed
//! in REPORT.md's "Claims and targets"); here is how each is measured on the calibration's
//! grids ([`ClaimMeasures::parts`]).
//!
//! The claims the table marks `not_in_loss` (the contract's "without a cap the two
//! distributions give the same motion", which holds for every parameter set, and the
//! qualitative controller claims) are checked by `fre reproduce` only.
//!
//! The efficiency claims use η_settled (final quarter, net of the flywheel's energy change),
//! not eq. (37), which passes 1 near stall where the slowing rotor feeds the load.

use serde::Serialize;

use super::experiments::{gain_grid, CandidateRuns, LOADS, SOURCE_TEMPERATURES};
use crate::analysis::pareto::{knee, pareto_front, FrontPoint};
use crate::explore::claims::{loss_claims, truth, ClaimSpec};
use crate::model::analytic::collapse_source_temperature;
use crate::model::{classify, predicates, Regime, RegimeThresholds, SummaryRecord};

/// The claims of the loss, in its order: the claims table's rows without `not_in_loss`.
pub static LOSS_CLAIMS: std::sync::LazyLock<Vec<&'static ClaimSpec>> =
    std::sync::LazyLock::new(|| loss_claims().collect());

/// A claim missed by more than this many tolerances counts as this many.
pub const SCORE_CAP: f64 = 4.0;

/// Added to the loss for each claim with a non-zero score.
pub const UNMET_PENALTY: f64 = 0.5;

/// Weight between neighbouring priority levels of [`ClaimMeasures::priority_loss`]. A missed
/// claim adds at least UNMET_PENALTY = 0.5 at its level, and the claims of one level add at
/// most 15 × (SCORE_CAP + UNMET_PENALTY) = 67.5, so any weight above 135 orders candidates by
/// the higher level first, exactly; 1000 leaves room.
pub const PRIORITY_BASE: f64 = 1000.0;

/// The priority of a claim the calibration file does not rank.
pub const DEFAULT_PRIORITY: u32 = 2;

/// What one candidate's records say about each claim, in the claims' own units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClaimMeasures {
    /// max |ω − ω_target| over [5T/8, T], rad/s.
    pub speed_deviation: f64,
    pub f_em_start: f64,
    pub f_em_middle: f64,
    /// °C.
    pub t_wall_mean: f64,
    pub t_core_final: f64,
    /// Lowest swept source temperature that does not collapse, °C; below the grid, the
    /// analytic collapse source (MODEL.md, settled walls at t_min) when that is lower.
    pub lowest_alive_source: f64,
    /// Shares of the 350–450 °C and ≥ 450 °C points meeting their claims, 0..1.
    pub source_mid_share: f64,
    pub source_high_share: f64,
    /// Midpoint between the last running load and the first stalled one, N m (9.25 when
    /// nothing stalls up to 9 N m, 0.25 when 0.5 N m already stalls).
    pub stall_boundary: f64,
    /// Sum of the decreases of η_settled between neighbouring loads over 0.5–3 N m.
    pub eta_decrease_below_3: f64,
    /// Load of the η_settled peak among loads that do not stall, N m.
    pub eta_peak_load: f64,
    /// max − min of f_EM over the 3–6 N m loads.
    pub f_em_range_3_6: f64,
    /// f_EM at the last running load minus f_EM at 6 N m.
    pub f_em_rise_above_6: f64,
    /// The knee of the gain grid's feasible (steady) front; NaN when no gain pair is steady.
    pub knee_kp: f64,
    pub knee_kd: f64,
    pub baseline_steady: bool,
    pub baseline_f_em: f64,
    /// E_EM and ε_ω of the capped slope run relative to the capped proportional run, minus 1.
    pub capped_e_em_excess: f64,
    pub capped_eps_excess: f64,
}

/// Measures every claim on one candidate's runs.
pub fn measure(runs: &CandidateRuns, th: &RegimeThresholds) -> ClaimMeasures {
    let b = runs.baseline;
    let p = runs.baseline_params;

    let (src_rec, src_par) = runs.source;
    let src_reg: Vec<Regime> = src_rec
        .iter()
        .zip(src_par)
        .map(|(r, q)| classify(r, q, th))
        .collect();
    let lowest_alive_source = match src_reg.iter().position(|&g| g != Regime::ThermalCollapse) {
        Some(0) => SOURCE_TEMPERATURES[0].min(collapse_source_temperature(&src_par[0])),
        Some(i) => SOURCE_TEMPERATURES[i],
        None => SOURCE_TEMPERATURES[SOURCE_TEMPERATURES.len() - 1] + 25.0,
    };
    let share = |lo: f64, hi: f64, ok: &dyn Fn(&SummaryRecord, Regime) -> bool| {
        let idx: Vec<usize> = (0..SOURCE_TEMPERATURES.len())
            .filter(|&i| SOURCE_TEMPERATURES[i] >= lo && SOURCE_TEMPERATURES[i] < hi)
            .collect();
        idx.iter().filter(|&&i| ok(&src_rec[i], src_reg[i])).count() as f64 / idx.len() as f64
    };
    let source_mid_share = share(350.0, 450.0, &|r, g| g == Regime::Steady && r.f_em() > 0.40);
    let source_high_share = share(450.0, 701.0, &|r, g| g == Regime::Steady && r.f_em() < 0.35);

    let (load_rec, load_par) = runs.load;
    let stalled: Vec<bool> = load_rec
        .iter()
        .zip(load_par)
        .map(|(r, q)| predicates(r, q, th).stalled)
        .collect();
    let stall_boundary = match stalled.iter().position(|&s| s) {
        Some(0) => LOADS[0] / 2.0,
        Some(i) => 0.5 * (LOADS[i - 1] + LOADS[i]),
        None => LOADS[LOADS.len() - 1] + 0.25,
    };
    let eta: Vec<f64> = load_rec.iter().map(|r| r.eta_settled()).collect();
    let fem: Vec<f64> = load_rec.iter().map(|r| r.f_em()).collect();
    let in_range =
        |lo: f64, hi: f64| (0..LOADS.len()).filter(move |&i| LOADS[i] >= lo && LOADS[i] <= hi);
    let below: Vec<usize> = in_range(0.5, 3.0).collect();
    let eta_decrease_below_3 = below
        .windows(2)
        .map(|w| (eta[w[0]] - eta[w[1]]).max(0.0))
        .sum();
    let peak = (0..LOADS.len())
        .filter(|&i| !stalled[i])
        .max_by(|&a, &b| eta[a].total_cmp(&eta[b]));
    let eta_peak_load = peak.map_or(0.0, |i| LOADS[i]);
    let (lo, hi) = in_range(3.0, 6.0).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), i| {
        (l.min(fem[i]), h.max(fem[i]))
    });
    let i6 = LOADS.iter().position(|&t| t >= 6.0).unwrap();
    let last_running = (0..LOADS.len()).rev().find(|&i| !stalled[i]).unwrap_or(i6);
    let f_em_rise_above_6 = fem[last_running] - fem[i6];

    let grid = gain_grid();
    let (gain_rec, gain_par) = runs.gains;
    let steady: Vec<FrontPoint> = FrontPoint::of_records(gain_rec, 0)
        .into_iter()
        .filter(|q| classify(&gain_rec[q.index], &gain_par[q.index], th) == Regime::Steady)
        .collect();
    let front = pareto_front(&steady);
    let (knee_kp, knee_kd) = knee(&front).map_or((f64::NAN, f64::NAN), |k| grid[k.index]);

    let (s, q) = (runs.capped_slope, runs.capped_proportional);
    ClaimMeasures {
        speed_deviation: b.late_speed_dev_max,
        f_em_start: b.f_em_window(0),
        f_em_middle: b.f_em_window(1),
        t_wall_mean: b.t_wall_mean,
        t_core_final: b.t_core_final,
        lowest_alive_source,
        source_mid_share,
        source_high_share,
        stall_boundary,
        eta_decrease_below_3,
        eta_peak_load,
        f_em_range_3_6: hi - lo,
        f_em_rise_above_6,
        knee_kp,
        knee_kd,
        baseline_steady: classify(b, p, th) == Regime::Steady,
        baseline_f_em: b.f_em(),
        capped_e_em_excess: s.e_em / q.e_em - 1.0,
        capped_eps_excess: s.eps_omega / q.eps_omega - 1.0,
    }
}

impl ClaimMeasures {
    /// The measured value of each part of loss claim `c`, in the order of its parts.
    pub fn parts(&self, c: &ClaimSpec) -> Vec<f64> {
        let m = self;
        match c.id {
            "speed_band" => vec![m.speed_deviation],
            "f_em_start" => vec![m.f_em_start],
            "f_em_middle" => vec![m.f_em_middle],
            "walls" => vec![m.t_wall_mean],
            "core" => vec![m.t_core_final],
            "collapse" => vec![m.lowest_alive_source],
            "source_mid" => vec![m.source_mid_share],
            "source_high" => vec![m.source_high_share],
            "stall" => vec![m.stall_boundary],
            "eta_rising" => vec![m.eta_decrease_below_3],
            "eta_peak" => vec![m.eta_peak_load, m.f_em_range_3_6],
            "f_em_rise" => vec![m.f_em_rise_above_6],
            "knee" => vec![m.knee_kp, m.knee_kd],
            "recommended" => vec![truth(m.baseline_steady), m.baseline_f_em],
            "capped_slope" => vec![m.capped_e_em_excess, m.capped_eps_excess],
            other => unreachable!("claim {other} is not measured by the loss"),
        }
    }

    /// The score of every loss claim, in [`LOSS_CLAIMS`] order: 0 when it holds, else the miss
    /// in tolerances. A NaN measure (a failed run) scores [`SCORE_CAP`].
    pub fn scores(&self) -> Vec<f64> {
        LOSS_CLAIMS
            .iter()
            .map(|c| c.score(&self.parts(c)))
            .map(|s| if s.is_nan() { SCORE_CAP } else { s })
            .collect()
    }

    /// Σ min(score, SCORE_CAP) + UNMET_PENALTY per missed claim.
    pub fn loss(&self) -> f64 {
        self.scores().iter().map(|&s| capped(s)).sum()
    }

    /// The loss with each claim weighted by its priority (1 is first):
    /// Σ PRIORITY_BASE^(p_max − p) · (min(score, SCORE_CAP) + UNMET_PENALTY if missed). With
    /// the weights [`PRIORITY_BASE`] apart, a candidate that meets every claim of the first
    /// level beats every candidate that misses one of them, whatever the other levels say.
    pub fn priority_loss(&self, priorities: &[u32]) -> f64 {
        let top = priorities.iter().copied().max().unwrap_or(1);
        self.scores()
            .iter()
            .zip(priorities)
            .map(|(&s, &p)| PRIORITY_BASE.powi((top - p) as i32) * capped(s))
            .sum()
    }

    /// Whether every claim of priority `level` is met.
    pub fn meets_level(&self, priorities: &[u32], level: u32) -> bool {
        self.scores()
            .iter()
            .zip(priorities)
            .all(|(&s, &p)| p != level || s == 0.0)
    }

    /// How many claims are met (score 0).
    pub fn met_count(&self) -> usize {
        self.scores().iter().filter(|&&s| s == 0.0).count()
    }
}

/// One claim's part of the loss: its score capped, plus the penalty when it is missed.
fn capped(s: f64) -> f64 {
    s.min(SCORE_CAP) + if s > 0.0 { UNMET_PENALTY } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loss claims' ids, in the loss's order.
    fn ids() -> Vec<&'static str> {
        loss_claims().map(|c| c.id).collect()
    }

    /// A synthetic candidate that meets every claim at its stated value.
    fn perfect() -> ClaimMeasures {
        ClaimMeasures {
            speed_deviation: 0.2,
            f_em_start: 0.55,
            f_em_middle: 0.28,
            t_wall_mean: 420.0,
            t_core_final: 480.0,
            lowest_alive_source: 350.0,
            source_mid_share: 1.0,
            source_high_share: 1.0,
            stall_boundary: 7.5,
            eta_decrease_below_3: 0.0,
            eta_peak_load: 4.5,
            f_em_range_3_6: 0.01,
            f_em_rise_above_6: 0.2,
            knee_kp: 0.8,
            knee_kd: 0.15,
            baseline_steady: true,
            baseline_f_em: 0.28,
            capped_e_em_excess: -0.05,
            capped_eps_excess: -0.01,
        }
    }

    #[test]
    fn a_candidate_meeting_every_claim_scores_zero() {
        assert_eq!(perfect().scores(), vec![0.0; loss_claims().count()]);
        assert_eq!(perfect().loss(), 0.0);
        // At the edge of every tolerance it still scores zero.
        let edge = ClaimMeasures {
            speed_deviation: 0.4,
            f_em_start: 0.60,
            f_em_middle: 0.23,
            t_wall_mean: 435.0,
            t_core_final: 470.0,
            lowest_alive_source: 375.0,
            source_mid_share: 0.8,
            stall_boundary: 7.0,
            eta_peak_load: 6.0,
            f_em_range_3_6: 0.05,
            f_em_rise_above_6: 0.10,
            knee_kp: 1.0,
            knee_kd: 0.2,
            baseline_f_em: 0.35,
            capped_e_em_excess: 0.0,
            ..perfect()
        };
        assert_eq!(edge.loss(), 0.0, "{:?}", edge.scores());
    }

    /// Missing one claim by more and more raises exactly that claim's score, steadily, and the
    /// loss with it up to the cap.
    #[test]
    fn the_loss_grows_as_a_claim_is_missed() {
        type Miss = fn(&mut ClaimMeasures, f64);
        let misses: [(usize, Miss); 15] = [
            (0, |m, d| m.speed_deviation = 0.4 + d),
            (1, |m, d| m.f_em_start = 0.60 + d),
            (2, |m, d| m.f_em_middle = 0.23 - d),
            (3, |m, d| m.t_wall_mean = 435.0 + 100.0 * d),
            (4, |m, d| m.t_core_final = 470.0 - 100.0 * d),
            (5, |m, d| m.lowest_alive_source = 325.0 - 100.0 * d),
            (6, |m, d| m.source_mid_share = 0.8 - d),
            (7, |m, d| m.source_high_share = 0.8 - d),
            (8, |m, d| m.stall_boundary = 8.0 + 5.0 * d),
            (9, |m, d| m.eta_decrease_below_3 = 0.1 * d),
            (10, |m, d| m.f_em_range_3_6 = 0.05 + d),
            (11, |m, d| m.f_em_rise_above_6 = 0.1 - d),
            (12, |m, d| m.knee_kd = 0.2 + d),
            (13, |m, d| m.baseline_f_em = 0.35 + d),
            (14, |m, d| m.capped_eps_excess = d),
        ];
        for (claim, miss) in misses {
            let mut last = 0.0;
            for step in 1..=8 {
                let mut m = perfect();
                miss(&mut m, 0.02 * step as f64);
                let scores = m.scores();
                for (i, s) in scores.iter().enumerate() {
                    if i == claim {
                        assert!(*s > last, "{}: {s} after {last}", ids()[claim]);
                    } else {
                        assert_eq!(*s, 0.0, "{} moved {}", ids()[claim], ids()[i]);
                    }
                }
                assert_eq!(m.loss(), scores[claim].min(SCORE_CAP) + UNMET_PENALTY);
                last = scores[claim];
            }
        }
        // A regime miss and a failed run count too.
        let unsteady = ClaimMeasures {
            baseline_steady: false,
            ..perfect()
        };
        assert_eq!(unsteady.scores()[13], 1.0);
        let failed = ClaimMeasures {
            knee_kp: f64::NAN,
            ..perfect()
        };
        assert_eq!(failed.loss(), SCORE_CAP + UNMET_PENALTY);
        let far = ClaimMeasures {
            t_wall_mean: 1000.0,
            ..perfect()
        };
        assert_eq!(far.loss(), SCORE_CAP + UNMET_PENALTY);
    }

    #[test]
    fn the_first_priority_level_decides_before_the_others() {
        // Walls (claim 3) first; everything else second.
        let mut priorities = vec![DEFAULT_PRIORITY; loss_claims().count()];
        priorities[3] = 1;
        // Misses the walls by a hair, meets the rest.
        let first_missed = ClaimMeasures {
            t_wall_mean: 436.0,
            ..perfect()
        };
        // Meets the walls, misses every other claim it can by far.
        let rest_missed = ClaimMeasures {
            speed_deviation: 9.0,
            f_em_start: 0.0,
            f_em_middle: 0.9,
            t_core_final: 0.0,
            lowest_alive_source: 0.0,
            source_mid_share: 0.0,
            source_high_share: 0.0,
            stall_boundary: 0.0,
            eta_decrease_below_3: 1.0,
            eta_peak_load: 9.0,
            f_em_range_3_6: 1.0,
            f_em_rise_above_6: -1.0,
            knee_kp: f64::NAN,
            baseline_steady: false,
            capped_e_em_excess: 1.0,
            ..perfect()
        };
        assert!(rest_missed.loss() > first_missed.loss());
        assert!(
            rest_missed.priority_loss(&priorities) < first_missed.priority_loss(&priorities),
            "{} vs {}",
            rest_missed.priority_loss(&priorities),
            first_missed.priority_loss(&priorities)
        );
        assert!(rest_missed.meets_level(&priorities, 1));
        assert!(!first_missed.meets_level(&priorities, 1));
        // With one level the priority loss is the loss.
        assert_eq!(
            first_missed.priority_loss(&vec![1; loss_claims().count()]),
            first_missed.loss()
        );
    }
}
