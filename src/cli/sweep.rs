//! `fre sweep SCENARIO`: parses the arguments, runs the study of the scenario's `sweep` section
//! (`explore::study`) with the records streamed to `report::records_writer` and a progress bar,
//! has `report::sweep_products` write the rest under `results/<name>/`, and prints
//! `report::sweep_text`'s short report. With `--shard I/N` (or a batch system's array
//! variables) it runs one shard's index range and writes its part and manifest instead
//! (`report::shard_files`); `fre merge` ends such a sweep.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::args::{RecordsFormat, SweepArgs};
use super::load_scenario;
use super::settings::Settings;
use crate::backend::Backend;
use crate::explore::decision_spec::DEFAULT_REFINE_ROUNDS;
use crate::explore::identity::StudyIdentity;
use crate::explore::run::run_range;
use crate::explore::shard::Shard;
use crate::explore::study::{run_study_resuming, Study};
use crate::explore::sweep::Sweep;
use crate::model::regime::parse_regimes;
use crate::model::{Precision, Scenario};
use crate::report::journal::{Journal, JournalHeader};
use crate::report::output_dir::{resolve_out, set_interrupt_note, StagedDir};
use crate::report::progress::progress_bar;
use crate::report::provenance::{utc, Provenance};
use crate::report::records_parquet::ParquetRecords;
use crate::report::records_writer::RecordsWriter;
use crate::report::shard_files::{parquet_part_name, Manifest, PartWriter};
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
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| format!("--slice {part}: `{value}` is not a finite number"))?;
            set(name.trim(), value)?;
        }
    }
    Ok(idx)
}

/// A sweep as its command line describes it: the scenario, its grid and the slice.
pub struct Prepared {
    pub scenario: Scenario,
    pub sweep: Sweep,
    pub slice: Vec<usize>,
}

impl Prepared {
    /// The study this sweep is when its records come from a backend of `kind` in `precision`.
    pub fn identity(&self, kind: &str, precision: Precision) -> StudyIdentity {
        StudyIdentity::of(
            &self.scenario.name,
            &self.sweep,
            &self.scenario.regimes,
            &self.slice,
            kind,
            precision,
        )
    }
}

/// Loads the scenario with its `--set` overrides and builds its sweep, with `--feasible` and
/// `--slice` applied: what `fre sweep` and `fre merge` (from a shard's manifest) both run.
pub fn prepare(
    scenario: &Path,
    set: &[String],
    feasible: Option<&str>,
    slice: Option<&str>,
    refine: bool,
) -> Result<Prepared> {
    let scenario = load_scenario(Some(scenario), set)?;
    for w in &scenario.warnings {
        eprintln!("fre: warning: {w}");
    }
    let mut sweep = Sweep::from_scenario(&scenario)?;
    // An override of a swept parameter would be overwritten at every grid point.
    for arg in set {
        let name = arg.split_once('=').map_or(arg.as_str(), |(n, _)| n).trim();
        if sweep.axis_of(name).is_some() {
            bail!(
                "--set {arg}: `{name}` is a sweep axis, whose values replace it at every grid \
                 point: edit the axis in the scenario, or drop the --set"
            );
        }
    }
    if let Some(text) = feasible {
        let names: Vec<&str> = text.split(',').filter(|s| !s.trim().is_empty()).collect();
        sweep.feasible = parse_regimes(&names).map_err(|m| anyhow::anyhow!("--feasible: {m}"))?;
    }
    if refine {
        if sweep.refine.is_some() {
            bail!(
                "--refine: refines a decision's answer past the grid; {} refines its map instead \
                 (sweep.refine), which has no decision: drop --refine",
                scenario.origin
            );
        }
        let Some(decision) = &mut sweep.decision else {
            bail!(
                "--refine: {} has no decision to refine (name condition axes, or give the sweep a \
                 `decision` section)",
                scenario.origin
            );
        };
        decision.refine_rounds.get_or_insert(DEFAULT_REFINE_ROUNDS);
    }
    let slice = parse_slice(&sweep, slice, &sweep.slice)?;
    Ok(Prepared {
        scenario,
        sweep,
        slice,
    })
}

/// The sweep a shard's manifest (of the shards in `dir`) says it ran, rebuilt as `fre merge`
/// reads it now from its scenario file (the one named as given where it exists from here, else
/// its absolute path). Err, naming what differs, when the scenario or fre changed since: the
/// study rebuilt is not the shards', or its grid has another size than the manifest's `total`
/// (for a refined map's round-0 part, its coarse grid).
pub fn prepare_manifest(m: &Manifest, dir: &Path) -> Result<Prepared> {
    let scenario_file = if Path::new(&m.scenario).exists() {
        &m.scenario
    } else {
        &m.scenario_abs
    };
    let run = prepare(
        Path::new(scenario_file),
        &m.set,
        m.feasible.as_deref(),
        m.slice.as_deref(),
        m.refine,
    )?;
    // The scenario as it reads now, computed as the shards were.
    let now = run.identity(&m.study.backend, m.study.precision);
    let why = m.study.differences(&now);
    let points = run.sweep.len() as u64;
    if !why.is_empty() || points != m.total {
        bail!(
            "{}: the shards ran another study than {} with {:?} gives now ({} points then, {} \
             now): it differs in {} (shards vs now); the scenario or fre changed since: rerun \
             the shards",
            dir.display(),
            scenario_file,
            m.set,
            m.total,
            points,
            if why.is_empty() {
                "the grid's size".into()
            } else {
                why.join("; ")
            }
        );
    }
    Ok(run)
}

pub fn sweep(args: &SweepArgs, settings: &Settings) -> Result<()> {
    if args.shard_count.is_some() && args.shard.is_some() {
        bail!("--shard-count: give the count in --shard I/N, or --shard-count with the batch system's index, not both");
    }
    let shard = match &args.shard {
        Some(text) => Some(Shard::parse(text).map_err(|m| anyhow::anyhow!("--shard {m}"))?),
        None => Shard::from_env(super::settings::var, args.shard_count)
            .map_err(|m| anyhow::anyhow!("{m}"))?,
    };
    if shard.is_some() && args.resume {
        // As `--shard` with `--resume` is refused: a shard writes its part whole at the end.
        bail!(
            "--resume: this is a shard (from the batch system's array variables), and a shard \
             is rerun whole, not resumed: drop --resume"
        );
    }
    let run = prepare(
        &args.scenario,
        &args.set,
        args.feasible.as_deref(),
        args.slice.as_deref(),
        args.refine,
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
        shard.map_or(String::new(), |s| format!(
            ", shard {} of {}",
            s.index, s.count
        ))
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
    if sweep.refine.is_some() {
        return super::sweep_refined::sweep_refined(args, &run, &backend, &out, shard);
    }
    if let Some(shard) = shard {
        return run_shard(args, &run, &backend, shard, &out);
    }
    // Run and analyse, streaming the records to disk chunk by chunk and journaling each chunk,
    // so that an interrupted sweep resumes where it stopped.
    // The output folder is checked (and staged) first: a folder fre may not write is refused
    // before the journal is touched.
    let (staged, provenance, mut records) = open_output(&run, &out, args.format)?;
    let chunk = settings.sweep_chunk;
    let journal = Journal::open(
        &out,
        JournalHeader {
            study: run.identity(backend.kind(), backend.precision()),
            chunk,
            total: sweep.len(),
        },
        args.resume,
    )?;
    if args.resume {
        eprintln!(
            "fre: resuming from {}: {} chunks of {chunk} journaled",
            journal.dir().display(),
            journal.completed()
        );
    }
    set_interrupt_note(format!(
        "the completed chunks are journaled in {}; continue with the same command and --resume",
        journal.dir().display()
    ));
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
            records.write(sweep, &c)
        },
    )?;
    bar.finish_and_clear();
    finish(&run, &backend_name, staged, provenance, records, &study)?;
    journal.remove()
}

/// The staged output folder of a whole sweep (or a merge), its provenance and its records
/// files, opened before the first record arrives.
pub fn open_output<'a>(
    run: &'a Prepared,
    out: &Path,
    format: RecordsFormat,
) -> Result<(StagedDir, Provenance<'a>, RecordsWriter)> {
    let staged = StagedDir::new(out)?;
    let sweep = &run.sweep;
    let provenance = Provenance::of(&run.scenario, &(&sweep.base, &sweep.axes));
    let records =
        RecordsWriter::create(&staged, sweep, &provenance, format.csv(), format.parquet())?;
    Ok((staged, provenance, records))
}

/// Writes a finished study's products beside its records, commits the folder and prints the
/// short report: the end of `fre sweep` and of `fre merge`.
pub fn finish(
    run: &Prepared,
    backend_name: &str,
    staged: StagedDir,
    mut provenance: Provenance,
    records: RecordsWriter,
    study: &Study,
) -> Result<()> {
    let (scenario, sweep) = (&run.scenario, &run.sweep);
    let records = records.finish()?;
    provenance.finish();
    let files = write_products(
        &staged,
        sweep,
        study,
        &StudyInfo {
            name: &scenario.name,
            description: &scenario.description,
            origin: &scenario.origin,
            backend: backend_name,
            slice: &run.slice,
            provenance,
            records: &records,
        },
    )?;
    let dir = staged.commit()?;
    print!(
        "{}",
        sweep_summary(&scenario.name, backend_name, sweep, study, &run.slice)
    );
    println!("wrote {}/{{{}}}", dir.display(), files.join(", "));
    Ok(())
}

/// Runs one shard's index range and writes its part and manifest into the shared `out`.
fn run_shard(
    args: &SweepArgs,
    run: &Prepared,
    backend: &Backend,
    shard: Shard,
    out: &Path,
) -> Result<()> {
    let sweep = &run.sweep;
    let total = sweep.len() as u64;
    let range = shard.range(total);
    let template = manifest_template(args, run, backend);
    let started = utc(std::time::SystemTime::now());
    let t0 = std::time::Instant::now();
    let mut part = PartWriter::create(out, shard)?;
    let provenance = Provenance::of(&run.scenario, &(&sweep.base, &sweep.axes));
    let mut parquet = if args.format.parquet() {
        Some(ParquetRecords::create(
            &part.staged(&parquet_part_name(shard)),
            sweep,
            &provenance,
        )?)
    } else {
        None
    };
    let bar = progress_bar((range.end - range.start) as usize, "instances", !args.quiet);
    run_range(
        sweep,
        range.start as usize..range.end as usize,
        &run.scenario.regimes,
        backend,
        |chunk| {
            bar.set_position((chunk.start + chunk.records.len()) as u64 - range.start);
            if let Some(p) = &mut parquet {
                p.write_chunk(sweep, &chunk)?;
            }
            part.write(chunk.records, chunk.horizons)
        },
    )?;
    bar.finish_and_clear();
    let with_parquet = parquet.is_some();
    if let Some(mut p) = parquet {
        // The shard's place in its sweep, as its manifest gives it.
        p.add_metadata(
            "fre.shard",
            serde_json::json!({
                "shard": shard,
                "start": range.start,
                "end": range.end,
                "total": total,
                "study_hash": template.study_hash,
            })
            .to_string(),
        );
        p.finish()?;
    }
    let manifest = part.finish(
        Manifest {
            shard,
            start: range.start,
            end: range.end,
            total,
            seconds: t0.elapsed().as_secs_f64(),
            started_utc: started,
            finished_utc: utc(std::time::SystemTime::now()),
            ..template
        },
        with_parquet,
    )?;
    println!(
        "shard {} of {}: grid indices {}..{} of {total} written to {}; once every shard is done: fre merge {}",
        shard.index,
        shard.count,
        range.start,
        range.end,
        manifest.display(),
        out.display()
    );
    Ok(())
}

/// A shard's manifest as `args` ran `run` on `backend`: the study and how to rebuild it, the
/// fields of the shard's own part (its range, rows, checksum, times) left empty.
pub fn manifest_template(args: &SweepArgs, run: &Prepared, backend: &Backend) -> Manifest {
    let study = run.identity(backend.kind(), backend.precision());
    let scenario = args.scenario.display().to_string();
    Manifest {
        fre_version: env!("CARGO_PKG_VERSION").into(),
        study_hash: study.hash(),
        study,
        shard: Shard { index: 0, count: 1 },
        start: 0,
        end: 0,
        total: 0,
        rows: 0,
        checksum: String::new(),
        part: String::new(),
        parquet: None,
        seconds: 0.0,
        scenario_abs: std::fs::canonicalize(&args.scenario)
            .map_or(scenario.clone(), |p| p.display().to_string()),
        scenario,
        set: args.set.clone(),
        feasible: args.feasible.clone(),
        slice: args.slice.clone(),
        refine: args.refine,
        round: None,
        backend: backend.describe(),
        started_utc: String::new(),
        finished_utc: String::new(),
    }
}
