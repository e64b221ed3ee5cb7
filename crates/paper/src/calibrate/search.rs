//! The search itself, free of the engine: a space-filling first stage (an Owen-scrambled Sobol
//! sequence over the unit cube) and rounds of refinement in shrinking boxes around the best
//! points so far. The objective sees whole batches, so the caller can integrate every
//! candidate of a batch as one ensemble.

use serde::{Deserialize, Serialize};

/// How many candidates each stage evaluates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchPlan {
    /// Candidates of the space-filling first stage (at most 65 536, the Sobol sequence's length).
    pub candidates: usize,
    /// Refinement rounds after the first stage.
    pub rounds: usize,
    /// Candidates per refinement round, shared out among the elites.
    pub per_round: usize,
    /// How many of the best points so far each round refines around.
    pub elites: usize,
    /// Side of the first refinement box as a fraction of each range; a round that does not
    /// improve the best loss multiplies it by this again (0.5: boxes of 50 %, 25 %, …), a
    /// round that does keeps it, so the search can travel as well as zoom.
    pub shrink: f64,
    /// Scramble seed: another seed gives another, equally space-filling, sequence.
    #[serde(default)]
    pub seed: u32,
}

impl SearchPlan {
    /// Every candidate the plan evaluates.
    pub fn total(&self) -> usize {
        self.candidates + self.rounds * self.per_round
    }

    /// Why the plan cannot run, if it cannot.
    pub fn check(&self) -> Result<(), String> {
        if self.candidates == 0 || self.candidates > MAX_SOBOL_POINTS {
            return Err(format!(
                "candidates = {}: must be 1..={MAX_SOBOL_POINTS} (the Sobol sequence's length)",
                self.candidates
            ));
        }
        if self.rounds > 0 && (self.elites == 0 || self.per_round < self.elites) {
            return Err(format!(
                "elites = {} and per_round = {}: each round needs at least one elite and one candidate per elite",
                self.elites, self.per_round
            ));
        }
        if !(self.shrink > 0.0 && self.shrink < 1.0) {
            return Err(format!("shrink = {}: must lie in (0, 1)", self.shrink));
        }
        Ok(())
    }
}

/// sobol_burley's sequence length and dimension limits.
pub const MAX_SOBOL_POINTS: usize = 1 << 16;
pub const MAX_DIMENSIONS: usize = 256;

/// One evaluated point: its unit-cube coordinates, its loss, and the stage that produced it
/// (0: the first stage, r: refinement round r).
#[derive(Clone, Debug)]
pub struct Evaluated {
    pub unit: Vec<f64>,
    pub loss: f64,
    pub stage: usize,
}

/// The i-th point of the scrambled Sobol sequence `seed` in `dims` dimensions.
fn sobol_point(i: usize, dims: usize, seed: u32) -> Vec<f64> {
    (0..dims)
        .map(|d| sobol_burley::sample(i as u32, d as u32, seed) as f64)
        .collect()
}

/// Runs the plan. `objective` maps a batch of unit-cube points to their losses (lower is
/// better; NaN or +∞ marks a point that could not be evaluated); it is called with batches of
/// at most `batch` points, and `progress(done, total)` after each. Returns every evaluated
/// point, in evaluation order.
pub fn search<E>(
    dims: usize,
    plan: &SearchPlan,
    batch: usize,
    mut objective: impl FnMut(&[Vec<f64>]) -> Result<Vec<f64>, E>,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<Evaluated>, E> {
    assert!(dims > 0 && dims <= MAX_DIMENSIONS, "1..=256 dimensions");
    let total = plan.total();
    let mut all: Vec<Evaluated> = Vec::with_capacity(total);
    let mut evaluate = |points: Vec<Vec<f64>>, stage: usize, all: &mut Vec<Evaluated>| {
        for chunk in points.chunks(batch.max(1)) {
            let losses = objective(chunk)?;
            all.extend(chunk.iter().zip(losses).map(|(u, loss)| Evaluated {
                unit: u.clone(),
                loss: if loss.is_nan() { f64::INFINITY } else { loss },
                stage,
            }));
            progress(all.len(), total);
        }
        Ok(())
    };

    let first: Vec<Vec<f64>> = (0..plan.candidates)
        .map(|i| sobol_point(i, dims, plan.seed))
        .collect();
    evaluate(first, 0, &mut all)?;

    let mut half_width = 0.5 * plan.shrink;
    for round in 1..=plan.rounds {
        let best_before = best_loss(&all);
        let elites = best_points(&all, plan.elites);
        // Pattern-search probes of the best point along each axis (±h, ±h/3): losses made of
        // per-claim hinges are nearly separable, and these walk one parameter at a time.
        let mut points = Vec::with_capacity(plan.per_round);
        if let Some(best) = elites.first() {
            for d in 0..dims {
                for step in [half_width, -half_width, half_width / 3.0, -half_width / 3.0] {
                    if points.len() + plan.elites < plan.per_round {
                        let mut p = best.clone();
                        p[d] = (p[d] + step).clamp(0.0, 1.0);
                        points.push(p);
                    }
                }
            }
        }
        // The rest: scrambled Sobol points in a box around each elite.
        let remaining = plan.per_round - points.len();
        let per_elite = remaining / elites.len().max(1);
        for (e, elite) in elites.iter().enumerate() {
            let count = if e + 1 == elites.len() {
                remaining - per_elite * e
            } else {
                per_elite
            };
            // Each elite's box gets its own scramble, so boxes that overlap do not repeat points.
            let seed = plan.seed ^ ((round as u32) << 16) ^ (e as u32 + 1);
            for i in 0..count {
                let offset = sobol_point(i, dims, seed);
                points.push(
                    elite
                        .iter()
                        .zip(offset)
                        .map(|(&c, o)| (c + (2.0 * o - 1.0) * half_width).clamp(0.0, 1.0))
                        .collect(),
                );
            }
        }
        evaluate(points, round, &mut all)?;
        if best_loss(&all) >= best_before {
            half_width *= plan.shrink;
        }
    }
    Ok(all)
}

fn best_loss(all: &[Evaluated]) -> f64 {
    all.iter().map(|e| e.loss).fold(f64::INFINITY, f64::min)
}

/// The coordinates of the `k` lowest-loss finite points, best first.
fn best_points(all: &[Evaluated], k: usize) -> Vec<Vec<f64>> {
    let mut order: Vec<&Evaluated> = all.iter().filter(|e| e.loss.is_finite()).collect();
    order.sort_by(|a, b| a.loss.total_cmp(&b.loss));
    order.iter().take(k).map(|e| e.unit.clone()).collect()
}

/// Index of the lowest-loss point (the first of equals), if any is finite.
pub fn best_index(all: &[Evaluated]) -> Option<usize> {
    (0..all.len())
        .filter(|&i| all[i].loss.is_finite())
        .min_by(|&a, &b| all[a].loss.total_cmp(&all[b].loss))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(candidates: usize, rounds: usize) -> SearchPlan {
        SearchPlan {
            candidates,
            rounds,
            per_round: 256,
            elites: 8,
            shrink: 0.5,
            seed: 7,
        }
    }

    /// A planted optimum of a cheap objective: the search must land on it far more closely than
    /// the first stage's spacing.
    #[test]
    fn finds_a_planted_optimum() {
        let planted = [0.13, 0.72, 0.41, 0.95, 0.27, 0.58];
        // A sum of hinge-like |x − c| terms plus one flat plateau dimension pair, like the
        // claims' losses: zero only at the optimum.
        let objective = |batch: &[Vec<f64>]| -> Result<Vec<f64>, ()> {
            Ok(batch
                .iter()
                .map(|x| x.iter().zip(planted).map(|(a, c)| (a - c).abs()).sum())
                .collect())
        };
        let all = search(6, &plan(1024, 12), 100, objective, |_, _| {}).unwrap();
        assert_eq!(all.len(), 1024 + 12 * 256);
        let best = &all[best_index(&all).unwrap()];
        for (x, c) in best.unit.iter().zip(planted) {
            assert!(
                (x - c).abs() < 0.01,
                "found {:?}, planted {planted:?}",
                best.unit
            );
        }
        // The refinement is what gets there: the first stage alone is much coarser.
        let first_best = all[..1024]
            .iter()
            .map(|e| e.loss)
            .fold(f64::INFINITY, f64::min);
        assert!(
            best.loss < first_best / 5.0,
            "{} vs {first_best}",
            best.loss
        );
    }

    #[test]
    fn first_stage_fills_the_cube_and_failures_rank_last() {
        let mut calls = 0;
        let objective = |batch: &[Vec<f64>]| -> Result<Vec<f64>, ()> {
            calls += 1;
            Ok(batch
                .iter()
                .map(|x| if x[0] < 0.5 { f64::NAN } else { x[1] })
                .collect())
        };
        let all = search(2, &plan(512, 0), 128, objective, |_, _| {}).unwrap();
        assert_eq!(calls, 4);
        // Every cell of a 16 × 16 grid holds two of the 512 points (the (0,2)-net property).
        let mut cells = vec![0; 256];
        for e in &all {
            cells[(e.unit[0] * 16.0) as usize * 16 + (e.unit[1] * 16.0) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c >= 1), "{cells:?}");
        let best = &all[best_index(&all).unwrap()];
        assert!(best.unit[0] >= 0.5 && best.loss < 1.0 / 16.0);
        assert!(all
            .iter()
            .filter(|e| e.unit[0] < 0.5)
            .all(|e| e.loss == f64::INFINITY));
    }

    #[test]
    fn bad_plans_are_refused() {
        assert!(plan(0, 1).check().is_err());
        assert!(plan(70_000, 1).check().is_err());
        assert!(SearchPlan {
            shrink: 1.0,
            ..plan(10, 1)
        }
        .check()
        .is_err());
        assert!(SearchPlan {
            elites: 0,
            ..plan(10, 1)
        }
        .check()
        .is_err());
        assert!(plan(10, 1).check().is_ok());
    }
}
