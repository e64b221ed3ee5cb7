//! A design decision over operating conditions, scored over the whole envelope: the design a
//! designer can defend, with its near-equivalents.
//!
//! The grid is split into designs d and conditions c (`robust`'s `Cells`). At each cell a
//! design **meets the requirements** or not (the decision's regimes and bounds on record
//! fields, `explore::decision`). The **envelope** E is the set of conditions where some design
//! meets them. Every score below is taken over all of E, so that a design is charged for the
//! conditions it fails, not only averaged over the ones it survives:
//!
//! - **share** = |{c ∈ E : d meets at c}| / |E| (maximised);
//! - **regret** in objective k (the control power P_ctrl, W, the record's mean EM power over
//!   its settled window `p_em_w2`, and ε_ω, rad/s), normalised per condition:
//!   r_k(d, c) = (x_k(d, c) − best_k(c)) / (worst_k(c) − best_k(c)), where best and worst are
//!   taken over the designs that meet the requirements at c (0 where they coincide), and
//!   r_k(d, c) = [`FAIL_REGRET`] = 1 where d does not meet them (as bad as the worst design that
//!   does, at least); `regret_k(d)` is its mean over E (minimised);
//! - **CVaR** of ε_ω at level α ([`CVAR_ALPHA`] = 0.9): the mean of the worst ⌈(1 − α)·|E|⌉
//!   values of ε_ω(d, c) over E, where a cell that does not meet the requirements counts as
//!   max(ε_ω(d, c), ε_pen) (NaN counts as ε_pen), ε_pen the largest ε_ω of any cell in E that
//!   meets them; reported in rad/s and, for the score, divided by ε_pen (minimised).
//!
//! The **score** is the weighted mean of the minimised scores the decision names (default:
//! regret in P_ctrl and in ε_ω, equal weights); the weights are normalised once
//! ([`Objective::new`]), so that any positive scaling of them gives the same answer. The
//! **answer**: among the designs whose share is within `tolerance.share` of the best share,
//! those with the least score are the recommendation (all of them when they tie exactly, and,
//! where the scores carry a numerical uncertainty, every design whose gap to the least score is
//! below their combined uncertainty at dt or at dt/2: such designs are never ordered); every
//! such design whose
//! score is within `tolerance.score` of it is a **near-equivalent**. The set is the answer,
//! never a silent tie-break.
//!
//! Effort is power, not energy: E_EM grows with the horizon a cell ran to, and the decision's
//! cells run to different horizons (each until it settles), so an energy regret would rank how
//! long a cell took to settle.

use serde::{Deserialize, Serialize};

/// The regret of a cell whose design does not meet the requirements: as bad as the worst
/// design that does.
pub const FAIL_REGRET: f64 = 1.0;
/// The level of the CVaR of ε_ω: the mean of the worst 10 % of the envelope.
pub const CVAR_ALPHA: f64 = 0.9;

/// One cell as the decision reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellOutcome {
    /// Whether the design meets the requirements at this condition.
    pub meets: bool,
    /// E_ctrl = E_EM, J, over the cell's own horizon (NaN for a run that did not finish):
    /// reported, not scored.
    pub e_ctrl: f64,
    /// P_ctrl, W: the mean EM power over the record's settled window [5T/8, T] (`p_em_w2`;
    /// NaN for a run that did not finish).
    pub p_ctrl: f64,
    /// ε_ω, rad/s.
    pub eps_omega: f64,
    /// f_EM = E_EM/(E_th + E_EM), eq. (38): the share of the work the EM layer carries, the
    /// price of its authority (not scored; reported).
    pub f_em: f64,
    /// The share of the final quarter's steps with the EM command at its cap (the record's
    /// `em_saturated_fraction`): the authority the actuator has left (reported; a decision
    /// bounds it with `requirements.max.em_saturated_fraction`).
    pub em_saturated: f64,
}

/// The minimised scores a decision can weigh.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, fre_model::Variants,
)]
#[serde(rename_all = "snake_case")]
pub enum ScoreName {
    /// Mean normalised regret in P_ctrl over the envelope.
    RegretPCtrl,
    /// Mean normalised regret in ε_ω over the envelope.
    RegretEpsOmega,
    /// CVaR_0.9 of ε_ω over the envelope, over ε_pen.
    CvarEpsOmega,
}

impl ScoreName {
    /// Every score, in order.
    pub const ALL: [ScoreName; Self::VARIANTS.len()] = Self::VARIANTS;

    /// The name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            ScoreName::RegretPCtrl => "regret_p_ctrl",
            ScoreName::RegretEpsOmega => "regret_eps_omega",
            ScoreName::CvarEpsOmega => "cvar_eps_omega",
        }
    }

    /// What it measures, in words, for the products' text.
    pub fn meaning(self) -> &'static str {
        match self {
            ScoreName::RegretPCtrl => {
                "regret in control power (the mean EM power over each run's settled window)"
            }
            ScoreName::RegretEpsOmega => "regret in speed error ε_ω",
            ScoreName::CvarEpsOmega => "CVaR₀.₉ of the speed error ε_ω",
        }
    }

    /// Its column in `decision.csv` (the name, with the unit where it has one).
    pub fn header(self) -> &'static str {
        match self {
            ScoreName::RegretPCtrl => "regret_p_ctrl",
            ScoreName::RegretEpsOmega => "regret_eps_omega",
            ScoreName::CvarEpsOmega => "cvar_eps_omega_rad_s",
        }
    }

    /// How the terminal's text and the README's tables label it, with its unit.
    pub fn label(self) -> &'static str {
        match self {
            ScoreName::RegretPCtrl => "regret P_ctrl",
            ScoreName::RegretEpsOmega => "regret ε_ω",
            ScoreName::CvarEpsOmega => "CVaR₀.₉ ε_ω (rad/s)",
        }
    }

    /// Its value among a design's scores, in its own unit (the CVaR in rad/s).
    pub fn of(self, s: &DesignScores) -> f64 {
        match self {
            ScoreName::RegretPCtrl => s.regret_p_ctrl,
            ScoreName::RegretEpsOmega => s.regret_eps_omega,
            ScoreName::CvarEpsOmega => s.cvar_eps_omega,
        }
    }

    /// The score of that name.
    pub fn from_name(name: &str) -> Option<ScoreName> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// What a decision weighs and how close counts as equivalent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    /// (score, weight) pairs, the weights normalised to sum to 1 (`Objective::new`): the
    /// score is Σ weight·score.
    pub weights: Vec<(ScoreName, f64)>,
    /// Designs whose share is within this of the best share compete on the score.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub share_tolerance: f64,
    /// Designs whose score is within this of the recommendation's are near-equivalent.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub score_tolerance: f64,
}

impl Objective {
    /// The objective with `weights` (each finite and > 0) normalised: first scaled by a power
    /// of two (exact) so that the largest lies in [1, 2), then divided by their sum. Weights
    /// in the same ratio give the same normalised weights, hence the same answer bit for bit,
    /// at any magnitude (1e308:1e308 as 1:1; no sum overflows).
    pub fn new(weights: &[(ScoreName, f64)], share_tolerance: f64, score_tolerance: f64) -> Self {
        let mut w: Vec<f64> = weights.iter().map(|x| x.1).collect();
        let largest = |w: &[f64]| w.iter().copied().fold(0.0, f64::max);
        if largest(&w) > 0.0 && largest(&w).is_finite() {
            while largest(&w) >= 2.0 {
                w.iter_mut().for_each(|x| *x *= 0.5);
            }
            while largest(&w) < 1.0 {
                w.iter_mut().for_each(|x| *x *= 2.0);
            }
        }
        let total: f64 = w.iter().sum();
        Objective {
            weights: weights
                .iter()
                .zip(w)
                .map(|(&(name, _), x)| (name, x / total))
                .collect(),
            share_tolerance,
            score_tolerance,
        }
    }
}

/// Per condition of the envelope: the best and worst P_ctrl and ε_ω among the designs that
/// meet the requirements there; and the ε_ω penalty. Scores of designs off the grid (a
/// pattern search's candidates) are taken against the same reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// The conditions of the envelope, in order.
    pub envelope: Vec<usize>,
    /// (best, worst) P_ctrl and (best, worst) ε_ω at each envelope condition.
    pub ranges: Vec<((f64, f64), (f64, f64))>,
    /// ε_pen, rad/s.
    pub eps_penalty: f64,
}

impl Reference {
    /// The reference of a grid: `cell(d, c)` for every design and condition.
    pub fn of(
        designs: usize,
        conditions: usize,
        cell: &dyn Fn(usize, usize) -> CellOutcome,
    ) -> Self {
        let (mut envelope, mut ranges) = (Vec::new(), Vec::new());
        let mut eps_penalty = 0.0_f64;
        for c in 0..conditions {
            let mut e = (f64::INFINITY, f64::NEG_INFINITY);
            let mut w = (f64::INFINITY, f64::NEG_INFINITY);
            let mut any = false;
            for d in 0..designs {
                let x = cell(d, c);
                if x.scored() {
                    any = true;
                    e = (e.0.min(x.p_ctrl), e.1.max(x.p_ctrl));
                    w = (w.0.min(x.eps_omega), w.1.max(x.eps_omega));
                }
            }
            if any {
                envelope.push(c);
                ranges.push((e, w));
                eps_penalty = eps_penalty.max(w.1);
            }
        }
        Reference {
            envelope,
            ranges,
            eps_penalty,
        }
    }
}

/// The design index of a design off the grid (a candidate of the pattern search), written as null.
pub const OFF_GRID: usize = usize::MAX;

/// A design index as the products write it: null for [`OFF_GRID`].
fn grid_index<S: serde::Serializer>(d: &usize, s: S) -> Result<S::Ok, S::Error> {
    if *d == OFF_GRID {
        s.serialize_none()
    } else {
        s.serialize_some(d)
    }
}

/// A number read back from JSON, where a non-finite one is written as null: null is NaN (the
/// decision's means over no condition, a score of a design that meets nowhere).
pub fn number_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(<Option<f64> as serde::Deserialize>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A design index read back: [`OFF_GRID`] for null.
fn grid_index_of<'de, D: serde::Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    Ok(Option::<usize>::deserialize(d)?.unwrap_or(OFF_GRID))
}

/// The scores of one design over the envelope.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignScores {
    /// Its index on the grid, or [`OFF_GRID`].
    #[serde(serialize_with = "grid_index", deserialize_with = "grid_index_of")]
    pub design: usize,
    /// Envelope conditions where it meets the requirements.
    pub meets: usize,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub share: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub regret_p_ctrl: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub regret_eps_omega: f64,
    /// CVaR_0.9 of ε_ω over the envelope, rad/s (failing cells penalised).
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub cvar_eps_omega: f64,
    /// The weighted score (lower is better).
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub score: f64,
    /// Its numerical uncertainty, |score at dt − score at dt/2| with the governor's rate held
    /// (`None` until the decision's numerics check has run).
    pub uncertainty: Option<f64>,
    /// Its score at the check's other step (at dt/2 for the scores at dt, at dt for those at
    /// dt/2): the answer orders two designs only where both steps show the order
    /// ([`answer`]).
    #[serde(skip)]
    pub score_at_other_step: Option<f64>,
}

impl DesignScores {
    /// Score `s` as the weighted score reads it: the CVaR over ε_pen, the regrets as they are.
    fn named(&self, s: ScoreName, eps_penalty: f64) -> f64 {
        match s {
            ScoreName::CvarEpsOmega => self.cvar_eps_omega / eps_penalty.max(f64::MIN_POSITIVE),
            _ => s.of(self),
        }
    }
}

/// (x − best)/(worst − best), 0 where the range is empty.
fn normalised(x: f64, (best, worst): (f64, f64)) -> f64 {
    if worst > best {
        (x - best) / (worst - best)
    } else {
        0.0
    }
}

/// The scores of design `design` whose cell at envelope condition `k` (in
/// `reference.envelope` order) is `cell(k)`.
pub fn score(
    design: usize,
    reference: &Reference,
    objective: &Objective,
    cell: &dyn Fn(usize) -> CellOutcome,
) -> DesignScores {
    let n = reference.envelope.len();
    let (mut meets, mut re, mut rw) = (0usize, 0.0, 0.0);
    let mut eps = Vec::with_capacity(n);
    for (k, &(er, wr)) in reference.ranges.iter().enumerate() {
        let x = cell(k);
        if x.scored() {
            meets += 1;
            re += normalised(x.p_ctrl, er);
            rw += normalised(x.eps_omega, wr);
            eps.push(x.eps_omega);
        } else {
            re += FAIL_REGRET;
            rw += FAIL_REGRET;
            let v = if x.eps_omega.is_nan() {
                reference.eps_penalty
            } else {
                x.eps_omega.max(reference.eps_penalty)
            };
            eps.push(v);
        }
    }
    let worst = ((1.0 - CVAR_ALPHA) * n as f64).ceil().max(1.0) as usize;
    eps.sort_by(|a, b| b.total_cmp(a));
    let cvar = eps.iter().take(worst).sum::<f64>() / worst.min(eps.len()).max(1) as f64;
    let n = n.max(1) as f64;
    let mut s = DesignScores {
        design,
        meets,
        share: meets as f64 / n,
        regret_p_ctrl: re / n,
        regret_eps_omega: rw / n,
        cvar_eps_omega: cvar,
        score: 0.0,
        uncertainty: None,
        score_at_other_step: None,
    };
    s.score = objective
        .weights
        .iter()
        .map(|&(name, w)| w * s.named(name, reference.eps_penalty))
        .sum::<f64>();
    s
}

impl CellOutcome {
    /// Whether the cell meets the requirements with finite objectives: only such cells are
    /// scored and set the reference.
    pub fn scored(&self) -> bool {
        self.meets && self.p_ctrl.is_finite() && self.eps_omega.is_finite()
    }
}

/// The answer: the recommendation (one design, or every design tied with it) and the
/// near-equivalent set, in order of score.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Answer {
    pub best_share: f64,
    /// Designs with share ≥ best_share − share tolerance.
    pub competing: usize,
    /// The least score among them.
    pub best_score: f64,
    /// Positions in the scores of the designs at the least score (ties all named, and every
    /// design whose gap to it is below their combined numerical uncertainty).
    pub recommended: Vec<usize>,
    /// Positions of every competing design within the score tolerance, the recommended first.
    pub near_equivalent: Vec<usize>,
}

/// Whether design `k` cannot be ordered against the best (`best`): its score ties the least
/// exactly, or its gap to it is below their combined numerical uncertainty at either step of
/// the numerics check. At both steps, so that the set answered at dt and the one answered at
/// dt/2 (each from the same two scores per design) cannot differ by a design whose gap only
/// one step puts past the uncertainty.
fn indistinguishable(k: &DesignScores, best: &DesignScores) -> bool {
    let gap = k.score - best.score;
    let combined = k.uncertainty.unwrap_or(0.0) + best.uncertainty.unwrap_or(0.0);
    let gap_at_other = match (k.score_at_other_step, best.score_at_other_step) {
        (Some(a), Some(b)) => a - b,
        _ => f64::INFINITY,
    };
    gap == 0.0 || gap < combined || gap_at_other < combined
}

/// The answer over `scores` (one per design). A design whose score is not a number never
/// competes (no score of a finite cell is NaN; this is the guard, not a case).
pub fn answer(scores: &[DesignScores], objective: &Objective) -> Option<Answer> {
    let best_share = scores
        .iter()
        .filter(|s| s.meets > 0)
        .map(|s| s.share)
        .fold(f64::NEG_INFINITY, f64::max);
    if !best_share.is_finite() {
        return None;
    }
    let competing: Vec<usize> = (0..scores.len())
        .filter(|&k| {
            scores[k].meets > 0
                && !scores[k].score.is_nan()
                && scores[k].share >= best_share - objective.share_tolerance
        })
        .collect();
    let best = *competing
        .iter()
        .min_by(|&&a, &&b| scores[a].score.total_cmp(&scores[b].score))?;
    let best_score = scores[best].score;
    let mut near: Vec<usize> = competing
        .iter()
        .copied()
        .filter(|&k| {
            scores[k].score <= best_score + objective.score_tolerance
                || indistinguishable(&scores[k], &scores[best])
        })
        .collect();
    near.sort_by(|&a, &b| {
        scores[a]
            .score
            .total_cmp(&scores[b].score)
            .then(scores[b].share.total_cmp(&scores[a].share))
            .then(scores[a].design.cmp(&scores[b].design))
    });
    let recommended = near
        .iter()
        .copied()
        .filter(|&k| indistinguishable(&scores[k], &scores[best]))
        .collect();
    Some(Answer {
        best_share,
        competing: competing.len(),
        best_score,
        recommended,
        near_equivalent: near,
    })
}

/// A run of consecutive values of one design axis, all in a set, at fixed values of the other
/// design axes: a plateau of equivalent designs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plateau {
    /// The design axis (its position among the design axes).
    pub axis: usize,
    /// The first and last index along it.
    pub from: usize,
    pub to: usize,
    /// The design point it starts at (the others' indices are those of every member).
    pub first_design: usize,
}

/// The plateaus of at least `min_len` designs in `members` (design indices of a grid whose
/// design axes have `sizes` values each, last fastest): along each axis, every maximal run of
/// consecutive members at fixed other indices.
pub fn plateaus(members: &[usize], sizes: &[usize], min_len: usize) -> Vec<Plateau> {
    let digits = |mut d: usize| {
        let mut v = vec![0; sizes.len()];
        for k in (0..sizes.len()).rev() {
            v[k] = d % sizes[k];
            d /= sizes[k];
        }
        v
    };
    let index = |v: &[usize]| v.iter().zip(sizes).fold(0, |acc, (&i, &n)| acc * n + i);
    let set: std::collections::BTreeSet<usize> = members.iter().copied().collect();
    let mut out = Vec::new();
    for axis in 0..sizes.len() {
        for &d in &set {
            let v = digits(d);
            // Start only at a run's first member.
            if v[axis] > 0 {
                let mut prev = v.clone();
                prev[axis] -= 1;
                if set.contains(&index(&prev)) {
                    continue;
                }
            }
            let mut to = v[axis];
            loop {
                let mut next = v.clone();
                next[axis] = to + 1;
                if to + 1 < sizes[axis] && set.contains(&index(&next)) {
                    to += 1;
                } else {
                    break;
                }
            }
            if to + 1 - v[axis] >= min_len {
                out.push(Plateau {
                    axis,
                    from: v[axis],
                    to,
                    first_design: d,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn objective() -> Objective {
        Objective::new(
            &[
                (ScoreName::RegretPCtrl, 1.0),
                (ScoreName::RegretEpsOmega, 1.0),
            ],
            0.0,
            0.0,
        )
    }

    #[test]
    fn the_scores_of_a_hand_built_grid_are_the_hand_computed_ones() {
        // 3 designs × 2 conditions; d2 fails at c0, d0 at c1.
        let c = |meets, p_ctrl, eps_omega| CellOutcome {
            meets,
            e_ctrl: f64::NAN,
            p_ctrl,
            eps_omega,
            f_em: 0.5,
            em_saturated: 0.5,
        };
        let table = [
            [c(true, 10.0, 0.5), c(false, 8.0, 2.0)],
            [c(true, 20.0, 0.1), c(true, 30.0, 0.3)],
            [c(false, 5.0, 3.0), c(true, 15.0, 0.2)],
        ];
        let r = Reference::of(3, 2, &|d, c| table[d][c]);
        assert_eq!(r.envelope, vec![0, 1]);
        assert_eq!(
            r.ranges,
            vec![((10.0, 20.0), (0.1, 0.5)), ((15.0, 30.0), (0.2, 0.3))]
        );
        assert_eq!(r.eps_penalty, 0.5);
        let o = objective();
        let s: Vec<DesignScores> = (0..3)
            .map(|d| score(d, &r, &o, &|k| table[d][r.envelope[k]]))
            .collect();
        // (share, regret P_ctrl, regret ε_ω, CVaR ε_ω, score), by hand:
        // d0: c0 (0, 1), c1 fails (1, 1); CVaR of the worst ⌈0.1·2⌉ = 1 of {0.5, max(2, 0.5)}.
        // d1: c0 (1, 0), c1 (1, 1); CVaR of {0.1, 0.3}. d2: c0 fails, c1 (0, 0).
        let want = [
            (0.5, 0.5, 1.0, 2.0, 0.75),
            (1.0, 1.0, 0.5, 0.3, 0.75),
            (0.5, 0.5, 0.5, 3.0, 0.5),
        ];
        for (got, w) in s.iter().zip(want) {
            let g = (
                got.share,
                got.regret_p_ctrl,
                got.regret_eps_omega,
                got.cvar_eps_omega,
                got.score,
            );
            for (a, b) in [(g.0, w.0), (g.1, w.1), (g.2, w.2), (g.3, w.3), (g.4, w.4)] {
                assert!(
                    (a - b).abs() < 1e-12,
                    "design {}: {g:?} vs {w:?}",
                    got.design
                );
            }
        }
        // Share first: d1, alone at the best share.
        assert_eq!(answer(&s, &o).unwrap().recommended, vec![1]);
        // Within half a share, the score decides: d2; the others within 0.25 of it.
        let wide = Objective {
            share_tolerance: 0.5,
            score_tolerance: 0.25,
            ..o
        };
        let a = answer(&s, &wide).unwrap();
        assert_eq!((a.recommended, a.near_equivalent), (vec![2], vec![2, 1, 0]));
        // The CVaR as the score.
        let cvar = Objective {
            weights: Objective::new(&[(ScoreName::CvarEpsOmega, 1.0)], 0.0, 0.0).weights,
            ..wide
        };
        let s2 = score(1, &r, &cvar, &|k| table[1][r.envelope[k]]);
        assert!((s2.score - 0.3 / 0.5).abs() < 1e-12);
    }

    #[test]
    fn tied_designs_are_both_recommended() {
        let s = |design, share, score| DesignScores {
            design,
            meets: 1,
            share,
            regret_p_ctrl: score,
            regret_eps_omega: score,
            cvar_eps_omega: 0.0,
            score,
            uncertainty: None,
            score_at_other_step: None,
        };
        let scores = [
            s(0, 1.0, 0.2),
            s(1, 1.0, 0.1),
            s(2, 1.0, 0.1),
            s(3, 0.5, 0.0),
        ];
        let a = answer(&scores, &objective()).unwrap();
        assert_eq!(a.recommended, vec![1, 2]);
        assert_eq!(a.near_equivalent, vec![1, 2]);
        let wide = Objective {
            score_tolerance: 0.1,
            share_tolerance: 0.5,
            ..objective()
        };
        let a = answer(&scores, &wide).unwrap();
        assert_eq!(a.recommended, vec![3]);
        assert_eq!(a.near_equivalent, vec![3, 1, 2]);
        // Nobody meets the requirements anywhere: no answer.
        let none = [DesignScores {
            meets: 0,
            ..s(0, 0.0, 1.0)
        }];
        assert!(answer(&none, &objective()).is_none());
        // A design that meets nowhere never competes, even where the share tolerance
        // reaches down to its zero share (its low score would otherwise win).
        let thin = [
            s(0, 0.1, 0.5),
            DesignScores {
                meets: 0,
                ..s(1, 0.0, 0.0)
            },
        ];
        let a = answer(&thin, &wide).unwrap();
        assert_eq!(a.competing, 1);
        assert_eq!(a.recommended, vec![0]);
    }

    /// Effort is power: two designs with the same mean EM power once settled have the same
    /// power regret whatever horizon their cells ran to (20 s against 80 s: four times the
    /// energy), and where energy and power rank two designs oppositely, the decision follows
    /// power.
    #[test]
    fn the_decision_weighs_power_not_the_energy_of_each_cell_s_horizon() {
        let c = |e_ctrl: f64, p_ctrl: f64| CellOutcome {
            meets: true,
            e_ctrl,
            p_ctrl,
            eps_omega: 0.1,
            f_em: 0.5,
            em_saturated: 0.5,
        };
        // d0 settled at 20 s, d1 at 80 s, at the same 190 W; d2 a worse power at 20 s.
        let table = [[c(3800.0, 190.0)], [c(15200.0, 190.0)], [c(4000.0, 200.0)]];
        let r = Reference::of(3, 1, &|d, k| table[d][k]);
        let o = objective();
        let s: Vec<DesignScores> = (0..3)
            .map(|d| score(d, &r, &o, &|k| table[d][r.envelope[k]]))
            .collect();
        assert_eq!(s[0].regret_p_ctrl, s[1].regret_p_ctrl);
        assert_eq!(s[0].regret_p_ctrl, 0.0);
        assert_eq!(s[2].regret_p_ctrl, 1.0);
        // Opposite rankings: d0 spends less energy (its short horizon) but more power.
        let opposite = [[c(3700.0, 205.0)], [c(16400.0, 183.0)]];
        let r = Reference::of(2, 1, &|d, k| opposite[d][k]);
        let s: Vec<DesignScores> = (0..2)
            .map(|d| score(d, &r, &o, &|k| opposite[d][r.envelope[k]]))
            .collect();
        assert!(opposite[0][0].e_ctrl < opposite[1][0].e_ctrl);
        assert_eq!(answer(&s, &o).unwrap().recommended, vec![1]);
    }

    /// Weights in the same ratio are the same normalised weights, bit for bit, at any
    /// magnitude (no sum overflows to ∞ and no score is NaN), and the score is their mean.
    #[test]
    fn weights_are_normalised_so_that_any_scaling_gives_the_same_objective() {
        let w = |a: f64, b: f64| {
            Objective::new(
                &[(ScoreName::RegretPCtrl, a), (ScoreName::RegretEpsOmega, b)],
                0.0,
                0.0,
            )
            .weights
        };
        let one = w(1.0, 1.0);
        assert_eq!(
            one,
            vec![
                (ScoreName::RegretPCtrl, 0.5),
                (ScoreName::RegretEpsOmega, 0.5)
            ]
        );
        for scale in [1e308, 5e-324, 3.0, 0.125, 1e-300] {
            assert_eq!(w(scale, scale), one, "{scale}:{scale}");
        }
        let big = 2f64.powi(1000);
        assert_eq!(w(10.0 * big, 3.0 * big), w(10.0, 3.0));
        assert_eq!(w(10.0 / big, 3.0 / big), w(10.0, 3.0));
        assert_eq!(w(4.0, 12.0), w(1.0, 3.0));
        let third = w(1.0, 2.0);
        assert!((third[0].1 - 1.0 / 3.0).abs() < 1e-16, "{third:?}");
    }

    /// Two designs whose score gap is below their combined numerical uncertainty are both
    /// recommended; with a gap above it, only the better one.
    #[test]
    fn designs_within_their_combined_uncertainty_are_never_ordered() {
        let s = |design, score, u| DesignScores {
            design,
            meets: 1,
            share: 1.0,
            regret_p_ctrl: score,
            regret_eps_omega: score,
            cvar_eps_omega: 0.0,
            score,
            uncertainty: Some(u),
            score_at_other_step: None,
        };
        let close = [s(0, 0.100, 0.002), s(1, 0.103, 0.002), s(2, 0.2, 0.01)];
        let a = answer(&close, &objective()).unwrap();
        assert_eq!(a.recommended, vec![0, 1], "gap 0.003 < 0.004");
        let apart = [s(0, 0.100, 0.001), s(1, 0.103, 0.001), s(2, 0.2, 0.01)];
        let a = answer(&apart, &objective()).unwrap();
        assert_eq!(a.recommended, vec![0], "gap 0.003 > 0.002");
        // A gap equal to the combined uncertainty is not below it (exact in binary).
        let level = [s(0, 0.5, 0.125), s(1, 0.75, 0.125)];
        let a = answer(&level, &objective()).unwrap();
        assert_eq!(a.recommended, vec![0], "gap 0.25 = 0.125 + 0.125");
        // A NaN score (never produced by finite cells) cannot win or panic.
        let nan = [s(0, f64::NAN, 0.0), s(1, 0.3, 0.0)];
        assert_eq!(answer(&nan, &objective()).unwrap().recommended, vec![1]);
        assert!(answer(&[s(0, f64::NAN, 0.0)], &objective()).is_none());
    }

    /// A gap past the combined uncertainty at dt that the other step puts inside it (or
    /// reverses) leaves the two unordered at both steps: the sets answered at dt and at dt/2
    /// are the same. Where both steps show the gap, only the better is recommended.
    #[test]
    fn two_designs_are_ordered_only_where_both_steps_order_them() {
        // Scores at dt and at dt/2; the uncertainty is their difference.
        let s = |design, at_dt: f64, at_half: f64| {
            let u = (at_dt - at_half).abs();
            let dt = DesignScores {
                design,
                meets: 1,
                share: 1.0,
                regret_p_ctrl: at_dt,
                regret_eps_omega: at_dt,
                cvar_eps_omega: 0.0,
                score: at_dt,
                uncertainty: Some(u),
                score_at_other_step: Some(at_half),
            };
            let half = DesignScores {
                score: at_half,
                score_at_other_step: Some(at_dt),
                ..dt
            };
            (dt, half)
        };
        let sets = |pairs: &[(DesignScores, DesignScores)]| {
            let dt: Vec<DesignScores> = pairs.iter().map(|p| p.0).collect();
            let half: Vec<DesignScores> = pairs.iter().map(|p| p.1).collect();
            let o = objective();
            (
                answer(&dt, &o).unwrap().recommended,
                answer(&half, &o).unwrap().recommended,
            )
        };
        // Design 0: 0.100 → 0.101 (u 0.001); design 1: 0.1045 → 0.1025 (u 0.002). Gap at dt
        // 0.0045 > 0.003; at dt/2 0.0015 < 0.003: unordered at both.
        let (at_dt, at_half) = sets(&[s(0, 0.100, 0.101), s(1, 0.1045, 0.1025)]);
        assert_eq!((at_dt.clone(), at_half), (vec![0, 1], vec![0, 1]));
        // Gaps 0.0045 and 0.0035 both past 0.003: the better alone, at both steps.
        let (at_dt, at_half) = sets(&[s(0, 0.100, 0.101), s(1, 0.1045, 0.1045 + 0.0)]);
        assert_eq!(
            (at_dt, at_half),
            (vec![0], vec![0]),
            "u1 = 0: combined 0.001"
        );
        let (at_dt, at_half) = sets(&[s(0, 0.100, 0.101), s(1, 0.1065, 0.1085)]);
        assert_eq!(
            (at_dt, at_half),
            (vec![0], vec![0]),
            "gaps 0.0065, 0.0075 > 0.003"
        );
    }

    #[test]
    fn plateaus_are_the_maximal_runs_along_each_axis() {
        // 4 × 3 grid (axis 0 slowest). Members: (1,0) (2,0) (3,0) along axis 0; (0,2) alone.
        let d = |i: usize, j: usize| i * 3 + j;
        let members = [d(1, 0), d(2, 0), d(3, 0), d(0, 2)];
        let p = plateaus(&members, &[4, 3], 2);
        assert_eq!(
            p,
            vec![Plateau {
                axis: 0,
                from: 1,
                to: 3,
                first_design: d(1, 0)
            }]
        );
        assert_eq!(plateaus(&members, &[4, 3], 1).len(), 2 + 4);
    }
}
