//! `fre eval POINTS`: runs every point of a CSV or Parquet file of parameter columns
//! (`store::points_files`) on the scenario's base, as a sweep runs its grid: chunk by chunk,
//! journaled (`--resume`), or one shard per array task (`--shard`, then `fre merge`). Writes
//! the records files a sweep writes (`store::records_layout`'s columns, the point list's
//! columns where a grid has its axes) and `summary.json` (`report::products::eval_products`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::args::{EvalArgs, MergeArgs};
use super::settings::Settings;
use super::shard_run::{run_shard, ShardRun};
use super::split::shard_note;
use super::Tap;
use crate::backend::Backend;
use crate::explore::identity::StudyIdentity;
use crate::explore::instances::Instances;
use crate::explore::points::{point_settings, PointSet, PointsOutcome};
use crate::explore::run::{run_chunks, Chunk, SWEEP_CHUNK};
use crate::model::{predicates, Params, Precision, Predicates, Regime, Scenario};
use crate::report::products::eval_products::{eval_text, write_eval_products, EvalInfo};
use crate::report::products::records_writer::RecordsWriter;
use crate::report::text::progress::progress_bar;
use crate::store::output_dir::{resolve_out, Owner, StagedDir};
use crate::store::provenance::Provenance;
use crate::store::shard_files::{read_part, Manifest};

/// A point list as its command line describes it: the scenario it starts from and the checked
/// points, with the regimes that count as feasible.
pub struct PreparedPoints {
    pub scenario: Scenario,
    pub points: PointSet,
    pub feasible: Vec<Regime>,
    /// The study's name: the points file's stem.
    pub name: String,
}

impl PreparedPoints {
    /// The study these points are when their records come from a backend of `kind` in
    /// `precision`.
    pub fn identity(&self, kind: &str, precision: Precision) -> StudyIdentity {
        StudyIdentity::of_points(
            &self.name,
            &self.points,
            &self.scenario.regimes,
            kind,
            precision,
        )
    }
}

/// Where `fre eval POINTS` writes without `--out`: `results/NAME.eval`, NAME the points file's
/// whole name (`sample.csv` → `results/sample.csv.eval`). A sweep's folder is named by its
/// scenario's name, which holds no `.`, so the two never meet, and `sample.csv` and
/// `sample.parquet` get two folders; two files of one name from two folders share one, and the
/// second is refused (the folder's study, `output_dir::Owner`, is the first's).
pub fn default_out(points: &Path) -> PathBuf {
    let name = points
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .unwrap_or_else(|| "points".into());
    PathBuf::from("results").join(format!("{name}.eval"))
}

/// Loads the scenario (with `--set`) and the points file, and checks every point.
pub fn prepare_points(
    scenario: Option<&Path>,
    set: &[String],
    points_file: &Path,
) -> Result<PreparedPoints> {
    let scenario = super::load_scenario(scenario, set)?;
    for w in &scenario.warnings {
        eprintln!("fre: warning: {w}");
    }
    let table = crate::store::points_files::read_table(points_file)?;
    let (horizon, feasible) = point_settings(&scenario, table.names.iter().any(|n| n == "t_end"))
        .map_err(anyhow::Error::msg)?;
    // The table read above, checked: the file is read once.
    let points = table.check(points_file, scenario.params.clone(), horizon)?;
    let name = points_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "points".into());
    Ok(PreparedPoints {
        scenario,
        points,
        feasible,
        name,
    })
}

pub fn eval(args: &EvalArgs, settings: &Settings, mut tap: Option<Tap<'_>>) -> Result<()> {
    let shard = args.split.shard()?;
    if tap.is_some() && shard.is_some() {
        anyhow::bail!(
            "a shard's records are not streamed as they are written: run it with the fre command"
        );
    }
    let run = prepare_points(args.scenario.as_deref(), &args.set, &args.points)?;
    let points = &run.points;
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
    let backend_name = backend.describe();
    eprintln!(
        "fre: eval {} ({} points over {}, on {}) on {backend_name}{}",
        args.points.display(),
        points.len(),
        points
            .varied()
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", "),
        run.scenario.origin,
        shard_note(shard)
    );
    let out = resolve_out(
        &args
            .out
            .clone()
            .unwrap_or_else(|| default_out(&args.points)),
    )?;
    let identity = run.identity(backend.kind(), backend.precision());
    let provenance = Provenance::of(&run.scenario, &(&points.base, &identity.axes));
    if let Some(shard) = shard {
        shard
            .check_count(points.len() as u64)
            .map_err(|m| anyhow::anyhow!("--shard {}/{}: {m}", shard.index, shard.count))?;
        let template = Manifest::template(identity, &args.origin(), backend.describe());
        return run_shard(
            points,
            &run.scenario.regimes,
            &backend,
            ShardRun {
                shard,
                out: &out,
                template,
                provenance: &provenance,
                parquet: args.format.parquet(),
                quiet: args.quiet,
            },
        );
    }
    crate::store::shard_files::refuse_shard_folder(&out)?;
    let staged = StagedDir::new(&out, Owner::eval(&args.points))?;
    let mut records = RecordsWriter::create(
        &staged,
        points,
        &provenance,
        args.format.csv(),
        args.format.parquet(),
    )?;
    let chunk = settings.sweep_chunk;
    let journal = args.split.journal(&out, identity, chunk, points.len())?;
    let mut outcome = PointsOutcome::new(run.feasible.clone(), points.effort());
    let bar = progress_bar(points.len(), "points", !args.quiet);
    let t0 = std::time::Instant::now();
    run_chunks(
        points,
        0..points.len(),
        chunk,
        &run.scenario.regimes,
        &backend,
        None,
        |start, len| journal.get(start, len),
        |c| {
            bar.set_position((c.start + c.records.len()) as u64);
            outcome.add(&c);
            journal.put(c.start, c.records, c.horizons)?;
            if let Some(tap) = tap.as_mut() {
                tap(points, &c)?;
            }
            records.write(points, &c)
        },
    )?;
    bar.finish_and_clear();
    finish(
        &run,
        &args.points,
        &backend_name,
        staged,
        provenance,
        records,
        &outcome,
        t0.elapsed().as_secs_f64(),
    )?;
    journal.remove()
}

/// Writes the products beside the records, commits the folder and prints the short report.
#[allow(clippy::too_many_arguments)]
fn finish(
    run: &PreparedPoints,
    points_file: &Path,
    backend_name: &str,
    staged: StagedDir,
    mut provenance: Provenance,
    records: RecordsWriter,
    outcome: &PointsOutcome,
    seconds: f64,
) -> Result<()> {
    let records = records.finish()?;
    provenance.finish();
    let shown = points_file.display().to_string();
    let info = EvalInfo {
        name: &run.name,
        description: &run.scenario.description,
        points_file: &shown,
        backend: backend_name,
        seconds,
        provenance,
        records: &records.files,
        explorer: &records.sample,
    };
    let files = write_eval_products(&staged, &run.points, outcome, &info)?;
    let dir = staged.commit()?;
    print!("{}", eval_text(&info, &run.points, outcome));
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}

/// `fre merge DIR` of `fre eval`'s shards (`manifests`, checked): rebuilds the points from the
/// manifest's files as they read now (refused, naming what differs, when the points, the
/// scenario or fre changed since), reads the parts back in order and writes what `fre eval`
/// would have written.
pub fn merge_points(args: &MergeArgs, manifests: &[Manifest]) -> Result<()> {
    let m = &manifests[0];
    let (given, absolute) = m.points.clone().context("an eval shard's manifest")?;
    let pick = |given: &str, absolute: &str| {
        if Path::new(given).exists() {
            PathBuf::from(given)
        } else {
            PathBuf::from(absolute)
        }
    };
    let points_file = pick(&given, &absolute);
    let scenario = (!m.scenario.is_empty()).then(|| pick(&m.scenario, &m.scenario_abs));
    let run = prepare_points(scenario.as_deref(), &m.set, &points_file)?;
    let now = run.identity(&m.study.backend, m.study.precision);
    let why = m.study.differences(&now);
    if !why.is_empty() {
        anyhow::bail!(
            "{}: the shards ran other points than {} gives now: it differs in {} (shards vs \
             now); the points, the scenario or fre changed since: rerun the shards",
            args.dir.display(),
            points_file.display(),
            why.join("; ")
        );
    }
    let points = &run.points;
    eprintln!(
        "fre: merge {} shards of fre eval {} ({} points)",
        manifests.len(),
        points_file.display(),
        points.len()
    );
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("merged"));
    let staged = StagedDir::new(&out, Owner::eval(&points_file))?;
    let provenance = Provenance::of(&run.scenario, &(&points.base, &now.axes));
    let mut records = RecordsWriter::create(
        &staged,
        points,
        &provenance,
        args.format.csv(),
        args.format.parquet(),
    )?;
    let mut outcome = PointsOutcome::new(run.feasible.clone(), points.effort());
    let bar = progress_bar(points.len(), "points", !args.quiet);
    let mut next = 0usize;
    for m in manifests {
        read_part(&args.dir, m, SWEEP_CHUNK, |chunk| {
            let mut params: Vec<Params> = (next..next + chunk.records.len())
                .map(|i| points.point(i))
                .collect();
            // Each record is of its own horizon, where the points run by one.
            for (p, h) in params.iter_mut().zip(chunk.horizons.iter().flatten()) {
                p.t_end = h.0;
            }
            let preds: Vec<Predicates> = chunk
                .records
                .iter()
                .zip(&params)
                .map(|(r, p)| predicates(r, p, &run.scenario.regimes))
                .collect();
            let c = Chunk {
                start: next,
                indices: None,
                params: &params,
                records: &chunk.records,
                predicates: &preds,
                horizons: chunk.horizons.as_deref(),
                cost: Default::default(),
                continued: None,
            };
            outcome.add(&c);
            records.write(points, &c)?;
            next += chunk.records.len();
            bar.set_position(next as u64);
            Ok(())
        })?;
    }
    bar.finish_and_clear();
    let backend_name = m.backend.clone();
    finish(
        &run,
        &points_file,
        &backend_name,
        staged,
        provenance,
        records,
        &outcome,
        manifests.iter().map(|m| m.seconds).sum(),
    )
}
