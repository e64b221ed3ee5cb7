//! The boundaries of a sweep, each on its own predicate (`model::regime`'s `Predicates`, not the
//! regime, whose priority would hide one predicate behind another): bracketed between grid cells
//! where the predicate differs, refined by batched bisection, and set beside the analytic
//! conditions evaluated from the same parameters.
//!
//! - **stall** (`stalled`), searched along `tau0` at every value of `t_source` (or once, when
//!   `t_source` is not swept), beside condition (40);
//! - **underspeed** (`below_band`: the run settles below ω_target − speed_band), along `tau0`
//!   like stall, beside the steady-state condition of Section 9.1; the speed term of the
//!   governor is proportional, so the simulated onset sits below 9.1's load, where the EM layer
//!   would have to be at its cap exactly at ω_target;
//! - **collapse** (`collapsed`), along `t_source` at every value of `tau0`, beside the settled
//!   walls reaching t_min.
//!
//! Other axes stay at the slice. Where a predicate changes more than once along a column, every
//! crossing is located and refined, not only the first: `crossing` numbers them from the low
//! end and `entering` says in which direction the predicate changes.

use serde::Serialize;

use super::axis::Role;
use super::sweep::Sweep;
use crate::analysis::boundary::{bisect_batched, transitions, Bracket};
use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::analytic::{collapse_source_temperature, stall_load, steady_state_load};
use fre_model::{predicates, Params, Predicates, RegimeThresholds};

/// One located and refined boundary crossing.
#[derive(Clone, Debug, Serialize)]
pub struct BoundaryPoint {
    /// The value of the other axis (t_source for stall and underspeed, tau0 for collapse), or
    /// `None` when that axis is not swept.
    pub across: Option<f64>,
    /// Which crossing of its column this is, from the low end of the searched axis (0 = first).
    pub crossing: usize,
    /// Crossings in this column.
    pub crossings: usize,
    /// Whether the predicate holds above the crossing (the searched value increasing).
    pub entering: bool,
    /// The bracketing grid values.
    pub grid_lo: f64,
    pub grid_hi: f64,
    /// The bisected interval after refinement, and its midpoint.
    pub refined_lo: f64,
    pub refined_hi: f64,
    pub refined: f64,
    /// The analytic boundary from the same parameters: (40) for stall, 9.1 for underspeed,
    /// settled walls at t_min for collapse.
    pub analytic: f64,
}

/// The analytic conditions along the map's columns, whether or not the simulated predicate
/// crosses there: what the regime map draws as dashed lines.
#[derive(Clone, Debug, Serialize)]
pub struct AnalyticPoint {
    /// The value of the other axis (as in [`BoundaryPoint::across`]).
    pub across: Option<f64>,
    pub value: f64,
}

/// One boundary: its refined crossings and its analytic counterpart.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Boundary {
    pub points: Vec<BoundaryPoint>,
    pub analytic: Vec<AnalyticPoint>,
}

impl Boundary {
    /// The first crossing of each column (at most one point per `across` value).
    pub fn first_crossings(&self) -> impl Iterator<Item = &BoundaryPoint> {
        self.points.iter().filter(|p| p.crossing == 0)
    }

    /// Whether some column crosses more than once.
    pub fn has_extra_crossings(&self) -> bool {
        self.points.iter().any(|p| p.crossings > 1)
    }
}

/// The boundaries of a sweep, with the refinement settings.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Boundaries {
    pub stall: Boundary,
    pub underspeed: Boundary,
    pub collapse: Boundary,
    pub tolerance_tau0: f64,
    pub tolerance_t_source: f64,
    /// Batched ensembles run by the refinement.
    pub refinement_batches: usize,
    pub refinement_runs: usize,
}

impl Boundaries {
    /// (name, boundary) of each, in the order the files list them.
    pub fn each(&self) -> [(&'static str, &Boundary); 3] {
        [
            ("stall_tau0", &self.stall),
            ("underspeed_tau0", &self.underspeed),
            ("collapse_t_source", &self.collapse),
        ]
    }

    pub fn is_empty(&self) -> bool {
        self.each().iter().all(|(_, b)| b.points.is_empty())
    }
}

/// Which boundary: its predicate, its analytic estimate and its name (the refined map's
/// `map_boundaries.csv` names it so).
#[derive(Clone, Copy, Debug, PartialEq, Eq, fre_model::Variants)]
pub enum BoundaryKind {
    Stall,
    Underspeed,
    Collapse,
}

impl BoundaryKind {
    /// Every boundary, in declaration order.
    pub const ALL: [BoundaryKind; Self::VARIANTS.len()] = Self::VARIANTS;

    pub fn name(self) -> &'static str {
        match self {
            BoundaryKind::Stall => "stall",
            BoundaryKind::Underspeed => "underspeed",
            BoundaryKind::Collapse => "collapse",
        }
    }

    pub fn holds(self, p: &Predicates) -> bool {
        match self {
            BoundaryKind::Stall => p.stalled,
            BoundaryKind::Underspeed => p.below_band,
            BoundaryKind::Collapse => p.collapsed,
        }
    }

    fn analytic(self, p: &Params) -> f64 {
        match self {
            BoundaryKind::Stall => stall_load(p),
            BoundaryKind::Underspeed => steady_state_load(p),
            BoundaryKind::Collapse => collapse_source_temperature(p),
        }
    }
}

/// One boundary search: the predicate, the searched axis and the axis it is drawn across.
struct Search {
    kind: BoundaryKind,
    along: usize,
    across: Option<usize>,
}

/// Finds every boundary from the grid's predicates and refines it on `backend`. `slice` gives
/// the index of every axis (the searched axes' entries are ignored).
pub fn find_boundaries(
    sweep: &Sweep,
    preds: &[Predicates],
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
) -> Result<Boundaries, BackendError> {
    let (load, source) = (Role::Load.param(), Role::Source.param());
    let tau0 = sweep.axis_of(load);
    let t_source = sweep.axis_of(source);
    let mut out = Boundaries {
        tolerance_tau0: tau0.map_or(0.0, |_| sweep.tolerance(load)),
        tolerance_t_source: t_source.map_or(0.0, |_| sweep.tolerance(source)),
        ..Default::default()
    };
    let mut searches = Vec::new();
    if let Some(along) = tau0 {
        for kind in [BoundaryKind::Stall, BoundaryKind::Underspeed] {
            searches.push(Search {
                kind,
                along,
                across: t_source,
            });
        }
    }
    if let Some(along) = t_source {
        searches.push(Search {
            kind: BoundaryKind::Collapse,
            along,
            across: tau0,
        });
    }
    for search in searches {
        let boundary = refine(sweep, preds, thresholds, backend, slice, &search, &mut out)?;
        match search.kind {
            BoundaryKind::Stall => out.stall = boundary,
            BoundaryKind::Underspeed => out.underspeed = boundary,
            BoundaryKind::Collapse => out.collapse = boundary,
        }
    }
    Ok(out)
}

/// The axis values of grid point `idx`.
fn values_at(sweep: &Sweep, idx: &[usize]) -> Vec<f64> {
    idx.iter()
        .zip(&sweep.axes)
        .map(|(&j, a)| a.values[j])
        .collect()
}

fn refine(
    sweep: &Sweep,
    preds: &[Predicates],
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
    search: &Search,
    out: &mut Boundaries,
) -> Result<Boundary, BackendError> {
    let along = &sweep.axes[search.along];
    let columns = search.across.map_or(1, |a| sweep.axes[a].values.len());
    // Bracket every crossing of every column from the grid's own predicates.
    struct Found {
        idx: Vec<usize>,
        crossing: usize,
        crossings: usize,
    }
    let mut found: Vec<Found> = Vec::new();
    let mut brackets: Vec<Bracket> = Vec::new();
    let mut analytic = Vec::new();
    for col in 0..columns {
        let mut idx = slice.to_vec();
        if let Some(a) = search.across {
            idx[a] = col;
        }
        let flags: Vec<bool> = (0..along.values.len())
            .map(|j| {
                idx[search.along] = j;
                search.kind.holds(&preds[sweep.index_of(&idx)])
            })
            .collect();
        idx[search.along] = 0;
        let values = values_at(sweep, &idx);
        analytic.push(AnalyticPoint {
            across: search.across.map(|a| values[a]),
            value: search.kind.analytic(&sweep.with_values(&values)),
        });
        let crossings = transitions(&along.values, &flags);
        let count = crossings.len();
        for (k, b) in crossings.into_iter().enumerate() {
            found.push(Found {
                idx: idx.clone(),
                crossing: k,
                crossings: count,
            });
            brackets.push(b);
        }
    }
    let grid: Vec<Bracket> = brackets.clone();
    let tol = sweep.tolerance(&along.param);
    let batches = bisect_batched(&mut brackets, tol, |open| {
        let params: Vec<_> = open
            .iter()
            .map(|&(i, mid)| {
                let mut values = values_at(sweep, &found[i].idx);
                values[search.along] = mid;
                sweep.with_values(&values)
            })
            .collect();
        out.refinement_runs += params.len();
        // Run as the grid ran: by the sweep's horizon, each record judged at its own.
        let (ran, _) = sweep.run_points(&params, thresholds, backend)?;
        Ok::<_, BackendError>(
            ran.iter()
                .zip(&params)
                .map(|((r, h), p)| {
                    let p = Params {
                        t_end: h.map_or(p.t_end, |h| h.0),
                        ..p.clone()
                    };
                    search.kind.holds(&predicates(r, &p, thresholds))
                })
                .collect(),
        )
    })?;
    out.refinement_batches += batches;
    let points = found
        .iter()
        .zip(brackets.iter().zip(&grid))
        .map(|(f, (b, g))| {
            let mut values = values_at(sweep, &f.idx);
            values[search.along] = b.mid();
            BoundaryPoint {
                across: search.across.map(|a| values[a]),
                crossing: f.crossing,
                crossings: f.crossings,
                entering: !b.at_lo,
                grid_lo: g.lo,
                grid_hi: g.hi,
                refined_lo: b.lo,
                refined_hi: b.hi,
                refined: b.mid(),
                analytic: search.kind.analytic(&sweep.with_values(&values)),
            }
        })
        .collect();
    Ok(Boundary { points, analytic })
}
