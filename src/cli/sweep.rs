//! `fre sweep SCENARIO`: parses the arguments, runs the study of the scenario's `sweep` section
//! (`explore::study`) with the records streamed to `report::records_writer` and a progress bar,
//! has `report::sweep_products` write the rest under `results/<name>/`, and prints
//! `report::sweep_text`'s short report.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use super::args::SweepArgs;
use super::load_scenario;
use crate::backend::Backend;
use crate::explore::study::run_study;
use crate::explore::sweep::{parse_feasible, Sweep};
use crate::report::output_dir::StagedDir;
use crate::report::progress::progress_bar;
use crate::report::provenance::Provenance;
use crate::report::records_writer::RecordsWriter;
use crate::report::sweep_products::{write_products, StudyInfo};
use crate::report::sweep_text::sweep_summary;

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
    let mut records = RecordsWriter::create(
        &staged,
        &sweep,
        &provenance,
        args.format.csv(),
        args.format.parquet(),
    )?;
    let bar = progress_bar(sweep.len(), "instances", !args.quiet);
    let study = run_study(&sweep, &scenario.regimes, &backend, &slice, |chunk| {
        bar.set_position((chunk.start + chunk.records.len()) as u64);
        records.write(&sweep, &chunk)
    })?;
    bar.finish_and_clear();
    let records = records.finish()?;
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
    print!(
        "{}",
        sweep_summary(&scenario.name, &backend_name, &sweep, &study, &slice)
    );
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}
