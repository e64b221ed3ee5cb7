//! `fre sweep SCENARIO`: parses the arguments, runs the study of the scenario's `sweep` section
//! (`explore::study`) with the records streamed to `report::products::records_writer` and a progress bar,
//! has `report::products::sweep_products` write the rest under `results/<name>/`, and prints
//! `report::text::sweep_text`'s short report. With `--shard I/N` (or a batch system's array
//! variables) it runs one shard's index range and writes its part and manifest instead
//! (`store::shard_files`); `fre merge` ends such a sweep.

use std::path::PathBuf;

use anyhow::{bail, Result};

use super::args::SweepArgs;
use super::settings::Settings;
use super::shard_run::{run_shard, ShardRun};
use super::split::shard_note;
use super::sweep_output::{finish, manifest_template, open_output, prepare};
use super::Tap;
use crate::backend::Backend;
use crate::explore::study::run_study_resuming;
use crate::report::text::progress::progress_bar;
use crate::store::output_dir::resolve_out;
use crate::store::provenance::Provenance;

pub fn sweep(args: &SweepArgs, settings: &Settings, mut tap: Option<Tap<'_>>) -> Result<()> {
    let shard = args.split.shard()?;
    let run = prepare(
        &args.scenario,
        &args.set,
        args.feasible.as_deref(),
        args.slice.as_deref(),
        args.search,
    )?;
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
    let backend_name = backend.describe();
    // A refined map's grid is its coarse grid; the finest grid is said beside it.
    let refined = sweep.refine.as_ref().map_or(String::new(), |r| {
        let fine = sweep.fine();
        format!(
            ", refined {} levels to {} points at most",
            r.levels,
            fine.len()
        )
    });
    eprintln!(
        "fre: sweep {} ({} instances over {}{refined}, t = {} s) on {backend_name}{}",
        scenario.name,
        sweep.len(),
        sweep
            .axes
            .iter()
            .map(|a| format!("{} × {}", a.param, a.values.len()))
            .collect::<Vec<_>>()
            .join(", "),
        sweep.base.t_end,
        shard_note(shard)
    );
    let out = resolve_out(
        &args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name)),
    )?;
    if let Some(shard) = shard {
        // A refined map's first round is its coarse grid, shared as a grid is.
        shard
            .check_count(sweep.len() as u64)
            .map_err(|m| anyhow::anyhow!("--shard {}/{}: {m}", shard.index, shard.count))?;
    }
    if tap.is_some() && (shard.is_some() || sweep.refine.is_some()) {
        bail!(
            "{}: a shard's or a refined map's records are not streamed as they are written: run \
             it with the fre command and read its records files",
            scenario.origin
        );
    }
    if sweep.refine.is_some() {
        return super::sweep_refined::sweep_refined(args, &run, &backend, &out, shard);
    }
    if let Some(shard) = shard {
        let sweep = &run.sweep;
        let provenance = Provenance::of(&run.scenario, &(&sweep.base, &sweep.axes));
        return run_shard(
            sweep,
            &run.scenario.regimes,
            &backend,
            ShardRun {
                shard,
                out: &out,
                template: manifest_template(args, &run, &backend),
                provenance: &provenance,
                parquet: args.format.parquet(),
                quiet: args.quiet,
            },
        );
    }
    // Run and analyse, streaming the records to disk chunk by chunk and journaling each chunk,
    // so that an interrupted sweep resumes where it stopped.
    // The output folder is checked (and staged) first: a folder fre may not write is refused
    // before the journal is touched.
    crate::store::shard_files::refuse_shard_folder(&out)?;
    let (staged, provenance, mut records) = open_output(&run, &out, args.format)?;
    let chunk = settings.sweep_chunk;
    let journal = args.split.journal(
        &out,
        run.identity(backend.kind(), backend.precision()),
        chunk,
        sweep.len(),
    )?;
    let bar = progress_bar(sweep.len(), "instances", !args.quiet);
    let study = run_study_resuming(
        sweep,
        chunk,
        &scenario.regimes,
        &backend,
        &run.slice,
        |start, len| journal.get(start, len),
        |c| {
            bar.set_position((c.start + c.records.len()) as u64);
            journal.put(c.start, c.records, c.horizons)?;
            if let Some(tap) = tap.as_mut() {
                tap(sweep, &c)?;
            }
            records.write(sweep, &c)
        },
    )?;
    bar.finish_and_clear();
    finish(&run, &backend_name, staged, provenance, records, &study)?;
    journal.remove()
}
