//! `fre sweep SCENARIO` for a scenario whose sweep has a `refine` section: runs the refinement
//! (`explore::refine`) round by round and has `report::products::refine_products` write its records, its
//! finest map, its boundary cells and its summary under `results/<name>/`. As a shard of a job
//! array it shares every round's points with the other shards in their shared folder
//! (`store::refine_shard_files`), and `fre merge` ([`merge_refined`]) writes the products.

use std::path::Path;

use anyhow::{bail, Result};

use super::args::{MergeArgs, RecordsFormat, SweepArgs};
use super::sweep_output::{manifest_template, prepare_manifest, Prepared};
use crate::backend::Backend;
use crate::explore::refine::{on_backend, run_refined, RefinedStudy};
use crate::explore::shard::Shard;
use crate::report::products::records_writer::RecordsWriter;
use crate::report::products::refine_products::{
    refined_text, write_refined_products, write_refined_records, RefineInfo,
};
use crate::store::output_dir::{set_interrupt_note, Owner, StagedDir};
use crate::store::provenance::Provenance;
use crate::store::refine_shard_files::{parts_count, RoundParts};
use crate::store::shard_files::{round_stem, Manifest, MANIFEST_SUFFIX, ROUND_PART_PREFIX};

/// Runs the refined sweep `run` on `backend` into `out`: whole, or as shard `shard`.
pub fn sweep_refined(
    args: &SweepArgs,
    run: &Prepared,
    backend: &Backend,
    out: &Path,
    shard: Option<Shard>,
) -> Result<()> {
    if args.split.resume {
        bail!(
            "--resume: {} refines its map (sweep.refine), which is not journaled: run it again \
             without --resume (as shards of a job array it goes on from the rounds' parts \
             present)",
            run.scenario.origin
        );
    }
    if let Some(shard) = shard {
        return refined_shard(args, run, backend, out, shard);
    }
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let (staged, provenance, records) = open_refined(run, out, args.format)?;
    let quiet = args.quiet;
    let study = run_refined(
        sweep,
        &scenario.regimes,
        on_backend(sweep, &scenario.regimes, backend, |round, points| {
            if !quiet {
                eprintln!("fre: refine round {round}: {points} points");
            }
        }),
    )?;
    finish_refined(
        run,
        &backend.describe(),
        staged,
        provenance,
        records,
        &study,
    )
}

/// The staged output folder of a refined map, its provenance and its records files, opened
/// before the first round runs (a folder fre may not write is refused before any work).
fn open_refined<'a>(
    run: &'a Prepared,
    out: &Path,
    format: RecordsFormat,
) -> Result<(StagedDir, Provenance<'a>, RecordsWriter)> {
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let staged = StagedDir::new(out, Owner::sweep(&scenario.name))?;
    let provenance = Provenance::of(scenario, &(&sweep.base, &sweep.axes));
    let fine = sweep.fine();
    let mut records =
        RecordsWriter::create(&staged, &fine, &provenance, format.csv(), format.parquet())?;
    // A refined map runs a part of its finest grid, how large a part is known only at its end:
    // the explorer's sample adapts its stride as the runs come.
    records.expect_records(&fine, 0);
    Ok((staged, provenance, records))
}

/// Writes a refinement's records and products, commits the folder and prints the short
/// report: the end of a whole refined sweep and of a merge of its shards.
fn finish_refined(
    run: &Prepared,
    backend_name: &str,
    staged: StagedDir,
    mut provenance: Provenance,
    mut records: RecordsWriter,
    study: &RefinedStudy,
) -> Result<()> {
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    write_refined_records(&mut records, study)?;
    let names = records.finish()?;
    provenance.finish();
    let files = write_refined_products(
        &staged,
        sweep,
        study,
        &RefineInfo {
            name: &scenario.name,
            description: &scenario.description,
            origin: &scenario.origin,
            backend: backend_name,
            slice: &run.slice,
        },
        &names.files,
        &names.sample,
        &provenance,
    )?;
    let dir = staged.commit()?;
    print!(
        "{}",
        refined_text(&scenario.name, backend_name, sweep, study)
    );
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}

/// Runs shard `shard` of a refined sweep: its share of every round, into the shared `out`.
fn refined_shard(
    args: &SweepArgs,
    run: &Prepared,
    backend: &Backend,
    out: &Path,
    shard: Shard,
) -> Result<()> {
    if args.format.parquet() {
        bail!(
            "--format {}: a refined map's shards write their rounds' parts as JSON lines only; \
             give --format to `fre merge`, which writes the records",
            if args.format.csv() { "both" } else { "parquet" }
        );
    }
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let template = manifest_template(args, run, backend);
    set_interrupt_note(format!(
        "the rounds' finished parts stay in {}; run the shard again to go on from them",
        out.display()
    ));
    let mut parts = RoundParts::shard(
        out,
        shard,
        template,
        sweep,
        &scenario.regimes,
        backend,
        args.quiet,
    )?;
    let study = run_refined(sweep, &scenario.regimes, |r, i, p| parts.round(r, i, p))?;
    println!(
        "shard {} of {}: the refinement is complete ({} rounds, {} runs); this shard computed \
         {} of its {} parts; once every shard is done: fre merge {}",
        shard.index,
        shard.count,
        study.per_round.len(),
        study.runs.len(),
        parts.computed.len(),
        study.per_round.len() as u64 * shard.count,
        out.display()
    );
    Ok(())
}

/// `fre merge DIR` of a refined map's shards, when `dir` holds their parts (`Ok(false)` when
/// it holds none): replays the refinement from the parts and writes the products a whole run
/// writes.
pub fn merge_refined(args: &MergeArgs) -> Result<bool> {
    let dir = &args.dir;
    let Some(count) = parts_count(dir)? else {
        return Ok(false);
    };
    // The first round's first part says how the shards were run.
    let first = dir.join(format!(
        "{}{MANIFEST_SUFFIX}",
        round_stem(0, Shard { index: 0, count })
    ));
    let text = std::fs::read_to_string(&first).map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot read it ({e}): {dir:?} holds parts of a refined map ({ROUND_PART_PREFIX}…) but not \
             round 0's of shard 0; run the shards again",
            first.display()
        )
    })?;
    let m: Manifest = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a part's manifest of fre ({e})", first.display()))?;
    // The identity holds the refinement: a scenario that lost its `refine` differs in it.
    let run = prepare_manifest(&m, dir)?;
    eprintln!(
        "fre: merge a refined map's {count} shards of {} (nothing runs: every round's records \
         are the shards')",
        run.scenario.name
    );
    let out = args.out.clone().unwrap_or_else(|| dir.join("merged"));
    let (staged, provenance, records) = open_refined(&run, &out, args.format)?;
    let mut parts = RoundParts::reader(dir, count, m.clone());
    let sweep = &run.sweep;
    let mut study = run_refined(sweep, &run.scenario.regimes, |r, i, p| parts.round(r, i, p))?;
    // The compute time is the shards'; the merge only reads.
    study.seconds = parts.seconds;
    finish_refined(&run, &m.backend, staged, provenance, records, &study)?;
    Ok(true)
}
