//! A sweep's way from its description to its written products, shared by `fre sweep` and
//! `fre merge`: the scenario and grid a command line (or a shard's manifest) describes
//! ([`Prepared`]), the staged output folder with its records files opened before the first
//! record, and the products written once the study is analysed.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context, Result};

use super::args::{RecordsFormat, SweepArgs};
use super::load_scenario;
use crate::backend::Backend;
use crate::explore::decision::spec::DEFAULT_SEARCH_ROUNDS;
use crate::explore::identity::StudyIdentity;
use crate::explore::study::Study;
use crate::explore::sweep::Sweep;
use crate::model::regime::parse_regimes;
use crate::model::{Precision, Scenario};
use crate::report::products::records_writer::RecordsWriter;
use crate::report::products::sweep_products::{write_products, StudyInfo};
use crate::report::text::sweep_text::sweep_summary;
use crate::store::output_dir::{Owner, StagedDir};
use crate::store::provenance::Provenance;
use crate::store::shard_files::Manifest;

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
    /// The scenario, with its `--set` overrides.
    pub scenario: Scenario,
    /// Its sweep, with `--feasible` applied.
    pub sweep: Sweep,
    /// The map's slice, an index into each axis's values.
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
    search: bool,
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
    if search {
        if sweep.refine.is_some() {
            bail!(
                "--search (--refine): searches past the grid from a decision's answer; {} refines \
                 its map instead (sweep.refine), which has no decision: drop --search",
                scenario.origin
            );
        }
        let Some(decision) = &mut sweep.decision else {
            bail!(
                "--search (--refine): {} has no decision to search from (name condition axes, or \
                 give the sweep a `decision` section)",
                scenario.origin
            );
        };
        decision.search_rounds.get_or_insert(DEFAULT_SEARCH_ROUNDS);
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
        m.search,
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

/// The staged output folder of a whole sweep (or a merge), its provenance and its records
/// files, opened before the first record arrives.
pub fn open_output<'a>(
    run: &'a Prepared,
    out: &Path,
    format: RecordsFormat,
) -> Result<(StagedDir, Provenance<'a>, RecordsWriter)> {
    let staged = StagedDir::new(out, Owner::sweep(&run.scenario.name))?;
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
            records: &records.files,
            explorer: &records.sample,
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

/// A shard's manifest as `args` ran `run` on `backend`, its part's own fields left empty.
pub fn manifest_template(args: &SweepArgs, run: &Prepared, backend: &Backend) -> Manifest {
    Manifest::template(
        run.identity(backend.kind(), backend.precision()),
        &args.origin(),
        backend.describe(),
    )
}
