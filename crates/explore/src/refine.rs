//! Maps refined only where the regime changes (`sweep.refine: {"levels": L, "min_level": M}`):
//! the sweep's grid is the coarse grid of its map's two axes (`Sweep::map_axes`), and
//! `analysis::quadtree` splits every cell whose points differ in regime or in a boundary's
//! predicate (stalled, below the band, collapsed) down to L levels below it, every cell down to
//! M whatever it holds. Each round is one batched ensemble of the new points of every map (one
//! map per combination of the other axes, design axes included: each design's map is refined on
//! its own), run as the sweep runs its grid (`Sweep::run_points`: with the per-instance horizon
//! when the sweep has one), so every record is exactly the record of a direct run of its point.
//!
//! The products: the regime of every point of the finest grid (its own where it ran, its cell's
//! where its cell's perimeter agreed), the finest cells each boundary crosses (located to within
//! one finest cell along both axes, over the whole map) and the records of every run, named by
//! their axis values on the finest grid. `min_level = levels` runs the whole finest grid: the
//! reference the refinement is measured against (README).

use serde::Serialize;

use super::boundaries::BoundaryKind;
use super::horizon::Horizon;
use super::horizon::HorizonCost;
use super::outcome::HorizonOutcome;
use super::sweep::{PointRun, Sweep};
use crate::analysis::quadtree::{refine, FinePoint, MapGrid};
use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::validate::validate;
use fre_model::{predicates, settled, Params, Predicates, Regime, RegimeThresholds, SummaryRecord};

/// A point's class for the quadtree: its regime and the boundaries' predicates.
fn class_of(p: &Predicates) -> u16 {
    let regime = Regime::ALL
        .iter()
        .position(|&r| r == p.regime())
        .expect("a regime") as u16;
    BoundaryKind::ALL
        .iter()
        .enumerate()
        .fold(regime << BoundaryKind::ALL.len(), |c, (k, kind)| {
            c | (u16::from(kind.holds(p)) << k)
        })
}

/// The regime of a class.
fn regime_of(class: u16) -> Regime {
    Regime::ALL[(class >> BoundaryKind::ALL.len()) as usize]
}

/// One run of a refinement.
#[derive(Clone, Debug)]
pub struct RefinedRun {
    /// Its index in the finest grid (`RefinedStudy::fine`).
    pub index: usize,
    /// Its parameters, `t_end` its record's horizon.
    pub params: Params,
    pub record: SummaryRecord,
    pub predicates: Predicates,
    pub horizon: Option<Horizon>,
    /// Whether it settled by its horizon (`model::settled`).
    pub settled: bool,
    /// The round that ran it (0: the coarse grid).
    pub round: usize,
}

/// A finest cell a boundary crosses: its predicate differs between the cell's corners.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundaryCell {
    pub boundary: &'static str,
    /// The map it is on (`RefinedStudy::map_values`).
    pub map: usize,
    /// The fine indices of its low corner along the map's x and y axes.
    pub i: usize,
    pub j: usize,
}

/// What a refinement found.
pub struct RefinedStudy {
    /// The sweep at the finest resolution: the records' and the map's grid.
    pub fine: Sweep,
    /// The map's axes (x, y), positions in the sweep's axes.
    pub axes: (usize, usize),
    pub grid: MapGrid,
    /// Every run, in the finest grid's order.
    pub runs: Vec<RefinedRun>,
    /// Runs in each round.
    pub per_round: Vec<usize>,
    /// The regime of every point of the finest grid, in its order.
    pub regimes: Vec<Regime>,
    /// Whether each point of the finest grid ran (else its regime is its cell's).
    pub ran: Vec<bool>,
    pub boundary_cells: Vec<BoundaryCell>,
    /// What the runs cost, and what the finest grid would at a fixed horizon (the horizon's
    /// maximum where the sweep has one).
    pub cost: HorizonCost,
    pub full_grid_instance_steps: u64,
    /// With a per-instance horizon: the runs by stop and by horizon.
    pub horizon: Option<HorizonOutcome>,
    pub seconds: f64,
}

impl RefinedStudy {
    /// The fine-grid index of a map's point.
    pub fn fine_index(&self, p: FinePoint) -> usize {
        fine_index(&self.fine, self.axes, p)
    }

    /// The values of the axes other than the map's (in axis order) of map `map`.
    pub fn map_values(&self, map: usize) -> Vec<(&str, f64)> {
        let idx = self
            .fine
            .indices(self.fine_index(FinePoint { map, i: 0, j: 0 }));
        other_axes(&self.fine, self.axes)
            .map(|k| {
                (
                    self.fine.axes[k].param.as_str(),
                    self.fine.axes[k].values[idx[k]],
                )
            })
            .collect()
    }

    /// The map whose other axes sit at `slice` (the index of every axis of the coarse sweep).
    pub fn map_at(&self, slice: &[usize]) -> usize {
        other_axes(&self.fine, self.axes)
            .fold(0, |m, k| m * self.fine.axes[k].values.len() + slice[k])
    }
}

/// The axes other than the map's, in order.
fn other_axes(sweep: &Sweep, (x, y): (usize, usize)) -> impl Iterator<Item = usize> {
    (0..sweep.axes.len()).filter(move |&k| k != x && k != y)
}

fn fine_index(fine: &Sweep, (x, y): (usize, usize), p: FinePoint) -> usize {
    let mut idx = vec![0; fine.axes.len()];
    let mut m = p.map;
    for k in other_axes(fine, (x, y))
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
    {
        let n = fine.axes[k].values.len();
        idx[k] = m % n;
        m /= n;
    }
    idx[x] = p.i;
    idx[y] = p.j;
    fine.index_of(&idx)
}

/// Errors of a refinement: the backend's, or a point of the finest grid that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error("refine: the point {point} of the finest grid cannot be simulated: {message}")]
    Point { point: String, message: String },
    /// A round's records could not be had (a shard's part missing or foreign, a file error).
    #[error("refine round {round}: {message}")]
    Round { round: usize, message: String },
}

/// What a round's runner gives back: each point's record (with its horizon where the sweep
/// has one), in the order given, and what they cost.
pub type RoundRecords = (Vec<PointRun>, HorizonCost);

/// Runs a round's points on `backend`, as the sweep runs its grid (`Sweep::run_points`):
/// the runner of a refinement run whole in one process. `on_round(round, points)` is told of
/// each round before it runs.
pub fn on_backend<'a>(
    sweep: &'a Sweep,
    thresholds: &'a RegimeThresholds,
    backend: &'a Backend,
    mut on_round: impl FnMut(usize, usize) + 'a,
) -> impl FnMut(usize, &[usize], &[Params]) -> Result<RoundRecords, RefineError> + 'a {
    move |round, _indices, params| {
        on_round(round, params.len());
        Ok(sweep.run_points(params, thresholds, backend)?)
    }
}

/// Refines the maps of `sweep` (which must have a `refine` section);
/// `run_round(round, indices, params)` runs the points of each round, named by their indices
/// in the finest grid ([`on_backend`] on one machine; a shard's runner shares each round out
/// among the shards of a job array, `store::refine_shard_files`, and a merge's reads the
/// shards' records back). Every runner gives the same records, so the refinement, which
/// depends only on them, is the same whichever ran it.
pub fn run_refined(
    sweep: &Sweep,
    thresholds: &RegimeThresholds,
    mut run_round: impl FnMut(usize, &[usize], &[Params]) -> Result<RoundRecords, RefineError>,
) -> Result<RefinedStudy, RefineError> {
    let spec = sweep
        .refine
        .as_ref()
        .expect("a sweep with a refine section");
    let axes = sweep.map_axes().expect("checked by Sweep::from_scenario");
    let t0 = std::time::Instant::now();
    let fine = sweep.fine();
    let grid = MapGrid {
        nx: sweep.axes[axes.0].values.len(),
        ny: sweep.axes[axes.1].values.len(),
        levels: spec.levels,
        min_level: spec.min_level,
        maps: other_axes(sweep, axes)
            .map(|k| sweep.axes[k].values.len())
            .product(),
    };
    let mut runs: Vec<RefinedRun> = Vec::new();
    let mut cost = HorizonCost::default();
    let refinement = refine(grid, |points| {
        let indices: Vec<usize> = points.iter().map(|&p| fine_index(&fine, axes, p)).collect();
        let params: Vec<Params> = indices.iter().map(|&i| fine.point(i)).collect();
        for (&i, p) in indices.iter().zip(&params) {
            validate(p).map_err(|e| RefineError::Point {
                point: fine.describe(i),
                message: e.to_string(),
            })?;
        }
        let (ran, c) = run_round(cost.rounds, &indices, &params)?;
        if ran.len() != params.len() {
            return Err(RefineError::Round {
                round: cost.rounds,
                message: format!("{} records for {} points", ran.len(), params.len()),
            });
        }
        cost.rounds += 1;
        cost.runs += c.runs;
        cost.instance_steps += c.instance_steps;
        let round = cost.rounds - 1;
        let mut classes = Vec::with_capacity(points.len());
        for ((index, mut params), (record, horizon)) in indices.into_iter().zip(params).zip(ran) {
            // Each record is of its own horizon: the classifier reads it from `t_end`.
            if let Some((t_end, _)) = horizon {
                params.t_end = t_end;
            }
            let predicates = predicates(&record, &params, thresholds);
            classes.push(class_of(&predicates));
            runs.push(RefinedRun {
                index,
                settled: settled(&record, &params, thresholds),
                params,
                record,
                predicates,
                horizon,
                round,
            });
        }
        Ok::<_, RefineError>(classes)
    })?;
    // The finest grid's regimes and run flags, in its own order.
    let mut regimes = vec![Regime::Invalid; fine.len()];
    let mut ran = vec![false; fine.len()];
    for map in 0..grid.maps {
        for i in 0..grid.fine_nx() {
            for j in 0..grid.fine_ny() {
                let p = FinePoint { map, i, j };
                let k = fine_index(&fine, axes, p);
                regimes[k] = regime_of(refinement.classes[grid.flat(p)]);
                ran[k] = refinement.ran[grid.flat(p)];
            }
        }
    }
    runs.sort_by_key(|r| r.index);
    let run_at = |p: FinePoint| {
        let k = fine_index(&fine, axes, p);
        &runs[runs
            .binary_search_by_key(&k, |r| r.index)
            .expect("a corner ran")]
        .predicates
    };
    let mut boundary_cells = Vec::new();
    for leaf in refinement.leaves.iter().filter(|l| l.size == 1) {
        let corners = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(di, dj)| {
            run_at(FinePoint {
                map: leaf.map,
                i: leaf.i + di,
                j: leaf.j + dj,
            })
        });
        for kind in BoundaryKind::ALL {
            if corners
                .iter()
                .any(|c| kind.holds(c) != kind.holds(corners[0]))
            {
                boundary_cells.push(BoundaryCell {
                    boundary: kind.name(),
                    map: leaf.map,
                    i: leaf.i,
                    j: leaf.j,
                });
            }
        }
    }
    boundary_cells
        .sort_by(|a, b| (a.boundary, a.map, a.i, a.j).cmp(&(b.boundary, b.map, b.i, b.j)));
    let full_grid_instance_steps = (0..fine.len())
        .map(|i| {
            let p = fine.point(i);
            match &sweep.horizon {
                Some(h) => Params {
                    t_end: h.max_s,
                    ..p
                }
                .n_steps() as u64,
                None => p.n_steps() as u64,
            }
        })
        .sum();
    let horizon = sweep.horizon.as_ref().map(|spec| {
        let mut h = HorizonOutcome {
            cost,
            // The points run, each run once to the maximum (as a grid's outcome counts it).
            fixed_at_max_instance_steps: runs
                .iter()
                .map(|r| {
                    Params {
                        t_end: spec.max_s,
                        ..r.params.clone()
                    }
                    .n_steps() as u64
                })
                .sum(),
            ..Default::default()
        };
        h.count(runs.iter().filter_map(|r| r.horizon.as_ref()));
        h
    });
    Ok(RefinedStudy {
        axes,
        horizon,
        grid,
        per_round: refinement.per_round,
        runs,
        regimes,
        ran,
        boundary_cells,
        cost,
        full_grid_instance_steps,
        seconds: t0.elapsed().as_secs_f64(),
        fine,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_class_keeps_the_regime_and_every_boundary_predicate() {
        let base = Predicates {
            non_finite: false,
            collapsed: false,
            stalled: false,
            transient: false,
            oscillating: false,
            above_band: false,
            below_band: false,
        };
        let variants = [
            base,
            Predicates {
                below_band: true,
                ..base
            },
            Predicates {
                stalled: true,
                ..base
            },
            Predicates {
                stalled: true,
                below_band: true,
                ..base
            },
            Predicates {
                collapsed: true,
                stalled: true,
                ..base
            },
            Predicates {
                non_finite: true,
                ..base
            },
        ];
        for (a, pa) in variants.iter().enumerate() {
            assert_eq!(regime_of(class_of(pa)), pa.regime());
            for (b, pb) in variants.iter().enumerate() {
                assert_eq!(class_of(pa) == class_of(pb), a == b, "{pa:?} vs {pb:?}");
            }
        }
    }
}
