//! The calibration loss: each claim of the paper measured on a candidate's records
//! ([`ClaimMeasures`]), turned into a score that is zero when the claim holds within the
//! tolerance `fre reproduce` uses and grows with the miss, in units of that tolerance
//! ([`ClaimMeasures::scores`]). The loss is the sum of the scores, each capped at [`SCORE_CAP`] so that one
//! claim the model cannot reach does not drown the others.
//!
//! Each claim's target, score formula and measure live in the claims table (`explore::claims`,
//! printed in REPORT.md's "Claims and targets"); the calibration applies the measures to its
//! own coarse grids ([`measure`]).
//!
//! The claims the table marks `not_in_loss` (the contract's "without a cap the two
//! distributions give the same motion", which holds for every parameter set, and the
//! qualitative controller claims) are checked by `fre reproduce` only.
//!
//! The efficiency claims use η_settled (final quarter, net of the flywheel's energy change),
//! not eq. (37), which passes 1 near stall where the slowing rotor feeds the load.

use serde::Serialize;

use crate::claim_records::OffGrid;
use crate::claims::{loss_claims, ClaimId, ClaimSpec};
use crate::experiments::{Extras, PlanRuns};
use fre_model::RegimeThresholds;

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

/// What one candidate's records say about each loss claim: the measured value of each part,
/// in [`LOSS_CLAIMS`] order (`best.json` writes them by claim id).
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimMeasures {
    parts: Vec<Vec<f64>>,
}

impl Serialize for ClaimMeasures {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.parts.len()))?;
        for (c, parts) in LOSS_CLAIMS.iter().zip(&self.parts) {
            map.serialize_entry(c.id.name(), parts)?;
        }
        map.end()
    }
}

/// Measures every loss claim on one candidate's runs with the claims table's measures: the
/// calibration's grids are coarse and not bisected, and a boundary off them is extended
/// ([`OffGrid::Extended`]: the stall boundary 9.25 N m when nothing stalls up to 9 N m, 0.25
/// when 0.5 N m already stalls; the collapse source the analytic one below the grid).
pub fn measure(runs: &PlanRuns, th: &RegimeThresholds) -> ClaimMeasures {
    let records = runs.claim_records(th, &Extras::default(), OffGrid::Extended);
    ClaimMeasures {
        parts: LOSS_CLAIMS.iter().map(|c| c.measured(&records)).collect(),
    }
}

impl ClaimMeasures {
    /// Measures given claim by claim, in [`LOSS_CLAIMS`] order, one value per part.
    pub fn from_parts(parts: Vec<Vec<f64>>) -> Self {
        assert_eq!(parts.len(), LOSS_CLAIMS.len(), "one entry per loss claim");
        for (c, p) in LOSS_CLAIMS.iter().zip(&parts) {
            assert_eq!(p.len(), c.parts.len(), "{}: one value per part", c.id);
        }
        ClaimMeasures { parts }
    }

    /// The measured parts of loss claim `id`.
    pub fn of(&self, id: ClaimId) -> &[f64] {
        &self.parts[loss_index(id)]
    }

    /// Part `part` of loss claim `id`, mutable (tests edit one measure).
    pub fn part_mut(&mut self, id: ClaimId, part: usize) -> &mut f64 {
        &mut self.parts[loss_index(id)][part]
    }

    /// The score of every loss claim, in [`LOSS_CLAIMS`] order: 0 when it holds, else the miss
    /// in tolerances. A NaN measure (a failed run) scores [`SCORE_CAP`].
    pub fn scores(&self) -> Vec<f64> {
        LOSS_CLAIMS
            .iter()
            .zip(&self.parts)
            .map(|(c, x)| c.score(x))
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

/// The position of loss claim `id` in [`LOSS_CLAIMS`]; panics on a claim not in the loss
/// (claims are named in code, so asking for one is a bug).
fn loss_index(id: ClaimId) -> usize {
    LOSS_CLAIMS
        .iter()
        .position(|c| c.id == id)
        .unwrap_or_else(|| panic!("{id} is not a loss claim"))
}

/// One claim's part of the loss: its score capped, plus the penalty when it is missed.
fn capped(s: f64) -> f64 {
    s.min(SCORE_CAP) + if s > 0.0 { UNMET_PENALTY } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::claims::truth;

    /// The loss claims' ids, in the loss's order.
    fn ids() -> Vec<ClaimId> {
        loss_claims().map(|c| c.id).collect()
    }

    /// A synthetic candidate that meets every claim at its stated value.
    fn perfect() -> ClaimMeasures {
        ClaimMeasures::from_parts(vec![
            vec![0.2],               // speed_band
            vec![0.55],              // f_em_start
            vec![0.28],              // f_em_middle
            vec![420.0],             // walls
            vec![480.0],             // core
            vec![350.0],             // collapse
            vec![1.0],               // source_mid
            vec![1.0],               // source_high
            vec![7.5],               // stall
            vec![0.0],               // eta_rising
            vec![4.5, 0.01],         // eta_peak
            vec![0.2],               // f_em_rise
            vec![0.8, 0.15],         // knee
            vec![truth(true), 0.28], // recommended
            vec![-0.05, -0.01],      // capped_slope
        ])
    }

    /// `perfect()` with the parts `(claim, part, value)` changed.
    fn with(changes: &[(ClaimId, usize, f64)]) -> ClaimMeasures {
        let mut m = perfect();
        for &(id, part, value) in changes {
            *m.part_mut(id, part) = value;
        }
        m
    }

    #[test]
    fn a_candidate_meeting_every_claim_scores_zero() {
        assert_eq!(perfect().scores(), vec![0.0; loss_claims().count()]);
        assert_eq!(perfect().loss(), 0.0);
        // At the edge of every tolerance it still scores zero.
        let edge = with(&[
            (ClaimId::SpeedBand, 0, 0.4),
            (ClaimId::FEmStart, 0, 0.60),
            (ClaimId::FEmMiddle, 0, 0.23),
            (ClaimId::Walls, 0, 435.0),
            (ClaimId::Core, 0, 470.0),
            (ClaimId::Collapse, 0, 375.0),
            (ClaimId::SourceMid, 0, 0.8),
            (ClaimId::Stall, 0, 7.0),
            (ClaimId::EtaPeak, 0, 6.0),
            (ClaimId::EtaPeak, 1, 0.05),
            (ClaimId::FEmRise, 0, 0.10),
            (ClaimId::Knee, 0, 1.0),
            (ClaimId::Knee, 1, 0.2),
            (ClaimId::Recommended, 1, 0.35),
            (ClaimId::CappedSlope, 0, 0.0),
        ]);
        assert_eq!(edge.loss(), 0.0, "{:?}", edge.scores());
    }

    /// Missing one claim by more and more raises exactly that claim's score, steadily, and the
    /// loss with it up to the cap.
    #[test]
    fn the_loss_grows_as_a_claim_is_missed() {
        // (claim, part, value at the edge of its tolerance, direction of a miss)
        let misses: [(ClaimId, usize, f64, f64); 15] = [
            (ClaimId::SpeedBand, 0, 0.4, 1.0),
            (ClaimId::FEmStart, 0, 0.60, 1.0),
            (ClaimId::FEmMiddle, 0, 0.23, -1.0),
            (ClaimId::Walls, 0, 435.0, 100.0),
            (ClaimId::Core, 0, 470.0, -100.0),
            (ClaimId::Collapse, 0, 325.0, -100.0),
            (ClaimId::SourceMid, 0, 0.8, -1.0),
            (ClaimId::SourceHigh, 0, 0.8, -1.0),
            (ClaimId::Stall, 0, 8.0, 5.0),
            (ClaimId::EtaRising, 0, 0.0, 0.1),
            (ClaimId::EtaPeak, 1, 0.05, 1.0),
            (ClaimId::FEmRise, 0, 0.1, -1.0),
            (ClaimId::Knee, 1, 0.2, 1.0),
            (ClaimId::Recommended, 1, 0.35, 1.0),
            (ClaimId::CappedSlope, 1, 0.0, 1.0),
        ];
        for (claim, (id, part, edge, dir)) in misses.into_iter().enumerate() {
            assert_eq!(ids()[claim], id, "the misses follow the loss's order");
            let mut last = 0.0;
            for step in 1..=8 {
                let m = with(&[(id, part, edge + dir * 0.02 * step as f64)]);
                let scores = m.scores();
                for (i, s) in scores.iter().enumerate() {
                    if i == claim {
                        assert!(*s > last, "{id}: {s} after {last}");
                    } else {
                        assert_eq!(*s, 0.0, "{id} moved {}", ids()[i]);
                    }
                }
                assert_eq!(m.loss(), scores[claim].min(SCORE_CAP) + UNMET_PENALTY);
                last = scores[claim];
            }
        }
        // A regime miss and a failed run count too.
        let unsteady = with(&[(ClaimId::Recommended, 0, truth(false))]);
        assert_eq!(unsteady.scores()[13], 1.0);
        let failed = with(&[(ClaimId::Knee, 0, f64::NAN)]);
        assert_eq!(failed.loss(), SCORE_CAP + UNMET_PENALTY);
        let far = with(&[(ClaimId::Walls, 0, 1000.0)]);
        assert_eq!(far.loss(), SCORE_CAP + UNMET_PENALTY);
    }

    #[test]
    fn the_first_priority_level_decides_before_the_others() {
        // Walls (claim 3) first; everything else second.
        let mut priorities = vec![DEFAULT_PRIORITY; loss_claims().count()];
        priorities[3] = 1;
        // Misses the walls by a hair, meets the rest.
        let first_missed = with(&[(ClaimId::Walls, 0, 436.0)]);
        // Meets the walls, misses every other claim it can by far.
        let rest_missed = with(&[
            (ClaimId::SpeedBand, 0, 9.0),
            (ClaimId::FEmStart, 0, 0.0),
            (ClaimId::FEmMiddle, 0, 0.9),
            (ClaimId::Core, 0, 0.0),
            (ClaimId::Collapse, 0, 0.0),
            (ClaimId::SourceMid, 0, 0.0),
            (ClaimId::SourceHigh, 0, 0.0),
            (ClaimId::Stall, 0, 0.0),
            (ClaimId::EtaRising, 0, 1.0),
            (ClaimId::EtaPeak, 0, 9.0),
            (ClaimId::EtaPeak, 1, 1.0),
            (ClaimId::FEmRise, 0, -1.0),
            (ClaimId::Knee, 0, f64::NAN),
            (ClaimId::Recommended, 0, truth(false)),
            (ClaimId::CappedSlope, 0, 1.0),
        ]);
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

    #[test]
    fn best_json_writes_the_measures_by_claim_id() {
        let json = serde_json::to_value(perfect()).unwrap();
        assert_eq!(json["walls"], serde_json::json!([420.0]));
        assert_eq!(json["knee"], serde_json::json!([0.8, 0.15]));
        assert_eq!(json.as_object().unwrap().len(), LOSS_CLAIMS.len());
    }
}
