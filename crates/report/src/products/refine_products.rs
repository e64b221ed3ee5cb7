//! Every product of a refined map (`explore::refine`) into its staged results folder: the
//! records of every run, `map.csv`, `map_boundaries.csv`, the regime map at the finest
//! resolution (PNG and SVG) and `summary.json` with its `refine` block; and the short report
//! `fre sweep` prints.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use crate::explorer::ExplorerSample;
use crate::figures::refine_plots::RefinedMapFigure;
use crate::products::records_writer::RecordsWriter;
use crate::products::refine_files::{map_boundaries_csv, map_csv};
use crate::products::registry::{Product, Products};
use crate::products::sweep_products::write_sweep_explorer;
use crate::products::sweep_products::{json, HorizonJson};
use crate::ReportError;
use fre_explore::axis::Axis;
use fre_explore::boundaries::BoundaryKind;
use fre_explore::refine::RefinedStudy;
use fre_explore::refine_spec::RefineSpec;
use fre_explore::run::Chunk;
use fre_explore::sweep::Sweep;
use fre_model::Regime;
use fre_store::output_dir::StagedDir;
use fre_store::provenance::Provenance;

/// What a refinement is called and ran on, for titles and `summary.json`.
pub struct RefineInfo<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub origin: &'a str,
    pub backend: &'a str,
    /// The index of every axis of the coarse sweep: the map the figure shows.
    pub slice: &'a [usize],
}

/// Writes the records of every run of `study` (in the finest grid's order) into `records`.
pub fn write_refined_records(
    records: &mut RecordsWriter,
    study: &RefinedStudy,
) -> anyhow::Result<()> {
    let runs = &study.runs;
    let indices: Vec<usize> = runs.iter().map(|r| r.index).collect();
    let params: Vec<_> = runs.iter().map(|r| r.params.clone()).collect();
    let recs: Vec<_> = runs.iter().map(|r| r.record.clone()).collect();
    let predicates: Vec<_> = runs.iter().map(|r| r.predicates).collect();
    let horizons: Option<Vec<_>> = runs.iter().map(|r| r.horizon).collect();
    records.write(
        &study.fine,
        &Chunk {
            start: 0,
            indices: Some(&indices),
            params: &params,
            records: &recs,
            predicates: &predicates,
            horizons: horizons.as_deref(),
            cost: study.cost,
            continued: None,
        },
    )
}

/// `summary.json`'s `refine` block.
#[derive(Serialize)]
struct RefineBlock<'a> {
    #[serde(flatten)]
    spec: &'a RefineSpec,
    /// The map's axes and their points on the finest grid.
    axes: [&'a str; 2],
    fine_shape: [usize; 2],
    /// Maps refined, one per combination of the other axes.
    maps: usize,
    runs: usize,
    /// Points of the finest grid, every map: what a full grid at that resolution runs.
    full_grid_runs: usize,
    /// Runs of each round (round 0: the coarse grid).
    runs_per_round: &'a [usize],
    instance_steps: u64,
    /// The full finest grid's instance-steps, each run once to a fixed horizon (the
    /// per-instance horizon's maximum, where the sweep has one).
    full_grid_instance_steps: u64,
    /// Finest cells each boundary crosses, every map.
    boundary_cells: BTreeMap<&'static str, usize>,
}

#[derive(Serialize)]
struct RefinedSummary<'a> {
    scenario: &'a str,
    description: &'a str,
    origin: &'a str,
    backend: &'a str,
    /// t_end of the base parameters, s.
    horizon_s: f64,
    /// The coarse grid's axes.
    axes: &'a [Axis],
    refine: RefineBlock<'a>,
    seconds: f64,
    /// Points of the finest grid per regime (each its own where it ran, else its cell's).
    regime_counts: BTreeMap<&'static str, usize>,
    /// Runs per regime.
    run_regime_counts: BTreeMap<&'static str, usize>,
    /// Share of the runs that settled by their horizon.
    settled_share: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    horizon: Option<HorizonJson<'a>>,
    /// The values of the axes other than the map's where the figure cuts them.
    slice: BTreeMap<&'a str, f64>,
    files: Vec<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<String>,
    provenance: &'a Provenance<'a>,
}

fn counts(regimes: impl Iterator<Item = Regime>) -> BTreeMap<&'static str, usize> {
    let mut out = BTreeMap::new();
    for r in regimes {
        *out.entry(r.name()).or_default() += 1;
    }
    out
}

fn boundary_counts(study: &RefinedStudy) -> BTreeMap<&'static str, usize> {
    BoundaryKind::ALL
        .iter()
        .map(|kind| {
            let name = kind.name();
            let n = study
                .boundary_cells
                .iter()
                .filter(|c| c.boundary == name)
                .count();
            (name, n)
        })
        .collect()
}

/// Writes every product of `study` but its records into `staged` and returns the names
/// written, `records` (already written) first.
pub fn write_refined_products(
    staged: &StagedDir,
    sweep: &Sweep,
    study: &RefinedStudy,
    info: &RefineInfo<'_>,
    records: &[Product],
    explorer: &ExplorerSample,
    provenance: &Provenance<'_>,
) -> Result<Vec<String>, ReportError> {
    let mut products = Products::new(staged, records);
    // The page's map is the finest grid's, every point's regime as the refinement found it; a
    // refined map has no front of its own (its summary has none), so none is marked.
    write_sweep_explorer(
        &mut products,
        &study.fine,
        &study.regimes,
        &[],
        info.slice,
        (info.name, info.description, explorer, records),
    )?;
    products.write(Product::MapCsv, map_csv(study).as_bytes())?;
    products.write(Product::MapBoundaries, map_boundaries_csv(study).as_bytes())?;
    let map = study.map_at(info.slice);
    let cut: Vec<String> = study
        .map_values(map)
        .iter()
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    let spec = sweep.refine.as_ref().expect("a refined sweep");
    products.figure(
        Product::RegimesFigure,
        &RefinedMapFigure {
            study,
            map,
            title: format!(
                "{}: regimes{}, refined {} levels, t = {} s",
                info.name,
                if cut.is_empty() {
                    String::new()
                } else {
                    format!(" at {}", cut.join(", "))
                },
                spec.levels,
                sweep.base.t_end
            ),
        },
    )?;
    let (x, y) = study.axes;
    let summary = RefinedSummary {
        scenario: info.name,
        description: info.description,
        origin: info.origin,
        backend: info.backend,
        horizon_s: sweep.base.t_end,
        axes: &sweep.axes,
        refine: RefineBlock {
            spec,
            axes: [&sweep.axes[x].param, &sweep.axes[y].param],
            fine_shape: [study.grid.fine_nx(), study.grid.fine_ny()],
            maps: study.grid.maps,
            runs: study.runs.len(),
            full_grid_runs: study.fine.len(),
            runs_per_round: &study.per_round,
            instance_steps: study.cost.instance_steps,
            full_grid_instance_steps: study.full_grid_instance_steps,
            boundary_cells: boundary_counts(study),
        },
        seconds: study.seconds,
        regime_counts: counts(study.regimes.iter().copied()),
        run_regime_counts: counts(study.runs.iter().map(|r| r.predicates.regime())),
        settled_share: study.runs.iter().filter(|r| r.settled).count() as f64
            / study.runs.len().max(1) as f64,
        horizon: sweep
            .horizon
            .as_ref()
            .zip(study.horizon.as_ref())
            .map(|(spec, outcome)| HorizonJson { spec, outcome }),
        slice: study.map_values(map).into_iter().collect(),
        files: products.files(),
        warnings: products.warnings.clone(),
        provenance,
    };
    products.finish(json("summary", &summary)?.as_bytes())
}

/// The short report `fre sweep` prints for a refined map.
pub fn refined_text(name: &str, backend: &str, sweep: &Sweep, study: &RefinedStudy) -> String {
    let mut text = String::new();
    let spec = sweep.refine.as_ref().expect("a refined sweep");
    let g = &study.grid;
    let (x, y) = study.axes;
    _ = writeln!(
        text,
        "{name}: {} × {} {} × {} refined {} levels (min_level {}) on {backend} in {:.1} s",
        g.nx,
        g.ny,
        sweep.axes[x].param,
        sweep.axes[y].param,
        spec.levels,
        spec.min_level,
        study.seconds
    );
    _ = writeln!(
        text,
        "  {} runs in {} rounds for a {} × {} finest grid{}: {:.1} % of its {} points, {:.1} % of its instance-steps at a fixed horizon",
        study.runs.len(),
        study.per_round.len(),
        g.fine_nx(),
        g.fine_ny(),
        if g.maps > 1 {
            format!(" ({} maps)", g.maps)
        } else {
            String::new()
        },
        100.0 * study.runs.len() as f64 / study.fine.len().max(1) as f64,
        study.fine.len(),
        100.0 * study.cost.instance_steps as f64 / study.full_grid_instance_steps.max(1) as f64
    );
    let regimes = counts(study.regimes.iter().copied());
    for r in Regime::ALL {
        if let Some(n) = regimes.get(r.name()) {
            _ = writeln!(text, "  {:<17} {n} points", r.name());
        }
    }
    for (name, n) in boundary_counts(study) {
        if n > 0 {
            _ = writeln!(text, "  {name} boundary: {n} finest cells");
        }
    }
    text
}
