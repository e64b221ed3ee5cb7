//! The stall boundary τ0*(T_source) and the thermal-collapse boundary T_source*(τ0) of a sweep:
//! bracketed between grid cells of different regime, refined by batched bisection, and set
//! beside the analytic conditions evaluated from the same parameters.
//!
//! The stall boundary is searched along `tau0` (increasing) at every value of `t_source` (or
//! once, when `t_source` is not swept): the first step from not-stalled to stalled. The collapse
//! boundary is searched along `t_source` (increasing) at every value of `tau0`: the first step
//! from collapsed to not collapsed. Other axes stay at the slice.

use serde::Serialize;

use super::sweep::Sweep;
use crate::analysis::boundary::{bisect_batched, first_transition, Bracket};
use crate::backend::Backend;
use crate::gpu::GpuError;
use crate::model::analytic::{collapse_source_temperature, stall_load, steady_state_load};
use crate::model::{classify, Regime, RegimeThresholds};

/// One located and refined boundary point.
#[derive(Clone, Debug, Serialize)]
pub struct BoundaryPoint {
    /// The value of the other axis (t_source for the stall boundary, tau0 for collapse), or
    /// `None` when that axis is not swept.
    pub across: Option<f64>,
    /// The bracketing grid values.
    pub grid_lo: f64,
    pub grid_hi: f64,
    /// The bisected interval after refinement, and its midpoint.
    pub refined_lo: f64,
    pub refined_hi: f64,
    pub refined: f64,
    /// The analytic boundary from the same parameters (stall: condition (40) at the settled
    /// wall temperature; collapse: settled walls at t_min).
    pub analytic: f64,
    /// Stall only: Section 9.1's steady-state condition (full EM assist meets the demand at
    /// ω_target), the load above which the target speed is out of reach.
    pub analytic_steady_state: Option<f64>,
}

/// Both boundaries of a sweep, with the refinement settings.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Boundaries {
    pub stall: Vec<BoundaryPoint>,
    pub collapse: Vec<BoundaryPoint>,
    pub tolerance_tau0: f64,
    pub tolerance_t_source: f64,
    /// Batched ensembles run by the refinement.
    pub refinement_batches: usize,
    pub refinement_runs: usize,
}

/// One boundary search: the predicate, the searched axis and the axis it is drawn across.
struct Search {
    along: usize,
    across: Option<usize>,
    is_side: fn(Regime) -> bool,
    /// The predicate's value on the low side of the transition.
    from: bool,
}

/// Finds both boundaries from the grid's regimes and refines them on `backend`. `slice` gives
/// the index of every axis (the searched axes' entries are ignored).
pub fn find_boundaries(
    sweep: &Sweep,
    regimes: &[Regime],
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
) -> Result<Boundaries, GpuError> {
    let tau0 = sweep.axis_of("tau0");
    let t_source = sweep.axis_of("t_source");
    let mut out = Boundaries {
        tolerance_tau0: tau0.map_or(0.0, |_| sweep.tolerance("tau0")),
        tolerance_t_source: t_source.map_or(0.0, |_| sweep.tolerance("t_source")),
        ..Default::default()
    };
    let searches = [
        tau0.map(|along| {
            (
                Search {
                    along,
                    across: t_source,
                    is_side: |r| r == Regime::Stall,
                    from: false,
                },
                true,
            )
        }),
        t_source.map(|along| {
            (
                Search {
                    along,
                    across: tau0,
                    is_side: |r| r == Regime::ThermalCollapse,
                    from: true,
                },
                false,
            )
        }),
    ];
    for (search, stall) in searches.into_iter().flatten() {
        let points = refine(
            sweep, regimes, thresholds, backend, slice, &search, &mut out,
        )?;
        if stall {
            out.stall = points;
        } else {
            out.collapse = points;
        }
    }
    Ok(out)
}

fn refine(
    sweep: &Sweep,
    regimes: &[Regime],
    thresholds: &RegimeThresholds,
    backend: &Backend,
    slice: &[usize],
    search: &Search,
    out: &mut Boundaries,
) -> Result<Vec<BoundaryPoint>, GpuError> {
    let along = &sweep.axes[search.along];
    let columns = search.across.map_or(1, |a| sweep.axes[a].values.len());
    // Bracket every column from the grid's own regimes.
    let mut found: Vec<(Vec<usize>, Bracket)> = Vec::new();
    for col in 0..columns {
        let mut idx = slice.to_vec();
        if let Some(a) = search.across {
            idx[a] = col;
        }
        let flags: Vec<bool> = (0..along.values.len())
            .map(|j| {
                idx[search.along] = j;
                (search.is_side)(regimes[sweep.index_of(&idx)])
            })
            .collect();
        if let Some(b) = first_transition(&along.values, &flags, search.from) {
            found.push((idx.clone(), b));
        }
    }
    let mut brackets: Vec<Bracket> = found.iter().map(|(_, b)| *b).collect();
    let grid: Vec<Bracket> = brackets.clone();
    let tol = sweep.tolerance(&along.param);
    let batches = bisect_batched(&mut brackets, tol, |open| {
        let params: Vec<_> = open
            .iter()
            .map(|&(i, mid)| {
                let mut values: Vec<f64> = found[i]
                    .0
                    .iter()
                    .zip(&sweep.axes)
                    .map(|(&j, a)| a.values[j])
                    .collect();
                values[search.along] = mid;
                sweep.with_values(&values)
            })
            .collect();
        out.refinement_runs += params.len();
        let records = backend.run(&params)?;
        Ok::<_, GpuError>(
            records
                .iter()
                .zip(&params)
                .map(|(r, p)| (search.is_side)(classify(r, p, thresholds)))
                .collect(),
        )
    })?;
    out.refinement_batches += batches;
    Ok(found
        .iter()
        .zip(brackets.iter().zip(&grid))
        .map(|((idx, _), (b, g))| {
            let values: Vec<f64> = idx
                .iter()
                .zip(&sweep.axes)
                .map(|(&j, a)| a.values[j])
                .collect();
            let p = sweep.with_values(&values);
            let is_stall = along.param == "tau0";
            BoundaryPoint {
                across: search.across.map(|a| values[a]),
                grid_lo: g.lo,
                grid_hi: g.hi,
                refined_lo: b.lo,
                refined_hi: b.hi,
                refined: b.mid(),
                analytic: if is_stall {
                    stall_load(&p)
                } else {
                    collapse_source_temperature(&p)
                },
                analytic_steady_state: is_stall.then(|| steady_state_load(&p)),
            }
        })
        .collect())
}
