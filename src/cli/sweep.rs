//! `fre sweep SCENARIO`: the grid of the scenario's `sweep` section on any backend, streamed
//! to `records.csv`, then the Pareto front and knee, the regime map, the boundaries and (for
//! one-axis sweeps) the curves, all under `results/<name>/`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use super::args::SweepArgs;
use super::load_scenario;
use crate::analysis::pareto::{knee, FrontPoint};
use crate::backend::Backend;
use crate::explore::boundaries::{find_boundaries, Boundaries};
use crate::explore::run::run_sweep;
use crate::explore::sweep::{Axis, Sweep};
use crate::model::Regime;
use crate::report::output_dir::StagedDir;
use crate::report::sweep_files::{boundaries_csv, pareto_csv, records_header, write_record_rows};
use crate::report::sweep_plots::{
    draw_boundaries, draw_curves, draw_pareto, draw_regime_map, MapView,
};

#[derive(Serialize)]
struct KneeSummary<'a> {
    index: usize,
    values: BTreeMap<&'a str, f64>,
    e_ctrl: f64,
    eps_omega: f64,
}

#[derive(Serialize)]
struct SweepSummary<'a> {
    scenario: &'a str,
    description: &'a str,
    origin: &'a str,
    backend: String,
    instances: usize,
    axes: &'a [Axis],
    seconds: f64,
    instances_per_second: f64,
    regime_counts: BTreeMap<&'static str, usize>,
    pareto_front_size: usize,
    knee: Option<KneeSummary<'a>>,
    map_axes: Option<(&'a str, &'a str)>,
    slice: BTreeMap<&'a str, f64>,
    boundaries: &'a Boundaries,
    files: Vec<&'static str>,
}

/// Parses `kp=0.8,kd=0.2` into axis indices (nearest grid value), starting from `defaults`.
fn parse_slice(
    sweep: &Sweep,
    text: Option<&str>,
    defaults: &BTreeMap<String, f64>,
) -> Result<Vec<usize>> {
    // Unnamed axes sit at their middle value.
    let mut idx: Vec<usize> = sweep.axes.iter().map(|a| a.values.len() / 2).collect();
    let mut set = |name: &str, value: f64| -> Result<()> {
        let Some(k) = sweep.axis_of(name) else {
            bail!("--slice {name}={value}: `{name}` is not a sweep axis");
        };
        idx[k] = sweep.axes[k].nearest(value);
        Ok(())
    };
    for (name, &value) in defaults {
        set(name, value)?;
    }
    if let Some(text) = text {
        for part in text.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, value) = part
                .split_once('=')
                .with_context(|| format!("--slice {part}: expected name=value"))?;
            let value: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("--slice {part}: `{value}` is not a number"))?;
            set(name.trim(), value)?;
        }
    }
    Ok(idx)
}

/// The two axes a regime map shows: t_source × tau0 when both are swept, else the first two.
fn map_axes(sweep: &Sweep) -> Option<(usize, usize)> {
    match (sweep.axis_of("t_source"), sweep.axis_of("tau0")) {
        (Some(x), Some(y)) => Some((x, y)),
        _ if sweep.axes.len() >= 2 => Some((0, 1)),
        _ => None,
    }
}

pub fn sweep(args: &SweepArgs) -> Result<()> {
    let scenario = load_scenario(Some(&args.scenario), &args.set)?;
    for w in &scenario.warnings {
        eprintln!("fre: warning: {w}");
    }
    let sweep = Sweep::from_scenario(&scenario)?;
    let slice = parse_slice(&sweep, args.slice.as_deref(), &sweep.slice)?;
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, e.adapter.as_deref())?;
    let backend_name = backend.describe();
    eprintln!(
        "fre: sweep {} ({} instances over {}) on {backend_name}",
        scenario.name,
        sweep.len(),
        sweep
            .axes
            .iter()
            .map(|a| format!("{} × {}", a.param, a.values.len()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name));
    let staged = StagedDir::new(&out)?;

    // Run, streaming the records to disk chunk by chunk.
    let records_path = staged.file("records.csv");
    let mut writer = std::io::BufWriter::new(
        std::fs::File::create(&records_path)
            .with_context(|| format!("cannot create {}", records_path.display()))?,
    );
    writer.write_all(records_header(&sweep).as_bytes())?;
    let outcome = run_sweep(&sweep, &scenario.regimes, &backend, !args.quiet, |chunk| {
        write_record_rows(
            &mut writer,
            &sweep,
            chunk.start,
            chunk.records,
            chunk.regimes,
        )
        .with_context(|| format!("cannot write {}", records_path.display()))
    })?;
    writer.flush()?;
    drop(writer);

    // Analysis.
    let mut counts: BTreeMap<&'static str, usize> = BTreeMap::new();
    for r in &outcome.regimes {
        *counts.entry(r.name()).or_default() += 1;
    }
    let front: &[FrontPoint] = &outcome.front;
    let knee_point = knee(front);
    let boundaries = find_boundaries(
        &sweep,
        &outcome.regimes,
        &scenario.regimes,
        &backend,
        &slice,
    )?;
    let mut files = vec!["records.csv", "summary.json", "pareto.csv", "pareto.png"];

    staged.write(
        "pareto.csv",
        pareto_csv(&sweep, front, knee_point).as_bytes(),
    )?;
    let color_axis = sweep.axis_of("kd").unwrap_or(0);
    draw_pareto(
        &staged.file("pareto.png"),
        &sweep,
        &outcome.objectives,
        front,
        knee_point,
        color_axis,
        &format!(
            "{}: effort vs accuracy, {} runs, front of {}",
            scenario.name,
            sweep.len(),
            front.len()
        ),
    )?;
    let slice_text = |skip: &[usize]| {
        sweep
            .axes
            .iter()
            .enumerate()
            .filter(|(k, _)| !skip.contains(k))
            .map(|(k, a)| format!("{} = {}", a.param, a.values[slice[k]]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let map = map_axes(&sweep);
    if let Some((x, y)) = map {
        let at = slice_text(&[x, y]);
        let title = if at.is_empty() {
            format!("{}: regimes", scenario.name)
        } else {
            format!("{}: regimes at {at}", scenario.name)
        };
        let view = MapView {
            x_axis: x,
            y_axis: y,
            slice: &slice,
        };
        draw_regime_map(
            &staged.file("regimes.png"),
            &sweep,
            &outcome.regimes,
            &view,
            Some(&boundaries),
            &title,
        )?;
        files.push("regimes.png");
    }
    if !boundaries.stall.is_empty() || !boundaries.collapse.is_empty() {
        staged.write("boundaries.csv", boundaries_csv(&boundaries).as_bytes())?;
        staged.write(
            "boundaries.json",
            serde_json::to_string_pretty(&boundaries)?.as_bytes(),
        )?;
        files.extend(["boundaries.csv", "boundaries.json"]);
        if boundaries.stall.iter().any(|p| p.across.is_some())
            || boundaries.collapse.iter().any(|p| p.across.is_some())
        {
            draw_boundaries(
                &staged.file("boundaries.png"),
                &boundaries,
                &format!("{}: simulated and analytic boundaries", scenario.name),
            )?;
            files.push("boundaries.png");
        }
    }
    if sweep.axes.len() == 1 {
        let stall_at = boundaries.stall.first().map(|p| p.refined);
        draw_curves(
            &staged.file("curves.png"),
            &sweep.axes[0].label(),
            &outcome.curve,
            stall_at,
            &format!(
                "{}: EM fraction, load efficiency and speed error",
                scenario.name
            ),
        )?;
        files.push("curves.png");
    }

    let knee_summary = knee_point.map(|k| KneeSummary {
        index: k.index,
        values: sweep
            .axes
            .iter()
            .map(|a| a.param.as_str())
            .zip(sweep.values(k.index))
            .collect(),
        e_ctrl: k.e_ctrl,
        eps_omega: k.eps_omega,
    });
    let summary = SweepSummary {
        scenario: &scenario.name,
        description: &scenario.description,
        origin: &scenario.origin,
        backend: backend_name.clone(),
        instances: sweep.len(),
        axes: &sweep.axes,
        seconds: outcome.seconds,
        instances_per_second: sweep.len() as f64 / outcome.seconds.max(1e-9),
        regime_counts: counts.clone(),
        pareto_front_size: front.len(),
        knee: knee_summary,
        map_axes: map.map(|(x, y)| (sweep.axes[x].param.as_str(), sweep.axes[y].param.as_str())),
        slice: sweep
            .axes
            .iter()
            .zip(&slice)
            .map(|(a, &j)| (a.param.as_str(), a.values[j]))
            .collect(),
        boundaries: &boundaries,
        files: files.clone(),
    };
    staged.write(
        "summary.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let dir = staged.commit()?;

    // The short report.
    println!(
        "{}: {} instances on {backend_name} in {:.1} s",
        scenario.name,
        sweep.len(),
        outcome.seconds
    );
    for r in Regime::ALL {
        if let Some(c) = counts.get(r.name()) {
            println!("  {:<17} {c}", r.name());
        }
    }
    if let Some(k) = knee_point {
        println!(
            "  knee: {} (E_ctrl {:.1} J, ε_ω {:.3} rad/s), front of {}",
            sweep.describe(k.index),
            k.e_ctrl,
            k.eps_omega,
            front.len()
        );
    }
    // Many columns: show the one at the slice; boundaries.csv has them all.
    let pick = |points: &[crate::explore::boundaries::BoundaryPoint],
                across: Option<usize>|
     -> Vec<usize> {
        if points.len() <= 3 {
            return (0..points.len()).collect();
        }
        let target = across.map(|a| sweep.axes[a].values[slice[a]]);
        (0..points.len())
            .min_by(|&i, &j| {
                let d = |k: usize| (points[k].across.unwrap_or(0.0) - target.unwrap_or(0.0)).abs();
                d(i).total_cmp(&d(j))
            })
            .into_iter()
            .collect()
    };
    for p in pick(&boundaries.stall, sweep.axis_of("t_source"))
        .into_iter()
        .map(|i| &boundaries.stall[i])
    {
        println!(
            "  stall boundary{}: tau0* = {:.3} N m (analytic (40): {:.3}, steady-state 9.1: {:.3})",
            p.across
                .map_or(String::new(), |v| format!(" at t_source = {v}")),
            p.refined,
            p.analytic,
            p.analytic_steady_state.unwrap_or(f64::NAN)
        );
    }
    for p in pick(&boundaries.collapse, sweep.axis_of("tau0"))
        .into_iter()
        .map(|i| &boundaries.collapse[i])
    {
        println!(
            "  collapse boundary{}: t_source* = {:.2} °C (analytic: {:.2})",
            p.across
                .map_or(String::new(), |v| format!(" at tau0 = {v}")),
            p.refined,
            p.analytic
        );
    }
    if boundaries.stall.len() + boundaries.collapse.len() > 2 {
        println!(
            "  ({} stall and {} collapse boundary points in boundaries.csv; {} refinement runs in {} batches)",
            boundaries.stall.len(),
            boundaries.collapse.len(),
            boundaries.refinement_runs,
            boundaries.refinement_batches
        );
    }
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}
