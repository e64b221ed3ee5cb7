//! `fre run`: one design, its table, and `results/<name>/{summary.json, trace.csv, traces.png}`.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::args::RunArgs;
use super::load_scenario;
use super::settings::Settings;
use crate::backend::Backend;
use crate::explore::horizon::HorizonSpec;
use crate::model::classify;
use crate::model::trace::{bounded_every, MAX_TRACE_ROWS};
use crate::report::figures::trace_plot::draw_traces;
use crate::report::products::run_files::{summary_json, trace_csv, RunMetrics, RunSummary};
use crate::report::products::table::run_table;
use crate::store::output_dir::{Owner, StagedDir};
use crate::store::provenance::Provenance;

pub fn run(args: &RunArgs, settings: &Settings) -> Result<()> {
    let mut scenario = load_scenario(args.scenario.as_deref(), &args.set)?;
    for w in &scenario.warnings {
        eprintln!("fre: warning: {w}");
    }
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
    let backend_name = backend.describe();
    eprintln!("fre: backend {backend_name}");
    // The dense trace comes from the CPU backend in the same precision (the kernel returns
    // summary records only); on the GPU the table and summary.json are the kernel's record.
    let precision = backend.precision();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name));
    let staged = StagedDir::new(&out, Owner::run(&scenario.name))?;
    // --until settled: the horizon the run stops at, found as a sweep's horizon finds it; the
    // record and the trace below are then those of a direct run to it.
    let mut stop = None;
    if let Some(max_s) = args.max_s {
        // JSON has no NaN or infinity (they would read as null): refused here, by name.
        if !max_s.is_finite() {
            anyhow::bail!("--max-s: {max_s} is not a finite number of seconds");
        }
        let spec = HorizonSpec::parse(
            &serde_json::json!({"until": "settled", "min_s": scenario.params.t_end, "max_s": max_s}),
            scenario.params.dt,
            false,
        )
        .map_err(|m| anyhow::anyhow!("--max-s: {m}"))?;
        spec.check(&scenario.params)
            .map_err(|e| anyhow::anyhow!("--max-s: {e}"))?;
        let (ext, _) = spec.run(
            std::slice::from_ref(&scenario.params),
            &scenario.regimes,
            &backend,
        )?;
        scenario.params.t_end = ext[0].t_end_s;
        stop = Some(ext[0].stop);
        eprintln!(
            "fre: stopped at t = {} s: {}",
            ext[0].t_end_s,
            ext[0].stop.name()
        );
    }
    let mut provenance = Provenance::of(&scenario, &scenario.params);
    let every = bounded_every(&scenario.params, args.trace_every);
    if every != args.trace_every {
        eprintln!(
            "fre: note: {} steps; trace.csv keeps one step in {every} ({} rows at most)",
            scenario.params.n_steps(),
            MAX_TRACE_ROWS
        );
    }
    let trace = backend.traced_run(&scenario.params, every)?;
    let record = &trace.record;
    let regime = classify(record, &scenario.params, &scenario.regimes);
    let metrics = RunMetrics::new(record, regime, scenario.params.t_end);
    print!("{}", run_table(&scenario.name, &backend_name, &metrics));

    provenance.finish();
    let summary = RunSummary {
        scenario: &scenario.name,
        description: &scenario.description,
        backend: &backend_name,
        precision: precision.name(),
        metrics: &metrics,
        record,
        provenance,
        regime_thresholds: &scenario.regimes,
        stop_reason: stop.map(|s| s.name()),
        notes: &scenario.notes,
        warnings: &scenario.warnings,
    };
    staged.write("summary.json", summary_json(&summary)?.as_bytes())?;
    staged.write("trace.csv", trace_csv(&trace).as_bytes())?;
    let title = format!(
        "fre run {} ({}, {})",
        scenario.name,
        precision.name(),
        regime
    );
    draw_traces(
        &staged.file("traces.png"),
        &trace,
        scenario.params.omega_target,
        &title,
    )?;
    let dir = staged.commit()?;
    println!(
        "wrote {}",
        display_files(&dir, &["summary.json", "trace.csv", "traces.png"])
    );
    Ok(())
}

fn display_files(dir: &Path, names: &[&str]) -> String {
    names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
