//! Every product of one study (`explore::study`) into its staged results folder: the front,
//! the regime map, the boundaries, the curves of a one-axis sweep, the condition products
//! (knees per condition, envelope, robust front) and `summary.json`. Figures go out as PNG and
//! SVG.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::explorer::{explorer_html, ExplorerPage, ExplorerSample, FrontMark, GridMap};
use crate::figures::decision_plots::{DecisionMapFigure, MarginsFigure, StructuresFigure};
use crate::figures::sweep_plots::{
    BoundariesFigure, CurvesFigure, EnvelopeFigure, KneeMapFigure, MapView, ParetoFigure,
    RegimeMapFigure, RobustParetoFigure,
};
use crate::products::decision_files::{decision_cells_csv, decision_csv, margins_csv};
use crate::products::registry::{Product, Products};
use crate::products::sweep_files::{
    boundaries_csv, knees_by_condition_csv, pareto_csv, robust_front_csv,
};
use crate::ReportError;
use fre_explore::analysis::pareto::{Effort, FrontPoint};
use fre_explore::axis::Axis;
use fre_explore::boundaries::Boundaries;
use fre_explore::decision::AxisValues;
use fre_explore::instances::Instances;
use fre_explore::study::Study;
use fre_explore::sweep::Sweep;
use fre_model::Regime;
use fre_store::output_dir::StagedDir;
use fre_store::provenance::Provenance;

/// What a study is called and ran on, for titles and `summary.json`.
pub struct StudyInfo<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub origin: &'a str,
    pub backend: &'a str,
    /// The index of every axis where the map and the boundaries cut the others.
    pub slice: &'a [usize],
    pub provenance: Provenance<'a>,
    /// The records' files already written (`records.csv`, `records.parquet`).
    pub records: &'a [Product],
    /// The records the explorer page draws.
    pub explorer: &'a ExplorerSample,
}

/// A sweep's per-instance horizon as `summary.json` gives it (a refined map's too).
#[derive(Serialize)]
pub(super) struct HorizonJson<'a> {
    #[serde(flatten)]
    pub spec: &'a fre_explore::horizon::HorizonSpec,
    #[serde(flatten)]
    pub outcome: &'a fre_explore::outcome::HorizonOutcome,
}

/// A knee as `summary.json` gives it.
#[derive(Serialize)]
pub struct KneeSummary<'a> {
    pub index: usize,
    /// The axes' values, in axis order.
    pub values: AxisValues<&'a str>,
    pub regime: &'static str,
    /// The study's effort (`e_ctrl`, renamed `p_ctrl` in a power study by [`effort_json`]).
    #[serde(rename = "e_ctrl")]
    pub effort: f64,
    pub eps_omega: f64,
}

fn knee_summary<'a>(sweep: &'a Sweep, study: &Study, k: FrontPoint) -> KneeSummary<'a> {
    KneeSummary {
        index: k.index,
        values: AxisValues(
            sweep
                .axes
                .iter()
                .map(|a| a.param.as_str())
                .zip(sweep.values(k.index))
                .collect(),
        ),
        regime: study.outcome.regimes[k.index].name(),
        effort: k.effort,
        eps_omega: k.eps_omega,
    }
}

/// The robust answer as `summary.json` gives it.
#[derive(Serialize)]
struct RobustSummary<'a> {
    conditions: Vec<&'a str>,
    condition_points: usize,
    envelope: usize,
    designs: usize,
    designs_feasible_somewhere: usize,
    best_share: f64,
    share_tolerance: f64,
    robust_front_size: usize,
    knee: Option<RobustKnee<'a>>,
    /// Whether the robust knee stands out on the near-best designs' front.
    knee_verdict: Option<&'a fre_explore::analysis::pareto::KneeVerdict>,
    /// The robust knee against each condition's own knee, where it is feasible.
    knee_cost: Option<fre_explore::analysis::robust::KneeCost>,
}

#[derive(Serialize)]
struct RobustKnee<'a> {
    design: usize,
    values: AxisValues<&'a str>,
    share: f64,
    feasible_conditions: usize,
    worst_eps_omega: f64,
    #[serde(rename = "mean_e_ctrl")]
    mean_effort: f64,
}

#[derive(Serialize)]
struct SweepSummary<'a> {
    scenario: &'a str,
    description: &'a str,
    origin: &'a str,
    backend: &'a str,
    /// t_end of the base parameters, s (an axis may override it).
    horizon_s: f64,
    instances: usize,
    axes: &'a [Axis],
    seconds: f64,
    instances_per_second: f64,
    regime_counts: BTreeMap<&'static str, usize>,
    /// Share of runs that ran to the end and settled (not transient) by the horizon.
    settled_share: f64,
    /// With a per-instance horizon: its spec, what it cost beside the fixed horizon at its
    /// maximum, and the records by stop reason and by horizon.
    #[serde(skip_serializing_if = "Option::is_none")]
    horizon: Option<HorizonJson<'a>>,
    feasible_regimes: Vec<&'static str>,
    feasible_runs: usize,
    pareto_front_size: usize,
    knee: Option<KneeSummary<'a>>,
    /// Why there is no knee, when there is none.
    no_knee: Option<String>,
    /// The knee of the front of every run, infeasible ones included, for comparison.
    knee_unfiltered: Option<KneeSummary<'a>>,
    robust: Option<RobustSummary<'a>>,
    /// Whether the feasible front's knee stands out, or the set to choose from.
    #[serde(skip_serializing_if = "Option::is_none")]
    knee_verdict: Option<&'a fre_explore::analysis::pareto::KneeVerdict>,
    /// The design decision: the recommendation, its near-equivalents, margins and confidence.
    #[serde(skip_serializing_if = "Option::is_none")]
    decision: Option<&'a fre_explore::decision::Decision>,
    map_axes: Option<(&'a str, &'a str)>,
    slice: BTreeMap<&'a str, f64>,
    boundaries: &'a Boundaries,
    files: Vec<String>,
    /// What could not be written as asked (a figure whose axes cannot be drawn).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<String>,
    provenance: &'a Provenance<'a>,
}

/// Writes every product of `study` into `staged` and returns the names written.
pub fn write_products(
    staged: &StagedDir,
    sweep: &Sweep,
    study: &Study,
    info: &StudyInfo<'_>,
) -> Result<Vec<String>, ReportError> {
    let mut products = Products::new(staged, info.records);
    let out = &study.outcome;
    let name = info.name;
    products.write(
        Product::ParetoCsv,
        pareto_csv(sweep, &out.front, study.knee, &out.regimes).as_bytes(),
    )?;
    products.figure(
        Product::ParetoFigure,
        &ParetoFigure {
            sweep,
            objectives: &out.objectives,
            regimes: &out.regimes,
            front: &out.front,
            front_unfiltered: &out.front_unfiltered,
            knee: study.knee,
            color_axis: sweep.axis_of("kd").unwrap_or(0),
            title: format!(
                "{name}: effort vs accuracy, {} runs ({} feasible), front of {}",
                sweep.len(),
                study.feasible_runs,
                out.front.len()
            ),
        },
    )?;
    let at = |skip: &[usize]| {
        sweep
            .axes
            .iter()
            .enumerate()
            .filter(|(k, _)| !skip.contains(k))
            .map(|(k, a)| format!("{} = {}", a.param, a.values[info.slice[k]]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let map = sweep.map_axes();
    if let Some((x, y)) = map {
        let cut = at(&[x, y]);
        let title = if cut.is_empty() {
            format!("{name}: regimes at t = {} s", sweep.base.t_end)
        } else {
            format!("{name}: regimes at {cut}, t = {} s", sweep.base.t_end)
        };
        products.figure(
            Product::RegimesFigure,
            &RegimeMapFigure {
                sweep,
                regimes: &out.regimes,
                predicates: &out.predicates,
                settled: &out.settled,
                view: MapView {
                    x_axis: x,
                    y_axis: y,
                    slice: info.slice,
                },
                boundaries: Some(&study.boundaries),
                title,
            },
        )?;
    }
    let b = &study.boundaries;
    if !b.is_empty() {
        products.write(Product::BoundariesCsv, boundaries_csv(b).as_bytes())?;
        products.write(Product::BoundariesJson, json("boundaries", b)?.as_bytes())?;
        if b.each()
            .iter()
            .any(|(_, x)| x.points.iter().any(|p| p.across.is_some()))
        {
            products.figure(
                Product::BoundariesFigure,
                &BoundariesFigure {
                    boundaries: b,
                    title: format!("{name}: simulated and analytic boundaries"),
                },
            )?;
        }
    }
    if sweep.axes.len() == 1 {
        products.figure(
            Product::CurvesFigure,
            &CurvesFigure {
                axis_label: sweep.axes[0].label(),
                curve: &out.curve,
                stall_at: b.stall.first_crossings().next().map(|p| p.refined),
                title: format!(
                    "{name}: EM fraction, efficiencies and speed error (t = {} s)",
                    sweep.base.t_end
                ),
            },
        )?;
    }
    if let Some(r) = &study.robust {
        products.write(
            Product::KneesByCondition,
            knees_by_condition_csv(sweep, r).as_bytes(),
        )?;
        products.write(Product::RobustFront, robust_front_csv(sweep, r).as_bytes())?;
        products.figure(
            Product::KneeMapFigure,
            &KneeMapFigure {
                sweep,
                robust: r,
                title: format!("{name}: the knee of the feasible designs at each condition"),
            },
        )?;
        products.figure(
            Product::EnvelopeFigure,
            &EnvelopeFigure {
                sweep,
                robust: r,
                title: format!(
                    "{name}: feasible designs per condition ({} of {} conditions in the envelope)",
                    r.envelope, r.conditions
                ),
            },
        )?;
        products.figure(
            Product::RobustParetoFigure,
            &RobustParetoFigure {
                sweep,
                robust: r,
                title: format!(
                    "{name}: robust front of {} designs feasible somewhere",
                    r.scores.len()
                ),
            },
        )?;
    }
    if let Some(d) = &study.decision {
        products.write(Product::DecisionCsv, decision_csv(sweep, d).as_bytes())?;
        products.write(
            Product::DecisionCells,
            decision_cells_csv(sweep, d).as_bytes(),
        )?;
        if d.no_answer.is_none() {
            products.figure(
                Product::DecisionFigure,
                &DecisionMapFigure {
                    sweep,
                    decision: d,
                    title: format!(
                        "{name}: each design's score over the envelope; the answer framed"
                    ),
                },
            )?;
        }
        if d.no_answer.is_none() && !d.structures.is_empty() && sweep.conditions.len() == 2 {
            products.figure(
                Product::StructuresFigure,
                &StructuresFigure {
                    sweep,
                    decision: d,
                    title: format!(
                        "{name}: where each structure holds the requirements, over the operating range"
                    ),
                },
            )?;
        }
        if let Some(m) = &d.margins {
            products.write(Product::MarginsCsv, margins_csv(sweep, d).as_bytes())?;
            if m.margins.iter().any(|x| x.across.is_some()) {
                products.figure(
                    Product::MarginsFigure,
                    &MarginsFigure {
                        sweep,
                        decision: d,
                        title: format!(
                            "{name}: where the recommendation (bold) and its near-equivalents fail"
                        ),
                    },
                )?;
            }
        }
    }

    let front: Vec<FrontMark> = out
        .front
        .iter()
        .map(|q| FrontMark {
            index: q.index,
            values: sweep.values(q.index),
            effort: q.effort,
            eps_omega: q.eps_omega,
            regime: out.regimes[q.index],
        })
        .collect();
    write_sweep_explorer(
        &mut products,
        sweep,
        &out.regimes,
        &front,
        info.slice,
        (name, info.description, info.explorer, info.records),
    )?;

    let summary = SweepSummary {
        scenario: name,
        description: info.description,
        origin: info.origin,
        backend: info.backend,
        horizon_s: sweep.base.t_end,
        instances: sweep.len(),
        axes: &sweep.axes,
        seconds: out.seconds,
        instances_per_second: sweep.len() as f64 / out.seconds.max(1e-9),
        regime_counts: study.counts.iter().map(|(r, &n)| (r.name(), n)).collect(),
        settled_share: study.settled_share,
        horizon: sweep
            .horizon
            .as_ref()
            .zip(out.horizon.as_ref())
            .map(|(spec, outcome)| HorizonJson { spec, outcome }),
        feasible_regimes: sweep.feasible_names(),
        feasible_runs: study.feasible_runs,
        pareto_front_size: out.front.len(),
        knee: study.knee.map(|k| knee_summary(sweep, study, k)),
        no_knee: study.no_knee_reason(sweep),
        knee_unfiltered: study.knee_unfiltered.map(|k| knee_summary(sweep, study, k)),
        robust: study.robust.as_ref().map(|r| {
            let design = sweep.design_axes();
            RobustSummary {
                conditions: sweep
                    .conditions
                    .iter()
                    .map(|&k| sweep.axes[k].param.as_str())
                    .collect(),
                condition_points: r.conditions,
                envelope: r.envelope,
                designs: r.designs,
                designs_feasible_somewhere: r.scores.len(),
                best_share: r.best_share,
                share_tolerance: r.share_tolerance,
                robust_front_size: r.front.len(),
                knee: r.knee_score().map(|s| {
                    let values = sweep.values(sweep.cell_index(s.design, 0));
                    RobustKnee {
                        design: s.design,
                        values: AxisValues(
                            design
                                .iter()
                                .map(|&k| (sweep.axes[k].param.as_str(), values[k]))
                                .collect(),
                        ),
                        share: s.share,
                        feasible_conditions: s.feasible_conditions,
                        worst_eps_omega: s.worst_eps_omega,
                        mean_effort: s.mean_effort,
                    }
                }),
                knee_verdict: r.knee_verdict.as_ref(),
                knee_cost: r.knee_cost,
            }
        }),
        knee_verdict: study.knee_verdict.as_ref(),
        decision: study.decision.as_ref(),
        map_axes: map.map(|(x, y)| (sweep.axes[x].param.as_str(), sweep.axes[y].param.as_str())),
        slice: sweep
            .axes
            .iter()
            .zip(info.slice)
            .map(|(a, &j)| (a.param.as_str(), a.values[j]))
            .collect(),
        boundaries: b,
        files: products.files(),
        warnings: products.warnings.clone(),
        provenance: &info.provenance,
    };
    products.finish(effort_json("summary", &summary, sweep.effort())?.as_bytes())
}

/// Writes `explorer.html` of a sweep's records (`explorer`): the front of its feasible runs
/// marked, its regime map over `map` (with `regimes` every grid point's) at `slice`.
pub(super) fn write_sweep_explorer(
    products: &mut Products<'_>,
    sweep: &Sweep,
    regimes: &[Regime],
    front: &[FrontMark],
    slice: &[usize],
    info: (&str, &str, &ExplorerSample, &[Product]),
) -> Result<(), ReportError> {
    let (name, description, sample, records) = info;
    let page = ExplorerPage {
        name,
        description,
        sample,
        front,
        grid: sweep.map_axes().map(|map| GridMap {
            axes: sweep
                .axes
                .iter()
                .map(|a| (a.param.as_str(), a.unit, a.values.as_slice()))
                .collect(),
            map,
            regimes,
            slice,
        }),
        records_file: records.first().copied(),
    };
    products.write(Product::Explorer, explorer_html(&page).as_bytes())
}

pub(super) fn json(what: &'static str, value: &impl Serialize) -> Result<String, ReportError> {
    serde_json::to_string_pretty(value).map_err(|source| ReportError::Json { what, source })
}

/// [`json`] of a study's summary, whose effort keys name `effort` ([`Effort::rename_keys`]:
/// `e_ctrl` where the records share one horizon, `p_ctrl` where they do not).
pub(super) fn effort_json(
    what: &'static str,
    value: &impl Serialize,
    effort: Effort,
) -> Result<String, ReportError> {
    if effort == Effort::Energy {
        return json(what, value);
    }
    let mut tree =
        serde_json::to_value(value).map_err(|source| ReportError::Json { what, source })?;
    effort.rename_keys(&mut tree);
    json(what, &tree)
}
