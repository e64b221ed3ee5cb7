//! `fre merge DIR`: checks that DIR holds exactly shards 0..N−1 of one sweep with intact parts
//! (`store::shard_files::check_shards`), rebuilds the sweep from their manifest, reads the
//! records back in grid order into the same analysis a whole sweep runs, and writes every
//! product of `fre sweep` (records, front and knee, maps, boundaries with their bisection runs,
//! summary) to `--out`, default `DIR/merged`. Shards of `fre eval` merge into its records and
//! summary (`eval::merge_points`).

use anyhow::Result;

use super::args::MergeArgs;
use super::settings::Settings;
use super::sweep_output::{finish, open_output, prepare_manifest};
use crate::backend::Backend;
use crate::explore::run::{OutcomeBuilder, SWEEP_CHUNK};
use crate::explore::study::analyse_outcome;
use crate::model::Params;
use crate::report::text::progress::progress_bar;
use crate::store::shard_files::{check_shards, read_part};

pub fn merge(args: &MergeArgs, settings: &Settings) -> Result<()> {
    if super::sweep_refined::merge_refined(args)? {
        return Ok(());
    }
    let dir = &args.dir;
    let manifests = check_shards(dir)?;
    let m = &manifests[0];
    if m.points.is_some() {
        return super::eval::merge_points(args, &manifests);
    }
    let run = prepare_manifest(m, dir)?;
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
    let backend_name = backend.describe();
    if backend_name != m.backend {
        eprintln!(
            "fre: warning: the shards ran on {}, the merge's boundary bisection runs on \
             {backend_name}",
            m.backend
        );
    }
    eprintln!(
        "fre: merge {} shards of {} ({} instances)",
        manifests.len(),
        scenario.name,
        sweep.len()
    );
    let out = args.out.clone().unwrap_or_else(|| dir.join("merged"));
    let (staged, provenance, mut records) = open_output(&run, &out, args.format)?;
    let mut outcome = OutcomeBuilder::new(sweep, &scenario.regimes);
    let bar = progress_bar(sweep.len(), "instances", !args.quiet);
    for m in &manifests {
        read_part(dir, m, SWEEP_CHUNK, |chunk| {
            let start = outcome.next_index();
            let mut params: Vec<Params> = (start..start + chunk.records.len())
                .map(|i| sweep.point(i))
                .collect();
            // Each record is of its own horizon, where the sweep has one.
            for (p, h) in params.iter_mut().zip(chunk.horizons.iter().flatten()) {
                p.t_end = h.0;
            }
            let horizons = chunk.horizons.as_deref();
            let predicates = outcome.add(&params, &chunk.records, horizons);
            records.write(
                sweep,
                &crate::explore::run::Chunk {
                    start,
                    indices: None,
                    params: &params,
                    records: &chunk.records,
                    predicates: &predicates,
                    horizons,
                    cost: Default::default(),
                    continued: None,
                },
            )?;
            bar.set_position(outcome.next_index() as u64);
            Ok(())
        })?;
    }
    bar.finish_and_clear();
    // The compute time is the shards'; the merge only reads.
    let outcome = outcome.finish(manifests.iter().map(|m| m.seconds).sum());
    let study = analyse_outcome(sweep, &scenario.regimes, &backend, &run.slice, outcome)?;
    finish(&run, &backend_name, staged, provenance, records, &study)
}
