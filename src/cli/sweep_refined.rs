//! `fre sweep SCENARIO` for a scenario whose sweep has a `refine` section: runs the refinement
//! (`explore::refine`) round by round and has `report::refine_products` write its records, its
//! finest map, its boundary cells and its summary under `results/<name>/`.

use std::path::Path;

use anyhow::{bail, Result};

use super::args::SweepArgs;
use super::sweep::Prepared;
use crate::backend::Backend;
use crate::explore::refine::run_refined;
use crate::report::output_dir::StagedDir;
use crate::report::provenance::Provenance;
use crate::report::records_writer::RecordsWriter;
use crate::report::refine_products::{
    refined_text, write_refined_products, write_refined_records, RefineInfo,
};

/// Runs the refined sweep `run` on `backend` into `out`.
pub fn sweep_refined(
    args: &SweepArgs,
    run: &Prepared,
    backend: &Backend,
    out: &Path,
    sharded: bool,
) -> Result<()> {
    if sharded {
        bail!(
            "--shard (or a batch system's array variables): {} refines its map (sweep.refine), \
             and each round's points depend on the \
             last round's records, so its runs are not split into a job array: run it whole \
             (one process; every round is one batched ensemble on the backend)",
            run.scenario.origin
        );
    }
    if args.resume {
        bail!(
            "--resume: {} refines its map (sweep.refine), which is not journaled: run it again \
             without --resume",
            run.scenario.origin
        );
    }
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let staged = StagedDir::new(out)?;
    let mut provenance = Provenance::of(scenario, &(&sweep.base, &sweep.axes));
    let fine = sweep.fine();
    let mut records = RecordsWriter::create(
        &staged,
        &fine,
        &provenance,
        args.format.csv(),
        args.format.parquet(),
    )?;
    let quiet = args.quiet;
    let study = run_refined(sweep, &scenario.regimes, backend, |round, points| {
        if !quiet {
            eprintln!("fre: refine round {round}: {points} points");
        }
    })?;
    write_refined_records(&mut records, &study)?;
    let names = records.finish()?;
    provenance.finish();
    let backend_name = backend.describe();
    let files = write_refined_products(
        &staged,
        sweep,
        &study,
        &RefineInfo {
            name: &scenario.name,
            description: &scenario.description,
            origin: &scenario.origin,
            backend: &backend_name,
            slice: &run.slice,
        },
        &names,
        &provenance,
    )?;
    let dir = staged.commit()?;
    print!(
        "{}",
        refined_text(&scenario.name, &backend_name, sweep, &study)
    );
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}
