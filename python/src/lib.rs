//! `fre._fre`: the extension module under the `fre` Python package (python/fre/). It runs what
//! the `fre` command runs and hands the records back as Arrow streams
//! (`records_arrow`), in the records table's columns (`store::records_layout`), through
//! the Arrow C stream interface: pyarrow takes the buffers without a copy.
//!
//! Every call runs with the GIL released, on a worker thread, while the calling thread checks
//! Python's signals (`run_detached`): Ctrl-C in Python stops the work at the next batch of
//! instances (milliseconds: `fre_model::interrupt`), whether it arrives before the call, while
//! its points are checked or while they run, and raises `KeyboardInterrupt`, with nothing
//! half-written (the output folder is staged, as for the command). fre's errors are raised as `ValueError` (bad input: a column,
//! a parameter, a scenario) or `RuntimeError` (the backend), carrying fre's message.

mod records_arrow;

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use fre::backend::{Backend, BackendChoice};
use fre::cli::settings::{var, Settings};
use fre::explore::fingerprint::{fnv1a_update, FNV_OFFSET};
use fre::explore::instances::Instances;
use fre::explore::points::{point_settings, PointSet};
use fre::explore::run::{run_chunks, Chunk};
use fre::explore::sweep::Sweep;
use fre::model::interrupt;
use fre::model::trace::bounded_every;
use fre::model::{Precision, Scenario};
use fre::report::products::run_files::trace_csv;
use fre::store::provenance::Provenance;
use fre::store::records_layout::{records_columns, Source};
use records_arrow::{check_fits, check_fits_rows, RecordStream, RecordsTable};

/// Instances per chunk on the way to Python: a table's record batches are of this size.
const PY_CHUNK: usize = 4096;

/// Why a call failed: the user's input (raised as `ValueError`) or the work (`RuntimeError`).
/// (Ctrl-C is the pending `KeyboardInterrupt` itself, raised by `run_detached`.)
enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::Input(e) => PyValueError::new_err(format!("{e:#}")),
            Failure::Run(e) => PyRuntimeError::new_err(format!("{e:#}")),
        }
    }
}

/// The error the tap returns to stop a run that Ctrl-C interrupted.
#[derive(Debug)]
struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted")
    }
}

impl std::error::Error for Interrupted {}

/// Runs `work` on a worker thread with the GIL released, checking Python's signals every 50 ms
/// on this thread. A signal's exception (Ctrl-C's `KeyboardInterrupt`) sets the interrupt flag
/// of the worker's scope (`fre_model::interrupt`), which the backends poll between batches of
/// instances and the taps between chunks; the call waits for the work to stop and raises it.
/// A signal that arrived before the call (while its arguments were read) is raised before any
/// work starts.
///
/// With `progress`, the calling thread also calls `progress(done, total)` (instances whose
/// records are made, of all) whenever the count has moved, and once at the end; an exception
/// it raises stops the work as Ctrl-C does, and is raised.
fn run_detached<T: Send>(
    py: Python<'_>,
    counts: &Progress,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> Result<T, Failure> + Send,
) -> PyResult<T> {
    py.check_signals()?;
    let mut reported = (usize::MAX, usize::MAX);
    let mut report = |pending: &mut Option<PyErr>| {
        let now = counts.now();
        if let (Some(callback), None, true) = (progress, pending.as_ref(), now != reported) {
            reported = now;
            if let Err(e) = callback.call1(now) {
                *pending = Some(e);
                return true;
            }
        }
        false
    };
    let flag: interrupt::Flag = Arc::new(AtomicBool::new(false));
    std::thread::scope(|scope| {
        let scoped_flag = flag.clone();
        let handle =
            scope.spawn(move || in_a_live_pool(move || interrupt::scoped(scoped_flag, work)));
        let mut pending: Option<PyErr> = None;
        loop {
            py.detach(|| {
                let t0 = std::time::Instant::now();
                while !handle.is_finished() && t0.elapsed() < Duration::from_millis(50) {
                    std::thread::sleep(Duration::from_millis(2));
                }
            });
            if pending.is_none() {
                if let Err(e) = py.check_signals() {
                    flag.store(true, Ordering::Relaxed);
                    pending = Some(e);
                }
            }
            if report(&mut pending) {
                flag.store(true, Ordering::Relaxed);
            }
            if handle.is_finished() {
                break;
            }
        }
        let result = handle
            .join()
            .map_err(|_| PyRuntimeError::new_err("fre: the run panicked"))?;
        match (result, pending) {
            (_, Some(e)) => Err(e),
            (Ok(v), None) => Ok(v),
            (Err(f), None) => Err(f.into()),
        }
    })
}

/// How far a call's work is: instances whose records are made, of all (0 of 0 until the work
/// knows how many it runs). The work counts, the calling thread reads (`run_detached`).
#[derive(Default)]
struct Progress {
    done: AtomicUsize,
    total: AtomicUsize,
}

impl Progress {
    fn start(&self, total: usize) {
        self.total.store(total, Ordering::Relaxed);
    }

    fn add(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    fn now(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

/// The process that loaded the module: a call from another (a child of `fork`) is in a copy
/// of it whose rayon threads were not copied.
static LOADED_IN: std::sync::OnceLock<u32> = std::sync::OnceLock::new();

/// Runs `work` where its parallel iterators have threads: rayon's global pool in the process
/// that loaded the module, and a pool of its own in a child forked from it. `fork` copies only
/// the calling thread, so the global pool's workers exist in the parent alone and a child that
/// queued work on it would wait forever (`multiprocessing` with the fork start method, the
/// default on Linux up to Python 3.13).
fn in_a_live_pool<T: Send>(work: impl FnOnce() -> Result<T, Failure> + Send) -> Result<T, Failure> {
    if LOADED_IN.get().is_none_or(|&pid| pid == std::process::id()) {
        return work();
    }
    match rayon::ThreadPoolBuilder::new().build() {
        Ok(pool) => pool.install(work),
        Err(e) => Err(Failure::Run(anyhow::anyhow!(
            "fre: cannot start threads in this forked process: {e}"
        ))),
    }
}

/// The error a tap returns to stop a run whose caller was interrupted.
fn stop_if_interrupted() -> anyhow::Result<()> {
    if interrupt::requested() {
        return Err(Interrupted.into());
    }
    Ok(())
}

/// The backend `backend` (`cpu`, `gpu`, `auto`) in `precision` (`f64`, `f32`, default by the
/// backend), with the `FRE_*` settings of the environment.
fn select_backend(backend: &str, precision: Option<&str>) -> Result<Backend, Failure> {
    let choice = [BackendChoice::Cpu, BackendChoice::Gpu, BackendChoice::Auto]
        .into_iter()
        .find(|c| c.name() == backend)
        .ok_or_else(|| {
            Failure::Input(anyhow::anyhow!(
                "backend: `{backend}` is not cpu, gpu or auto"
            ))
        })?;
    let precision = precision
        .map(|p| {
            [Precision::F64, Precision::F32]
                .into_iter()
                .find(|x| x.name() == p)
                .ok_or_else(|| {
                    Failure::Input(anyhow::anyhow!("precision: `{p}` is not f64 or f32"))
                })
        })
        .transpose()?;
    let settings = Settings::read(var).map_err(Failure::Input)?;
    settings.install();
    Backend::select(choice, precision, &settings.gpu_options(None))
        .map_err(|e| Failure::Input(e.into()))
}

/// The scenario at `path` (the built-in baseline for `None`, whatever the working folder
/// holds: unlike the command, a package does not read its caller's `scenarios/`), with `set`
/// overrides.
fn scenario(path: Option<&str>, set: &[String]) -> Result<Scenario, Failure> {
    match path {
        Some(p) => fre::cli::load_scenario(Some(std::path::Path::new(p)), set),
        None => Scenario::builtin_baseline(set).map_err(Into::into),
    }
    .map_err(Failure::Input)
}

/// Where a table's records come from, begun when its work starts: `summary.json`'s provenance
/// (`store::provenance`: the fre version and commit, the scenario and its overrides, the
/// resolved parameters, the grid's hash, the CPU's SIMD path, when it started and finished),
/// with the backend and precision that ran and the seconds it took, as the table's schema
/// metadata (every value text; the non-text ones JSON).
struct Started<'a> {
    provenance: Provenance<'a>,
    t0: Instant,
}

impl<'a> Started<'a> {
    fn now(scenario: &'a Scenario, grid: &impl serde::Serialize) -> Self {
        Started {
            provenance: Provenance::of(scenario, grid),
            t0: Instant::now(),
        }
    }

    fn metadata(mut self, backend: &Backend) -> HashMap<String, String> {
        self.provenance.finish();
        let serde_json::Value::Object(fields) =
            serde_json::to_value(&self.provenance).expect("provenance is JSON")
        else {
            unreachable!("provenance is an object")
        };
        let mut out: HashMap<String, String> = fields
            .into_iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| match v {
                serde_json::Value::String(t) => (k, t),
                other => (k, other.to_string()),
            })
            .collect();
        out.insert("backend".into(), backend.describe());
        out.insert("precision".into(), backend.precision().name().into());
        out.insert(
            "seconds".into(),
            format!("{:.3}", self.t0.elapsed().as_secs_f64()),
        );
        out
    }
}

/// Runs `instances` whole on `backend` into one table, stopping at the next batch once the
/// caller is interrupted (`run_detached`); its provenance (`started`) in its schema.
fn run_table(
    instances: &(impl Instances + ?Sized),
    scenario: &Scenario,
    started: Started<'_>,
    backend: &Backend,
    progress: &Progress,
) -> Result<RecordStream, Failure> {
    check_fits(instances).map_err(Failure::Input)?;
    progress.start(instances.len());
    let mut table = RecordsTable::new(instances);
    let ran = run_chunks(
        instances,
        0..instances.len(),
        PY_CHUNK,
        &scenario.regimes,
        backend,
        // Records only: no decision reads longer runs of them here.
        None,
        |_, _| Ok(None),
        |c: Chunk<'_>| {
            stop_if_interrupted()?;
            progress.add(c.records.len());
            table.push(instances, &c)
        },
    );
    ran.map_err(|e| Failure::Run(e.into()))?;
    Ok(table.finish(started.metadata(backend)))
}

/// One design: the scenario `scenario` (default the baseline) with `set` overrides, run on
/// `backend`; its record as a one-row table, and with `trace_every` its dense trace as
/// `trace.csv`'s text (every `trace_every`-th step, bounded as `fre run` bounds it).
#[pyfunction]
#[pyo3(signature = (set, scenario=None, backend="cpu", precision=None, trace_every=None))]
fn run(
    py: Python<'_>,
    set: Vec<String>,
    scenario: Option<String>,
    backend: &str,
    precision: Option<&str>,
    trace_every: Option<u32>,
) -> PyResult<(RecordStream, Option<String>)> {
    let backend = select_backend(backend, precision)?;
    let s = self::scenario(scenario.as_deref(), &set)?;
    let counts = Progress::default();
    run_detached(py, &counts, None, || {
        // A grid of no axes is the one design.
        let one = Sweep::new(s.params.clone(), Vec::new());
        let table = run_table(&one, &s, Started::now(&s, &s.params), &backend, &counts)?;
        let trace = match trace_every {
            None => None,
            Some(every) => {
                let every = bounded_every(&s.params, every.max(1));
                // The dense trace is the CPU's in the backend's precision (`Backend::trace`).
                Some(trace_csv(&backend.trace(&s.params, every)))
            }
        };
        Ok((table, trace))
    })
}

/// The sweep of `scenario` with `set` overrides on `backend`: with `out`, exactly `fre sweep
/// SCENARIO --out OUT --format FORMAT` (every file it writes), the records also streamed here;
/// without, the grid's records only, written nowhere.
#[pyfunction]
#[pyo3(signature = (scenario, set, backend="cpu", precision=None, out=None, format="csv", progress=None))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    scenario: String,
    set: Vec<String>,
    backend: &str,
    precision: Option<&str>,
    out: Option<PathBuf>,
    format: &str,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<RecordStream> {
    let counts = Progress::default();
    fre::cli::check_records_format(format).map_err(Failure::Input)?;
    let chosen = select_backend(backend, precision)?;
    match out {
        Some(out) => {
            let mut args: Vec<String> = vec!["fre".into(), "sweep".into(), scenario.clone()];
            args.extend(["--backend".into(), backend.into(), "--quiet".into()]);
            args.extend(
                precision
                    .map(|p| ["--precision".into(), p.into()])
                    .into_iter()
                    .flatten(),
            );
            args.extend(["--format".into(), format.into(), "--out".into()]);
            args.push(out.display().to_string());
            for s in &set {
                args.extend(["--set".into(), s.clone()]);
            }
            run_detached(py, &counts, progress.as_ref(), || {
                // The scenario and its grid, for the table's provenance (the command's own is
                // in the folder's summary.json; the command itself says its warnings).
                let s = self::scenario(Some(&scenario), &set)?;
                let grid = Sweep::from_scenario(&s).map_err(|e| Failure::Input(e.into()))?;
                let started = Started::now(&s, &(&grid.base, &grid.axes));
                let table = tapped(&args, &counts)?;
                Ok(table.finish(started.metadata(&chosen)))
            })
        }
        None => {
            run_detached(py, &counts, progress.as_ref(), || {
                // As `fre sweep` reads it: an override of a swept parameter is refused.
                let run =
                    fre::cli::prepare(std::path::Path::new(&scenario), &set, None, None, false)
                        .map_err(Failure::Input)?;
                if run.sweep.refine.is_some() {
                    return Err(Failure::Input(anyhow::anyhow!(
                        "{}: a refined map (sweep.refine) is run round by round: give out= to \
                         run it as fre sweep does, and read its records files",
                        run.scenario.origin
                    )));
                }
                let started = Started::now(&run.scenario, &(&run.sweep.base, &run.sweep.axes));
                run_table(&run.sweep, &run.scenario, started, &chosen, &counts)
            })
        }
    }
}

/// Runs the command line `args` in this process with its records tapped into one table.
fn tapped(args: &[String], progress: &Progress) -> Result<RecordsTable, Failure> {
    let mut table: Option<RecordsTable> = None;
    let ran = fre::cli::run_args_tapped(args, &mut |instances, chunk| {
        stop_if_interrupted()?;
        if table.is_none() {
            check_fits(instances)?;
            progress.start(instances.len());
        }
        progress.add(chunk.records.len());
        table
            .get_or_insert_with(|| RecordsTable::new(instances))
            .push(instances, chunk)
    });
    // What the command printed is all out before the call returns (the package reads it).
    use std::io::Write;
    let _ = std::io::stdout().flush();
    ran.map_err(Failure::Input)?;
    Ok(table.expect("a sweep streams at least one chunk"))
}

/// The records of the points whose columns are `names` and whose values are `values` (float64,
/// row-major, native byte order: `len(names)` a row), each on the scenario `scenario` (default
/// the baseline) with `set` overrides; a scenario's `sweep.horizon` runs each to its own horizon,
/// as its sweep would. `origin` names the points in messages.
#[pyfunction]
#[pyo3(signature = (names, values, scenario=None, set=Vec::new(), backend="cpu", precision=None, origin="points", progress=None))]
#[allow(clippy::too_many_arguments)]
fn evaluate(
    py: Python<'_>,
    names: Vec<String>,
    // Borrowed from the `bytes` object: no copy, no per-byte conversion.
    values: &[u8],
    scenario: Option<String>,
    set: Vec<String>,
    backend: &str,
    precision: Option<&str>,
    origin: &str,
    progress: Option<Bound<'_, PyAny>>,
) -> PyResult<RecordStream> {
    let backend = select_backend(backend, precision)?;
    let s = self::scenario(scenario.as_deref(), &set)?;
    let counts = Progress::default();
    // The points are checked with the GIL released too: a few million of them take seconds,
    // in which other threads run and Ctrl-C is honoured (before any instance runs).
    run_detached(py, &counts, progress.as_ref(), || {
        let t_end_varied = names.iter().any(|n| n == "t_end");
        let (horizon, _) =
            point_settings(&s, t_end_varied).map_err(|m| Failure::Input(anyhow::anyhow!(m)))?;
        let flat: Vec<f64> = values
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("eight bytes")))
            .collect();
        // The points' hash is of their names and values' bytes, on the scenario's parameters.
        let values_hash = format!("{:016x}", fnv1a_update(FNV_OFFSET, values));
        let started = Started::now(&s, &(&s.params, &names, values_hash));
        let points_of = |flat: Vec<f64>| {
            PointSet::from_flat(origin, s.params.clone(), &names, flat, horizon.clone())
                .map_err(|e| Failure::Input(anyhow::anyhow!(e.to_string())))
        };
        // The memory check before the points' own: a table too large is refused at once, its
        // columns those of the first point's (the same names, the same horizon).
        if let Some(first) = flat.get(..names.len()).filter(|f| !f.is_empty()) {
            let rows = flat.len() / names.len();
            check_fits_rows(rows, records_columns(&points_of(first.to_vec())?).len())
                .map_err(Failure::Input)?;
        }
        let points = points_of(flat)?;
        stop_if_interrupted().map_err(Failure::Run)?;
        run_table(&points, &s, started, &backend, &counts)
    })
}

/// The `fre` command line `args` (without the program name), as the `fre` binary runs it:
/// the entry of the package's `fre` console script, whose whole process is the command (its
/// Ctrl-C handler, and its exit status: 0, or 1 for any error, 130 when interrupted).
#[pyfunction]
fn cli(py: Python<'_>, args: Vec<String>) -> u8 {
    let all = std::iter::once("fre".to_string()).chain(args);
    py.detach(|| fre::cli::command_line(all))
}

/// The number columns of a records table (`store::records_layout`) beside the varied
/// parameters' and the index: what `fre.Problem` may take as objectives.
#[pyfunction]
fn record_columns() -> Vec<String> {
    let one = Sweep::new(
        Scenario::builtin_baseline(&[])
            .expect("the baseline")
            .params,
        Vec::new(),
    );
    records_columns(&one)
        .into_iter()
        .filter(|c| matches!(c.source, Source::Record(_)))
        .map(|c| c.name)
        .collect()
}

/// The parameter table (`fre params --json`).
#[pyfunction]
fn params_json() -> String {
    fre::report::products::params_table::params_json()
}

/// A scenario's sweep as JSON: its axes (param, unit, values) and its condition axes, for
/// `fre.Problem`'s bounds and conditions. The scenario has no sweep: `null`.
#[pyfunction]
#[pyo3(signature = (scenario, set=Vec::new()))]
fn sweep_json(scenario: String, set: Vec<String>) -> PyResult<String> {
    let s = self::scenario(Some(&scenario), &set)?;
    if s.sweep.is_none() {
        return Ok("null".into());
    }
    let grid = Sweep::from_scenario(&s).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let conditions: Vec<&str> = grid
        .conditions
        .iter()
        .map(|&k| grid.axes[k].param.as_str())
        .collect();
    Ok(serde_json::json!({
        "axes": grid.axes,
        "conditions": conditions,
        "feasible": grid.feasible_names(),
    })
    .to_string())
}

/// The record column a study's effort is (`e_em_J` or `p_em_w2_W`) for points varying
/// `varied` on `scenario` (its `sweep.horizon` applies): `fre.Problem`'s default first
/// objective, by the rule the fronts of `fre sweep` and `fre eval` use.
#[pyfunction]
#[pyo3(signature = (scenario, varied, set=Vec::new()))]
fn effort_column(
    scenario: Option<String>,
    varied: Vec<String>,
    set: Vec<String>,
) -> PyResult<String> {
    let s = self::scenario(scenario.as_deref(), &set)?;
    let t_end_varied = varied.iter().any(|v| v == "t_end");
    let (horizon, _) = point_settings(&s, t_end_varied).map_err(PyValueError::new_err)?;
    let varied: Vec<&str> = varied.iter().map(String::as_str).collect();
    let effort = fre::explore::instances::effort_of(horizon.as_ref(), &varied);
    let column = fre::model::record::COLUMNS
        .iter()
        .find(|c| c.name == effort.record_column())
        .expect("the effort is a record column");
    Ok(column.header())
}

/// A scenario's resolved parameters (after `extends` and `set`) as JSON, the default scenario's
/// for `None`.
#[pyfunction]
#[pyo3(signature = (scenario=None, set=Vec::new()))]
fn base_json(scenario: Option<String>, set: Vec<String>) -> PyResult<String> {
    let s = self::scenario(scenario.as_deref(), &set)?;
    serde_json::to_string(&s.params).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

#[pymodule]
fn _fre(m: &Bound<'_, PyModule>) -> PyResult<()> {
    LOADED_IN.get_or_init(std::process::id);
    m.add_class::<RecordStream>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(params_json, m)?)?;
    m.add_function(wrap_pyfunction!(record_columns, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_json, m)?)?;
    m.add_function(wrap_pyfunction!(base_json, m)?)?;
    m.add_function(wrap_pyfunction!(effort_column, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
