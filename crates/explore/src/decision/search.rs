//! The decision's pattern search past the grid (its stage 5, the scenario's `refine` key or
//! `fre sweep --refine`): from the recommendation, probe ± a step along each design axis, off
//! the grid and past its ends within the parameter table's bounds. It is not the map's quadtree
//! refinement (`explore::refine`) nor a boundary's bisection (`analysis::boundary`).

use super::scores::{DesignScores, Objective};
use super::types::{DesignEntry, PatternSearch, StageCost};
use crate::axis::AxisValues;
use crate::backend::BackendError;
use crate::sweep::Sweep;
use fre_model::params::param_spec;
use fre_model::validate;

/// Whether candidate `a` beats the current point `b` by the answer's own rule: a design
/// competes when its share is within the share tolerance of the best share seen (`best_share`:
/// the grid's, raised by any candidate), and among those that compete the least score wins.
fn better(a: &DesignScores, b: &DesignScores, best_share: f64, o: &Objective) -> bool {
    let competes = |s: &DesignScores| s.share >= best_share - o.share_tolerance;
    competes(a) && (!competes(b) || a.score < b.score - 1e-12)
}

/// What the search looks for: `rounds` at most, by the answer's `objective`, against the
/// grid's best share.
pub struct SearchGoal<'a> {
    pub rounds: usize,
    pub objective: &'a Objective,
    pub best_share: f64,
}

/// Scores candidate designs (their design-axis values) at every envelope condition, as one
/// ensemble, counting the runs into the stage's cost.
pub type Evaluate<'a> =
    dyn FnMut(&[Vec<f64>], &mut StageCost) -> Result<Vec<DesignScores>, BackendError> + 'a;

/// The pattern search: from `start`, probe ± the step along each design axis
/// (one ensemble per round), move to the best probe that beats the current point ([`better`]:
/// the answer's own rule, so that the search never trades score for share within the
/// tolerance, nor drifts out of it), else halve
/// the step; stop after `rounds`, or when the step is below 1/8 of the grid's, or when no probe
/// is valid. The axes extend past the grid's ends up to the parameter table's bounds (and
/// `validate`).
pub fn pattern_search(
    sweep: &Sweep,
    design_axes: &[usize],
    start: &DesignEntry,
    goal: &SearchGoal<'_>,
    eval: &mut Evaluate<'_>,
    cost: &mut StageCost,
) -> Result<PatternSearch, BackendError> {
    let (rounds, objective, grid_best_share) = (goal.rounds, goal.objective, goal.best_share);
    let names: Vec<&str> = design_axes
        .iter()
        .map(|&k| sweep.axes[k].param.as_str())
        .collect();
    let grid_step: Vec<f64> = design_axes
        .iter()
        .map(|&k| {
            let v = &sweep.axes[k].values;
            v.windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .filter(|d| *d > 0.0)
                .fold(f64::INFINITY, f64::min)
        })
        // An axis of one value has no spacing to search by (a step of one unit would be a
        // guess, ±1 m² of a_vane): it is held where the grid has it.
        .map(|s| if s.is_finite() { s } else { 0.0 })
        .collect();
    let mut step = grid_step.clone();
    let mut at: Vec<f64> = names
        .iter()
        .map(|n| start.values.get(n).expect("a design axis"))
        .collect();
    let mut best = start.scores;
    let mut best_share = grid_best_share.max(best.share);
    let (mut done, mut candidates) = (0, 0);
    let mut interior = false;
    let mut stopped = format!("{rounds} rounds");
    let valid = |x: &[f64]| {
        let mut p = sweep.base.clone();
        for (n, &v) in names.iter().zip(x) {
            if p.set_numeric(n, v).is_err() {
                return false;
            }
            if param_spec(n).is_some_and(|s| s.bound.check(v).is_err()) {
                return false;
            }
        }
        validate(&p).is_ok()
    };
    while done < rounds {
        let mut probes = Vec::new();
        let mut blocked = Vec::new();
        for k in (0..names.len()).filter(|&k| grid_step[k] > 0.0) {
            for sign in [-1.0, 1.0] {
                let mut x = at.clone();
                x[k] += sign * step[k];
                if valid(&x) {
                    probes.push(x);
                } else {
                    blocked.push(format!("{} = {} is outside its range", names[k], x[k]));
                }
            }
        }
        if probes.is_empty() {
            stopped = "no valid probe".into();
            break;
        }
        candidates += probes.len();
        let s = eval(&probes, cost)?;
        done += 1;
        best_share = s.iter().map(|x| x.share).fold(best_share, f64::max);
        let winner = (0..probes.len())
            .filter(|&i| better(&s[i], &best, best_share, objective))
            .min_by(|&i, &j| s[i].score.total_cmp(&s[j].score));
        match winner {
            Some(i) => {
                at = probes[i].clone();
                best = s[i];
            }
            None if blocked.is_empty() => {
                if step.iter().zip(&grid_step).all(|(s, g)| *s <= g / 8.0) {
                    interior = true;
                    stopped = "interior: every probe around it is worse".into();
                    break;
                }
                step.iter_mut().for_each(|s| *s /= 2.0);
            }
            None => {
                if step.iter().zip(&grid_step).all(|(s, g)| *s <= g / 8.0) {
                    stopped = format!("range end: {}", blocked.join("; "));
                    break;
                }
                step.iter_mut().for_each(|s| *s /= 2.0);
            }
        }
    }
    let to = AxisValues(names.iter().map(|n| n.to_string()).zip(at).collect());
    Ok(PatternSearch {
        rounds: done,
        candidates,
        // Over the design axes, as `to` (the values beyond them are the base's, unrefined).
        from: AxisValues(
            names
                .iter()
                .map(|n| (n.to_string(), start.values.get(n).expect("a design axis")))
                .collect(),
        ),
        to,
        from_scores: start.scores,
        to_scores: best,
        interior,
        stopped,
    })
}
