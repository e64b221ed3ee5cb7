//! `fre sweep SCENARIO`: parses the arguments, runs the study of the scenario's `sweep` section
//! (`explore::study`) with the records streamed to `records.csv` and a progress bar, has
//! `report::sweep_products` write the rest under `results/<name>/`, and prints the short
//! report.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use super::args::SweepArgs;
use super::load_scenario;
use crate::backend::Backend;
use crate::explore::boundaries::BoundaryPoint;
use crate::explore::study::{run_study, Study};
use crate::explore::sweep::{parse_feasible, Sweep};
use crate::model::Regime;
use crate::report::output_dir::StagedDir;
use crate::report::progress::progress_bar;
use crate::report::provenance::Provenance;
use crate::report::records_parquet::ParquetRecords;
use crate::report::sweep_files::{records_header, write_record_rows};
use crate::report::sweep_products::{write_products, StudyInfo};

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

pub fn sweep(args: &SweepArgs) -> Result<()> {
    let scenario = load_scenario(Some(&args.scenario), &args.set)?;
    for w in &scenario.warnings {
        eprintln!("fre: warning: {w}");
    }
    let mut sweep = Sweep::from_scenario(&scenario)?;
    if let Some(text) = &args.feasible {
        let names: Vec<&str> = text.split(',').filter(|s| !s.trim().is_empty()).collect();
        sweep.feasible = parse_feasible(&names).map_err(|m| anyhow::anyhow!("--feasible: {m}"))?;
    }
    let slice = parse_slice(&sweep, args.slice.as_deref(), &sweep.slice)?;
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, e.adapter.as_deref())?;
    let backend_name = backend.describe();
    eprintln!(
        "fre: sweep {} ({} instances over {}, t = {} s) on {backend_name}",
        scenario.name,
        sweep.len(),
        sweep
            .axes
            .iter()
            .map(|a| format!("{} × {}", a.param, a.values.len()))
            .collect::<Vec<_>>()
            .join(", "),
        sweep.base.t_end
    );
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name));
    let staged = StagedDir::new(&out)?;

    // Run and analyse, streaming the records to disk chunk by chunk.
    let mut provenance = Provenance::of(&scenario, &(&sweep.base, &sweep.axes));
    let records_path = staged.file("records.csv");
    let mut csv = if args.format.csv() {
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(&records_path)
                .with_context(|| format!("cannot create {}", records_path.display()))?,
        );
        w.write_all(records_header(&sweep).as_bytes())?;
        Some(w)
    } else {
        None
    };
    let mut parquet = if args.format.parquet() {
        Some(ParquetRecords::create(
            &staged.file("records.parquet"),
            &sweep,
            &provenance,
        )?)
    } else {
        None
    };
    let bar = progress_bar(sweep.len(), "instances", !args.quiet);
    let study = run_study(&sweep, &scenario.regimes, &backend, &slice, |chunk| {
        bar.set_position((chunk.start + chunk.records.len()) as u64);
        if let Some(w) = &mut csv {
            write_record_rows(w, &sweep, chunk.start, chunk.records, chunk.predicates)
                .with_context(|| format!("cannot write {}", records_path.display()))?;
        }
        if let Some(p) = &mut parquet {
            p.write_chunk(&sweep, chunk.start, chunk.records, chunk.predicates)?;
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    if let Some(mut w) = csv {
        w.flush()?;
    }
    if let Some(p) = parquet {
        p.finish()?;
    }
    let records: Vec<&str> = [
        (args.format.csv(), "records.csv"),
        (args.format.parquet(), "records.parquet"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect();
    provenance.finish();
    let files = write_products(
        &staged,
        &sweep,
        &study,
        &StudyInfo {
            name: &scenario.name,
            description: &scenario.description,
            origin: &scenario.origin,
            backend: &backend_name,
            slice: &slice,
            provenance,
            records: &records,
        },
    )?;
    let dir = staged.commit()?;
    print_report(&scenario.name, &backend_name, &sweep, &study, &slice);
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}

/// The short report on stdout.
fn print_report(name: &str, backend: &str, sweep: &Sweep, study: &Study, slice: &[usize]) {
    let out = &study.outcome;
    println!(
        "{name}: {} instances on {backend} in {:.1} s (t = {} s; {:.1} % settled)",
        sweep.len(),
        out.seconds,
        sweep.base.t_end,
        100.0 * study.settled_share
    );
    for r in Regime::ALL {
        if let Some(c) = study.counts.get(&r) {
            println!("  {:<17} {c}", r.name());
        }
    }
    let feasible = sweep.feasible_names().join(", ");
    // With condition axes the front over every cell mixes conditions; the robust knee below is
    // the design answer.
    let mixed = if sweep.conditions.is_empty() {
        ""
    } else {
        ", over every cell, conditions mixed"
    };
    match study.knee {
        Some(k) => println!(
            "  knee of the feasible front ({feasible}{mixed}): {} (E_ctrl {:.1} J, ε_ω {:.3} rad/s), front of {}",
            sweep.describe(k.index),
            k.e_ctrl,
            k.eps_omega,
            out.front.len()
        ),
        None => println!("  {}", study.no_knee_reason(sweep).unwrap_or_default()),
    }
    if let Some(k) = study.knee_unfiltered {
        if Some(k.index) != study.knee.map(|k| k.index) {
            println!(
                "  (the front of every run, infeasible included, would put the knee at {}: {})",
                sweep.describe(k.index),
                out.regimes[k.index]
            );
        }
    }
    if let Some(r) = &study.robust {
        let design = sweep.design_axes();
        println!(
            "  envelope: {} of {} conditions have a feasible design; {} of {} designs are feasible somewhere",
            r.envelope,
            r.conditions,
            r.scores.len(),
            r.designs
        );
        match r.knee_score() {
            Some(s) => println!(
                "  robust knee: {} (feasible at {} of {} envelope conditions, {:.0} %; worst ε_ω {:.3} rad/s, mean E_ctrl {:.1} J; best share {:.0} %)",
                sweep.describe_axes(sweep.cell_index(s.design, 0), &design),
                s.feasible_conditions,
                r.envelope,
                100.0 * s.share,
                s.worst_eps_omega,
                s.mean_e_ctrl,
                100.0 * r.best_share
            ),
            None => println!("  robust knee: none (no design is feasible anywhere)"),
        }
        if let Some(c) = r.knee_cost {
            println!(
                "  against each condition's own knee, where it is feasible ({} conditions, the same design at {}): {:+.1} J E_ctrl and {:+.3} rad/s ε_ω on average, at most {:+.3} rad/s",
                c.conditions, c.same_design, c.mean_extra_e_ctrl, c.mean_extra_eps_omega, c.max_extra_eps_omega
            );
        }
    }
    // Many columns: show the one at the slice; boundaries.csv has them all.
    let pick = |points: Vec<&BoundaryPoint>, across: Option<usize>| -> Vec<BoundaryPoint> {
        if points.len() <= 3 {
            return points.into_iter().cloned().collect();
        }
        let target = across.map_or(0.0, |a| sweep.axes[a].values[slice[a]]);
        let d = |p: &BoundaryPoint| (p.across.unwrap_or(0.0) - target).abs();
        points
            .into_iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .into_iter()
            .cloned()
            .collect()
    };
    let b = &study.boundaries;
    let ts = sweep.axis_of("t_source");
    let tau = sweep.axis_of("tau0");
    for (label, boundary, across, unit, analytic) in [
        ("stall boundary tau0*", &b.stall, ts, "N m", "analytic (40)"),
        (
            "underspeed onset tau0",
            &b.underspeed,
            ts,
            "N m",
            "steady-state 9.1",
        ),
        (
            "collapse boundary t_source*",
            &b.collapse,
            tau,
            "°C",
            "analytic",
        ),
    ] {
        for p in pick(boundary.first_crossings().collect(), across) {
            let at = match (p.across, across) {
                (Some(v), Some(a)) => format!(" at {} = {v}", sweep.axes[a].param),
                _ => String::new(),
            };
            let extra = if p.crossings > 1 {
                format!(" (crosses {} times in this column)", p.crossings)
            } else {
                String::new()
            };
            println!(
                "  {label}{at} = {:.3} {unit} ({analytic}: {:.3}){extra}",
                p.refined, p.analytic
            );
        }
    }
    let points: usize = b.each().iter().map(|(_, x)| x.points.len()).sum();
    if points > 3 {
        println!(
            "  ({points} boundary crossings in boundaries.csv; {} refinement runs in {} batches)",
            b.refinement_runs, b.refinement_batches
        );
    }
}
