//! How far a design is from failing: its load margins at each source temperature of the
//! envelope and its source margin at each load, each bisected on the design's own predicate.
//!
//! For a design d and a source temperature T (each value of the other condition axes), let
//! [L_lo, L_hi] be the loads of the envelope at T, and [m_lo, m_hi] the lightest and heaviest
//! of them at which d meets the requirements (its own operating range there). Along the load
//! axis, at d:
//!
//! - for a requirement that fails as the load rises (**underspeed**, `below_band`; **stall**,
//!   `stalled`; the decision's **requirements** as a whole, going up), the *onset* is the least
//!   load at or above m_hi where it fails, bisected between grid loads, and the margin is
//!   onset − L_hi: positive when d holds past the envelope's heaviest load by that much,
//!   negative when it fails that far inside;
//! - for one that fails as the load falls (**overspeed**, `above_band`; the **requirements**,
//!   going down), the onset is the largest load at or below m_lo where it fails, and the margin
//!   is L_lo − onset.
//!
//! Likewise along the source axis at each load of the envelope, to **thermal collapse**
//! (`collapsed`, failing as the source cools): the margin is T_lo − onset, °C. Where the
//! requirement does not fail anywhere on the grid's axis beyond d's range, the onset is `None`
//! and the margin a lower bound (the distance to the grid's end); where d meets the
//! requirements at no envelope value of the column, the margin is minus the envelope's span
//! there (`fails_throughout`). Every run is the decision's (run until settled,
//! `explore::horizon`); each bisection iteration over all designs and columns is one ensemble.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::spec::DecisionSpec;
use crate::analysis::boundary::{bisect_batched, Bracket};
use crate::axis::Role;
use crate::backend::Backend;
use crate::backend::BackendError;
use crate::horizon::{run_until_settled, HorizonCost};
use crate::sweep::Sweep;
use fre_model::{predicates, Params, Predicates, RegimeThresholds};

/// What fails, and on which side of the envelope.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Requirement {
    /// The decision's requirements, failing as the load rises.
    RequirementsUp,
    /// ... as the load falls.
    RequirementsDown,
    Underspeed,
    Overspeed,
    Stall,
    Collapse,
}

impl Requirement {
    pub fn name(self) -> &'static str {
        match self {
            Requirement::RequirementsUp => "requirements (load rising)",
            Requirement::RequirementsDown => "requirements (load falling)",
            Requirement::Underspeed => "underspeed",
            Requirement::Overspeed => "overspeed",
            Requirement::Stall => "stall",
            Requirement::Collapse => "thermal collapse",
        }
    }

    /// The column name in margins.csv.
    pub fn key(self) -> &'static str {
        match self {
            Requirement::RequirementsUp => "requirements_up",
            Requirement::RequirementsDown => "requirements_down",
            Requirement::Underspeed => "underspeed",
            Requirement::Overspeed => "overspeed",
            Requirement::Stall => "stall",
            Requirement::Collapse => "collapse",
        }
    }

    /// Whether it fails as the searched value rises (else as it falls).
    fn rising(self) -> bool {
        matches!(
            self,
            Requirement::RequirementsUp | Requirement::Underspeed | Requirement::Stall
        )
    }

    /// The parameter it is searched along.
    pub fn along(self) -> &'static str {
        self.role().param()
    }

    /// The condition it is searched along: the source for collapse, the load for the others.
    pub fn role(self) -> Role {
        if self == Requirement::Collapse {
            Role::Source
        } else {
            Role::Load
        }
    }

    fn fails(self, meets: bool, p: &Predicates) -> bool {
        match self {
            Requirement::RequirementsUp | Requirement::RequirementsDown => !meets,
            Requirement::Underspeed => p.below_band,
            Requirement::Overspeed => p.above_band,
            Requirement::Stall => p.stalled,
            Requirement::Collapse => p.collapsed,
        }
    }
}

/// One margin of one design.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Margin {
    pub design: usize,
    pub requirement: Requirement,
    /// The searched parameter (tau0 or t_source).
    pub along: Role,
    /// The other condition axes' values where it is taken ("t_source = 500").
    pub at: String,
    /// That value, when one other condition axis is swept (for plots).
    pub across: Option<f64>,
    /// The envelope's edge it is measured from (L_hi, L_lo or T_lo).
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub edge: f64,
    /// Where the requirement starts failing (bisected), when it does on the grid's axis.
    pub onset: Option<f64>,
    /// The bracket of the onset after bisection.
    pub bracket: Option<(f64, f64)>,
    /// onset − edge (rising) or edge − onset (falling); without an onset, the distance to the
    /// grid's end, a lower bound.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub margin: f64,
    /// Whether `margin` is only a lower bound (no onset on the grid).
    pub at_least: bool,
    /// The design meets the requirements at no envelope value of this column (one row, as
    /// `requirements_up`): the margin is minus the envelope's span there, and no smallest
    /// margin counts it.
    pub fails_throughout: bool,
}

/// Every margin of the checked designs, and the smallest of each.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Margins {
    /// Every margin (margins.csv; left out of summary.json, which gives the smallest).
    #[serde(skip)]
    pub margins: Vec<Margin>,
    /// Per design and requirement: the smallest margin and where.
    pub smallest: Vec<Margin>,
    /// Bisection tolerance per searched parameter.
    #[serde(deserialize_with = "tolerances")]
    pub tolerance: BTreeMap<&'static str, f64>,
    /// Why some margins are not computed, if they are not.
    pub note: Option<String>,
}

/// `Margins::tolerance` read back, each key a condition role's parameter.
fn tolerances<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<&'static str, f64>, D::Error> {
    Ok(BTreeMap::<Role, f64>::deserialize(d)?
        .into_iter()
        .map(|(r, v)| (r.param(), v))
        .collect())
}

/// One column to search: a design, the grid indices along the searched axis at fixed other
/// axes (in axis order), and the envelope's edges there.
struct Column {
    design: usize,
    requirement: Requirement,
    /// Grid index of each value of the searched axis.
    cells: Vec<usize>,
    values: Vec<f64>,
    /// Indices (into `values`) of the envelope's lowest and highest value in this column.
    env: (usize, usize),
    at: String,
    across: Option<f64>,
}

/// The margins of `designs` (module docs). `in_envelope(c)` says whether condition c is in
/// the envelope. Returns them and what their runs cost.
pub fn find_margins(
    sweep: &Sweep,
    spec: &DecisionSpec,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    designs: &[usize],
    in_envelope: &dyn Fn(usize) -> bool,
) -> Result<(Margins, HorizonCost), BackendError> {
    let mut out = Margins::default();
    let mut cost = HorizonCost::default();
    let conditions = &sweep.conditions;
    let mut columns = Vec::new();
    for (along, reqs) in [
        (
            Role::Load.param(),
            &[
                Requirement::RequirementsUp,
                Requirement::RequirementsDown,
                Requirement::Underspeed,
                Requirement::Overspeed,
                Requirement::Stall,
            ][..],
        ),
        (Role::Source.param(), &[Requirement::Collapse][..]),
    ] {
        let Some(axis) = sweep.axis_of(along).filter(|k| conditions.contains(k)) else {
            continue;
        };
        out.tolerance.insert(along, sweep.tolerance(along));
        let others: Vec<usize> = conditions.iter().copied().filter(|&k| k != axis).collect();
        let combos = sweep.count_over(&others);
        for &d in designs {
            for combo in 0..combos {
                // The condition indices along the axis at this combination of the others.
                let mut cells = Vec::new();
                let mut env = Vec::new();
                let n = sweep.axes[axis].values.len();
                for j in 0..n {
                    let mut idx = sweep.indices(sweep.cell_index(d, 0));
                    let mut rest = combo;
                    for &k in others.iter().rev() {
                        let m = sweep.axes[k].values.len();
                        idx[k] = rest % m;
                        rest /= m;
                    }
                    idx[axis] = j;
                    let i = sweep.index_of(&idx);
                    cells.push(i);
                    if in_envelope(condition_of(sweep, &idx)) {
                        env.push(j);
                    }
                }
                let (Some(&lo), Some(&hi)) = (env.first(), env.last()) else {
                    continue;
                };
                let at = others
                    .iter()
                    .map(|&k| {
                        format!(
                            "{} = {}",
                            sweep.axes[k].param,
                            sweep.axes[k].values[sweep.indices(cells[0])[k]]
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ");
                let across = match others[..] {
                    [k] => Some(sweep.axes[k].values[sweep.indices(cells[0])[k]]),
                    _ => None,
                };
                for &requirement in reqs {
                    columns.push(Column {
                        design: d,
                        requirement,
                        cells: cells.clone(),
                        values: sweep.axes[axis].values.clone(),
                        env: (lo, hi),
                        at: at.clone(),
                        across,
                    });
                }
            }
        }
    }
    if Role::ALL.iter().all(|r| {
        sweep
            .axis_of(r.param())
            .is_none_or(|k| !conditions.contains(&k))
    }) {
        out.note = Some(
            "margins need tau0 or t_source among the condition axes; this sweep has neither".into(),
        );
        return Ok((out, cost));
    }
    // The runs of every grid cell the columns read, once each.
    let mut needed: Vec<usize> = columns
        .iter()
        .flat_map(|c| c.cells.iter().copied())
        .collect();
    needed.sort_unstable();
    needed.dedup();
    let judge =
        |params: &[Params]| -> Result<(Vec<(bool, Predicates)>, HorizonCost), BackendError> {
            let (ext, c) = run_until_settled(params, spec.horizon_max_s, thresholds, backend)?;
            Ok((
                ext.iter()
                    .zip(params)
                    .map(|(e, p)| {
                        let p = Params {
                            t_end: e.t_end_s,
                            ..p.clone()
                        };
                        (
                            spec.meets(&e.record, &p, thresholds),
                            predicates(&e.record, &p, thresholds),
                        )
                    })
                    .collect(),
                c,
            ))
        };
    let (grid, c) = judge(&needed.iter().map(|&i| sweep.point(i)).collect::<Vec<_>>())?;
    accumulate(&mut cost, c);
    let state: BTreeMap<usize, (bool, Predicates)> = needed.iter().copied().zip(grid).collect();
    // Brackets: for each column, scanning outward from the design's own operating range (the
    // envelope's values where it meets the requirements), the first grid value where the
    // requirement fails.
    let mut brackets = Vec::new();
    let mut owners = Vec::new();
    for (k, col) in columns.iter().enumerate() {
        let state_at = |j: usize| state[&col.cells[j]];
        let fails = |j: usize| {
            let (meets, p) = state_at(j);
            col.requirement.fails(meets, &p)
        };
        let (lo, hi) = col.env;
        let rising = col.requirement.rising();
        let sign = if rising { 1.0 } else { -1.0 };
        let edge = if rising {
            col.values[hi]
        } else {
            col.values[lo]
        };
        let margin = Margin {
            design: col.design,
            requirement: col.requirement,
            along: col.requirement.role(),
            at: col.at.clone(),
            across: col.across,
            edge,
            onset: None,
            bracket: None,
            margin: 0.0,
            at_least: false,
            fails_throughout: false,
        };
        let home: Vec<usize> = (lo..=hi).filter(|&j| state_at(j).0).collect();
        let (Some(&home_lo), Some(&home_hi)) = (home.first(), home.last()) else {
            // It meets the requirements nowhere in the envelope here: no margin to any one
            // requirement, one row saying so.
            if col.requirement == Requirement::RequirementsUp {
                out.margins.push(Margin {
                    margin: -(col.values[hi] - col.values[lo]).abs(),
                    fails_throughout: true,
                    ..margin
                });
            }
            continue;
        };
        let scan: Vec<usize> = if rising {
            (home_hi..col.values.len()).collect()
        } else {
            (0..=home_lo).rev().collect()
        };
        match scan.iter().position(|&j| fails(j)) {
            None => {
                let end = col.values[*scan.last().expect("a column has values")];
                out.margins.push(Margin {
                    margin: sign * (end - edge) + 0.0,
                    at_least: true,
                    ..margin
                });
            }
            Some(0) => {
                let onset = col.values[scan[0]];
                out.margins.push(Margin {
                    onset: Some(onset),
                    bracket: Some((onset, onset)),
                    margin: sign * (onset - edge),
                    ..margin
                });
            }
            Some(f) => {
                let (ok, bad) = (col.values[scan[f - 1]], col.values[scan[f]]);
                brackets.push(Bracket {
                    lo: ok,
                    hi: bad,
                    at_lo: false,
                });
                owners.push((k, out.margins.len()));
                out.margins.push(margin);
            }
        }
    }
    // Bisect every open bracket together, one ensemble per iteration.
    let tolerance = |along: &str| sweep.tolerance(along);
    let mut by_tol: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (b, &(k, _)) in owners.iter().enumerate() {
        by_tol
            .entry(tolerance(columns[k].requirement.along()).to_bits())
            .or_default()
            .push(b);
    }
    for (tol, members) in by_tol {
        let mut group: Vec<Bracket> = members.iter().map(|&b| brackets[b]).collect();
        bisect_batched(&mut group, f64::from_bits(tol), |open| {
            let params: Vec<Params> = open
                .iter()
                .map(|&(g, x)| {
                    let col = &columns[owners[members[g]].0];
                    let mut p = sweep.point(col.cells[0]);
                    p.set_numeric(col.requirement.along(), x)
                        .expect("tau0 and t_source are numeric");
                    p
                })
                .collect();
            let (r, c) = judge(&params)?;
            accumulate(&mut cost, c);
            Ok::<_, BackendError>(
                open.iter()
                    .zip(r)
                    .map(|(&(g, _), (meets, p))| {
                        columns[owners[members[g]].0].requirement.fails(meets, &p)
                    })
                    .collect(),
            )
        })?;
        for (&b, br) in members.iter().zip(&group) {
            let (k, m) = owners[b];
            let col = &columns[k];
            let onset = br.mid();
            let sign = if col.requirement.rising() { 1.0 } else { -1.0 };
            let entry = &mut out.margins[m];
            entry.onset = Some(onset);
            entry.bracket = Some((br.lo.min(br.hi), br.lo.max(br.hi)));
            entry.margin = sign * (onset - entry.edge);
        }
    }
    // The smallest margin of each design and requirement, over the columns where the design
    // meets the requirements somewhere (those where it fails throughout have none).
    let mut smallest: BTreeMap<(usize, Requirement), Margin> = BTreeMap::new();
    for m in out.margins.iter().filter(|m| !m.fails_throughout) {
        let e = smallest
            .entry((m.design, m.requirement))
            .or_insert_with(|| m.clone());
        if m.margin < e.margin {
            *e = m.clone();
        }
    }
    out.smallest = smallest.into_values().collect();
    Ok((out, cost))
}

fn accumulate(cost: &mut HorizonCost, c: HorizonCost) {
    cost.rounds += c.rounds;
    cost.runs += c.runs;
    cost.instance_steps += c.instance_steps;
}

/// The condition index of axis indices `idx` (mixed radix over the condition axes).
fn condition_of(sweep: &Sweep, idx: &[usize]) -> usize {
    sweep
        .conditions
        .iter()
        .fold(0, |acc, &k| acc * sweep.axes[k].values.len() + idx[k])
}
