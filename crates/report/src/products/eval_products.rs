//! The products of `fre eval` beside its records: `summary.json` (what ran, the regimes the
//! points landed in, the front over the feasible ones, the provenance), `explorer.html` and its short report on
//! the terminal. A point list has no grid, so there are no maps, boundaries or decision.

use serde::Serialize;

use crate::explorer::{explorer_html, ExplorerPage, ExplorerSample, FrontMark};
use crate::products::registry::{Product, Products};
use crate::products::sweep_products::effort_json;
use crate::ReportError;
use fre_explore::decision::AxisValues;
use fre_explore::instances::Instances;
use fre_explore::points::{PointColumn, PointSet, PointsOutcome};
use fre_model::Regime;
use fre_store::output_dir::StagedDir;
use fre_store::provenance::Provenance;

/// What `summary.json` says of a run of points, beside its outcome.
pub struct EvalInfo<'a> {
    pub name: &'a str,
    pub description: &'a str,
    /// The points file as given.
    pub points_file: &'a str,
    pub backend: &'a str,
    /// The compute time, s.
    pub seconds: f64,
    pub provenance: Provenance<'a>,
    /// The records' files already written.
    pub records: &'a [Product],
    /// The records the explorer page draws.
    pub explorer: &'a ExplorerSample,
}

#[derive(Serialize)]
struct FrontEntry<'a> {
    index: usize,
    values: AxisValues<&'a str>,
    /// The points' effort (`e_ctrl`, renamed `p_ctrl` where their horizons differ).
    #[serde(rename = "e_ctrl")]
    effort: f64,
    eps_omega: f64,
}

#[derive(Serialize)]
struct EvalSummary<'a> {
    name: &'a str,
    description: &'a str,
    points_file: &'a str,
    points: usize,
    columns: &'a [PointColumn],
    base_t_end_s: f64,
    horizon: Option<&'a fre_explore::horizon::HorizonSpec>,
    backend: &'a str,
    seconds: f64,
    regimes: serde_json::Map<String, serde_json::Value>,
    feasible: Vec<&'static str>,
    feasible_points: usize,
    /// The Pareto front of (effort, ε_ω) over the feasible points, by increasing effort.
    front: Vec<FrontEntry<'a>>,
    files: Vec<String>,
    provenance: &'a Provenance<'a>,
}

/// Writes `summary.json` of `points`' run into `staged`; the names of every file written.
pub fn write_eval_products(
    staged: &StagedDir,
    points: &PointSet,
    outcome: &PointsOutcome,
    info: &EvalInfo<'_>,
) -> Result<Vec<String>, ReportError> {
    let mut products = Products::new(staged, info.records);
    let front: Vec<FrontMark> = outcome
        .front()
        .iter()
        .map(|q| FrontMark {
            index: q.index,
            values: points.values(q.index),
            effort: q.effort,
            eps_omega: q.eps_omega,
            regime: outcome.regimes[q.index],
        })
        .collect();
    // A point list has no grid: the page has no regime map.
    let page = ExplorerPage {
        name: info.name,
        description: info.description,
        sample: info.explorer,
        front: &front,
        grid: None,
        records_file: info.records.first().copied(),
    };
    products.write(Product::Explorer, explorer_html(&page).as_bytes())?;
    let names: Vec<&str> = points.columns.iter().map(|c| c.param.as_str()).collect();
    let summary = EvalSummary {
        name: info.name,
        description: info.description,
        points_file: info.points_file,
        points: points.len(),
        columns: &points.columns,
        base_t_end_s: points.base.t_end,
        horizon: points.horizon.as_ref(),
        backend: info.backend,
        seconds: info.seconds,
        regimes: Regime::ALL
            .iter()
            .zip(outcome.counts)
            .map(|(r, n)| (r.name().to_string(), n.into()))
            .collect(),
        feasible: outcome.feasible.iter().map(|r| r.name()).collect(),
        feasible_points: outcome.feasible_count(),
        front: outcome
            .front()
            .iter()
            .map(|q| FrontEntry {
                index: q.index,
                values: AxisValues(names.iter().copied().zip(points.values(q.index)).collect()),
                effort: q.effort,
                eps_omega: q.eps_omega,
            })
            .collect(),
        files: products.files(),
        provenance: &info.provenance,
    };
    products.finish(effort_json("summary", &summary, outcome.effort)?.as_bytes())
}

/// The short report `fre eval` prints: how many points, where they landed, the front's size.
pub fn eval_text(info: &EvalInfo<'_>, points: &PointSet, outcome: &PointsOutcome) -> String {
    let regimes: Vec<String> = Regime::ALL
        .iter()
        .zip(outcome.counts)
        .filter(|(_, n)| *n > 0)
        .map(|(r, n)| format!("{} {n}", r.name()))
        .collect();
    format!(
        "eval {}: {} points of {} on {} in {:.2} s\n  regimes: {}\n  feasible ({}): {}, front of {}\n",
        info.name,
        points.len(),
        info.points_file,
        info.backend,
        info.seconds,
        regimes.join(", "),
        outcome
            .feasible
            .iter()
            .map(|r| r.name())
            .collect::<Vec<_>>()
            .join(", "),
        outcome.feasible_count(),
        outcome.front().len()
    )
}
