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

use serde::{Deserialize, Serialize};

use super::boundaries::BoundaryKind;
use super::horizon::Horizon;
use super::horizon::HorizonCost;
use super::outcome::HorizonOutcome;
use super::sweep::{Axis, PointRun, Sweep};
use crate::analysis::quadtree::{refine, FinePoint, MapGrid};
use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::validate::validate;
use fre_model::{predicates, settled, Params, Predicates, Regime, RegimeThresholds, SummaryRecord};

/// The most levels a map may be refined by: 2^8 = 256 fine steps per coarse step.
pub const MAX_LEVELS: u32 = 8;

/// A sweep's `refine` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RefineSpec {
    /// Levels below the coarse grid, 1..=[`MAX_LEVELS`].
    pub levels: u32,
    /// Every cell is split down to this level (0..=levels) whatever its corners say.
    pub min_level: u32,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an object {\"levels\": L, \"min_level\": M}"
)]
struct RefineFile {
    levels: u32,
    #[serde(default)]
    min_level: u32,
}

impl RefineSpec {
    /// The `refine` section `value`; Err names the field.
    pub fn parse(value: &serde_json::Value) -> Result<Self, String> {
        let f: RefineFile =
            serde_path_to_error::deserialize(value.clone()).map_err(|e| {
                match e.path().to_string().as_str() {
                    "." => format!("refine: {}", e.inner()),
                    path => format!("refine.{path}: {}", e.inner()),
                }
            })?;
        if !(1..=MAX_LEVELS).contains(&f.levels) {
            return Err(format!(
                "refine.levels: {} must lie in 1..={MAX_LEVELS} (each level halves the cells)",
                f.levels
            ));
        }
        if f.min_level > f.levels {
            return Err(format!(
                "refine.min_level: {} is above levels = {} (it is the level every cell is split \
                 down to)",
                f.min_level, f.levels
            ));
        }
        Ok(RefineSpec {
            levels: f.levels,
            min_level: f.min_level,
        })
    }
}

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

/// The values of `axis` with `2^levels − 1` evenly spaced values inserted between each pair of
/// neighbours (the coarse values kept exactly).
pub fn fine_axis(axis: &Axis, levels: u32) -> Axis {
    let step = 1usize << levels;
    let v = &axis.values;
    let mut values = Vec::with_capacity((v.len() - 1) * step + 1);
    for w in v.windows(2) {
        for t in 0..step {
            values.push(super::sweep::tidy(
                w[0] + (w[1] - w[0]) * t as f64 / step as f64,
            ));
        }
    }
    values.push(v[v.len() - 1]);
    Axis {
        values,
        ..axis.clone()
    }
}

/// `axes` with the map's two (`x`, `y`) at their finest resolution (`fine_axis`).
pub fn fine_axes(axes: &[Axis], (x, y): (usize, usize), levels: u32) -> Vec<Axis> {
    axes.iter()
        .enumerate()
        .map(|(k, a)| {
            if k == x || k == y {
                fine_axis(a, levels)
            } else {
                a.clone()
            }
        })
        .collect()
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
/// among the shards of a job array, `report::refine_shard_files`, and a merge's reads the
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

    #[test]
    fn a_fine_axis_keeps_the_coarse_values_and_spaces_the_new_ones_evenly() {
        let a = Axis {
            param: "tau0".into(),
            unit: "N m",
            values: vec![0.5, 1.0, 2.0],
        };
        let f = fine_axis(&a, 2);
        assert_eq!(
            f.values,
            vec![0.5, 0.625, 0.75, 0.875, 1.0, 1.25, 1.5, 1.75, 2.0]
        );
    }

    #[test]
    fn bad_refine_sections_name_the_field() {
        let bad = [
            (r#"{"levels": 0}"#, "refine.levels"),
            (r#"{"levels": 9}"#, "refine.levels"),
            (r#"{"levels": 2, "min_level": 3}"#, "refine.min_level"),
            (r#"{"levels": 2, "depth": 1}"#, "depth"),
            (r#"{"min_level": 1}"#, "levels"),
            (r#"{"levels": -1}"#, "refine.levels"),
        ];
        for (text, field) in bad {
            let e = RefineSpec::parse(&serde_json::from_str(text).unwrap()).unwrap_err();
            assert!(e.contains(field), "{text}: {e}");
        }
        let ok = RefineSpec::parse(&serde_json::json!({"levels": 3})).unwrap();
        assert_eq!((ok.levels, ok.min_level), (3, 0));
    }
}
