//! Design under varying operating conditions: a grid split into design points d (the gains a
//! designer picks) and condition points c (source temperature, load: what the design must
//! survive). Every cell (d, c) is one run, feasible or not, with its (effort, ε_ω): the effort
//! is E_ctrl or P_ctrl (`pareto::Effort`).
//!
//! - **Knee per condition**: the knee of the Pareto front of the feasible designs at c.
//! - **Envelope**: the conditions where at least one design is feasible. A condition outside
//!   it defeats every design, so it says nothing about which design to pick.
//! - **Robust scores** of a design feasible somewhere: its share of the envelope where it is
//!   feasible (higher is better), its worst ε_ω and its mean effort over the conditions where it
//!   is feasible (both lower is better). A design feasible nowhere has no scores.
//! - **Robust front**: the designs no other design beats in all three scores (no worse in each,
//!   strictly better in one); exact duplicates all stay.
//! - **Robust knee**: among the designs whose share is within `share_tolerance` of the best
//!   share, the knee (`pareto::knee`) of the (mean effort, worst ε_ω) front.
//! - **What one design costs**: at the conditions where the robust knee is feasible, its
//!   effort and ε_ω against those of each condition's own knee (the design a designer would
//!   pick knowing the condition exactly).

use serde::Serialize;

use super::pareto::knee_verdict;
use super::pareto::{knee, pareto_front, FrontPoint};

/// The cells of a design × condition grid, as the analysis reads them.
pub struct Cells<'a> {
    pub designs: usize,
    pub conditions: usize,
    /// The grid index of cell (design, condition).
    pub index: &'a dyn Fn(usize, usize) -> usize,
    /// Per grid index: feasible, and (effort, ε_ω: E_ctrl or P_ctrl, `pareto::Effort`).
    pub feasible: &'a dyn Fn(usize) -> bool,
    pub objectives: &'a [(f64, f64)],
}

/// The knee of one condition's feasible designs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionKnee {
    pub condition: usize,
    /// Designs feasible at this condition.
    pub feasible_designs: usize,
    pub front_size: usize,
    /// The knee, indexed by grid index; `None` when no design is feasible here.
    pub knee: Option<FrontPoint>,
    /// Whether the knee stands out (`decision::knee_verdict`), its distance from the chord,
    /// and how many points tie as the farthest.
    pub distinct: bool,
    pub distance: f64,
    pub ties: usize,
}

/// The robust scores of one design (feasible at one condition at least).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignScore {
    pub design: usize,
    /// Conditions where the design is feasible.
    pub feasible_conditions: usize,
    /// feasible_conditions / envelope size.
    pub share: f64,
    /// Worst (largest) ε_ω over the conditions where it is feasible, rad/s.
    pub worst_eps_omega: f64,
    /// Mean effort over the same conditions (E_ctrl, J, or P_ctrl, W: the study's
    /// [`Effort`](super::pareto::Effort)).
    #[serde(rename = "mean_e_ctrl")]
    pub mean_effort: f64,
}

/// The robust knee against the per-condition knees, over the conditions where it is feasible.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KneeCost {
    pub conditions: usize,
    /// At how many of them the robust knee is that condition's knee.
    pub same_design: usize,
    /// Mean of (robust knee − condition's knee) in effort (J or W), and in ε_ω, rad/s.
    #[serde(rename = "mean_extra_e_ctrl")]
    pub mean_extra_effort: f64,
    pub mean_extra_eps_omega: f64,
    /// The largest extra ε_ω, rad/s.
    pub max_extra_eps_omega: f64,
}

/// Everything the robust analysis finds.
#[derive(Clone, Debug, Serialize)]
pub struct Robust {
    pub per_condition: Vec<ConditionKnee>,
    /// Conditions in the envelope.
    pub envelope: usize,
    pub conditions: usize,
    pub designs: usize,
    /// The scores of every design feasible somewhere, by design index.
    pub scores: Vec<DesignScore>,
    /// The robust front: positions in `scores`, by decreasing share.
    pub front: Vec<usize>,
    pub best_share: f64,
    pub share_tolerance: f64,
    /// The robust knee: a position in `scores`.
    pub knee: Option<usize>,
    /// Whether the robust knee stands out on its front, or the front is the set to choose
    /// from (`decision::knee_verdict`).
    pub knee_verdict: Option<super::pareto::KneeVerdict>,
    pub knee_cost: Option<KneeCost>,
}

impl Robust {
    pub fn knee_score(&self) -> Option<&DesignScore> {
        self.knee.map(|k| &self.scores[k])
    }
}

/// Whether a beats b in the robust scores: no worse in all three, strictly better in one.
pub fn dominates(a: &DesignScore, b: &DesignScore) -> bool {
    let no_worse = a.share >= b.share
        && a.worst_eps_omega <= b.worst_eps_omega
        && a.mean_effort <= b.mean_effort;
    let better =
        a.share > b.share || a.worst_eps_omega < b.worst_eps_omega || a.mean_effort < b.mean_effort;
    no_worse && better
}

/// The non-dominated positions of `scores`, by decreasing share (then worst ε_ω, mean effort).
///
/// After sorting so, every dominator of a score comes before it, and a score dominated by a
/// dominated one is dominated by that one's dominator too: comparing each score with the front
/// so far is exact, at O(n · front) instead of O(n²).
pub fn robust_front(scores: &[DesignScore]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (&scores[i], &scores[j]);
        b.share
            .total_cmp(&a.share)
            .then(a.worst_eps_omega.total_cmp(&b.worst_eps_omega))
            .then(a.mean_effort.total_cmp(&b.mean_effort))
            .then(a.design.cmp(&b.design))
    });
    let mut front: Vec<usize> = Vec::new();
    for i in order {
        if !front.iter().any(|&f| dominates(&scores[f], &scores[i])) {
            front.push(i);
        }
    }
    front
}

/// Runs the whole analysis over `cells`.
pub fn analyse(cells: &Cells<'_>, share_tolerance: f64) -> Robust {
    let mut per_condition = Vec::with_capacity(cells.conditions);
    for c in 0..cells.conditions {
        let points: Vec<FrontPoint> = (0..cells.designs)
            .map(|d| (cells.index)(d, c))
            .filter(|&i| (cells.feasible)(i))
            .map(|i| FrontPoint {
                index: i,
                effort: cells.objectives[i].0,
                eps_omega: cells.objectives[i].1,
            })
            .collect();
        let front = pareto_front(&points);
        let verdict = knee_verdict(&front);
        per_condition.push(ConditionKnee {
            condition: c,
            feasible_designs: points.len(),
            front_size: front.len(),
            knee: knee(&front),
            distinct: verdict.as_ref().is_some_and(|v| v.distinct),
            distance: verdict.as_ref().map_or(0.0, |v| v.distance),
            ties: verdict.as_ref().map_or(0, |v| v.farthest.len()),
        });
    }
    let envelope = per_condition
        .iter()
        .filter(|k: &&ConditionKnee| k.feasible_designs > 0)
        .count();
    let mut scores = Vec::new();
    for d in 0..cells.designs {
        let (mut n, mut worst, mut sum_e) = (0usize, f64::NEG_INFINITY, 0.0);
        for c in 0..cells.conditions {
            let i = (cells.index)(d, c);
            if (cells.feasible)(i) {
                n += 1;
                worst = worst.max(cells.objectives[i].1);
                sum_e += cells.objectives[i].0;
            }
        }
        if n > 0 {
            scores.push(DesignScore {
                design: d,
                feasible_conditions: n,
                share: n as f64 / envelope as f64,
                worst_eps_omega: worst,
                mean_effort: sum_e / n as f64,
            });
        }
    }
    let front = robust_front(&scores);
    let best_share = scores.iter().map(|s| s.share).fold(0.0, f64::max);
    // The knee among the near-best-share designs, on (mean effort, worst ε_ω).
    let near_best: Vec<FrontPoint> = scores
        .iter()
        .enumerate()
        .filter(|(_, s)| s.share >= best_share - share_tolerance)
        .map(|(k, s)| FrontPoint {
            index: k,
            effort: s.mean_effort,
            eps_omega: s.worst_eps_omega,
        })
        .collect();
    let near_front = pareto_front(&near_best);
    let knee = knee(&near_front).map(|p| p.index);
    let knee_verdict = knee_verdict(&near_front);
    let knee_cost = knee.map(|k| {
        let d = scores[k].design;
        let (mut n, mut same, mut de, mut deps, mut max_eps) = (0, 0, 0.0, 0.0, f64::NEG_INFINITY);
        for ck in &per_condition {
            let i = (cells.index)(d, ck.condition);
            let (Some(best), true) = (ck.knee, (cells.feasible)(i)) else {
                continue;
            };
            n += 1;
            same += (best.index == i) as usize;
            de += cells.objectives[i].0 - best.effort;
            let e = cells.objectives[i].1 - best.eps_omega;
            deps += e;
            max_eps = f64::max(max_eps, e);
        }
        KneeCost {
            conditions: n,
            same_design: same,
            mean_extra_effort: de / n.max(1) as f64,
            mean_extra_eps_omega: deps / n.max(1) as f64,
            max_extra_eps_omega: max_eps,
        }
    });
    Robust {
        per_condition,
        envelope,
        conditions: cells.conditions,
        designs: cells.designs,
        scores,
        front,
        best_share,
        share_tolerance,
        knee,
        knee_verdict,
        knee_cost,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(design: usize, share: f64, worst: f64, mean: f64) -> DesignScore {
        DesignScore {
            design,
            feasible_conditions: 1,
            share,
            worst_eps_omega: worst,
            mean_effort: mean,
        }
    }

    #[test]
    fn the_robust_front_equals_brute_force_dominance() {
        // A pseudo-random cloud with ties and duplicates.
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % 7) as f64
        };
        let scores: Vec<DesignScore> = (0..300)
            .map(|d| score(d, next() / 6.0, next(), next()))
            .collect();
        let mut fast = robust_front(&scores);
        fast.sort_unstable();
        let brute: Vec<usize> = (0..scores.len())
            .filter(|&i| !scores.iter().any(|o| dominates(o, &scores[i])))
            .collect();
        assert_eq!(fast, brute);
    }

    #[test]
    fn dominance_needs_one_strict_improvement() {
        let a = score(0, 0.5, 1.0, 1.0);
        assert!(!dominates(&a, &a));
        assert!(dominates(&score(1, 0.6, 1.0, 1.0), &a));
        assert!(!dominates(&score(1, 0.6, 1.1, 1.0), &a));
        // Each objective alone is enough when the others tie.
        assert!(dominates(&score(1, 0.5, 0.9, 1.0), &a));
        assert!(dominates(&score(1, 0.5, 1.0, 0.9), &a));
        assert!(!dominates(&score(1, 0.5, 0.9, 1.1), &a));
    }
}
