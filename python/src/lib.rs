//! `fre._fre`: the extension module under the `fre` Python package (python/fre/). It runs what
//! the `fre` command runs and hands the records back as Arrow streams
//! (`records_arrow`), in the records table's columns (`report::records_layout`), through
//! the Arrow C stream interface: pyarrow takes the buffers without a copy.
//!
//! Every call runs with the GIL released, on a worker thread, while the calling thread checks
//! Python's signals (`run_detached`): Ctrl-C in Python stops the work at the next batch of
//! instances (milliseconds: `fre_model::interrupt`), whether it arrives before the call, while
//! its points are checked or while they run, and raises `KeyboardInterrupt`, with nothing
//! half-written (the output folder is staged, as for the command). fre's errors are raised as `ValueError` (bad input: a column,
//! a parameter, a scenario) or `RuntimeError` (the backend), carrying fre's message.

mod records_arrow;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use fre::backend::{Backend, BackendChoice};
use fre::cli::settings::{var, Settings};
use fre::explore::instances::Instances;
use fre::explore::points::{point_settings, PointSet};
use fre::explore::run::{run_chunks, Chunk};
use fre::explore::sweep::Sweep;
use fre::model::interrupt;
use fre::model::trace::bounded_every;
use fre::model::{Precision, Scenario};
use fre::report::run_files::trace_csv;
use records_arrow::{check_fits, RecordStream, RecordsTable};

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
fn run_detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, Failure> + Send,
) -> PyResult<T> {
    py.check_signals()?;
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

/// The scenario at `path` (the built-in baseline for `None`, or scenarios/baseline.json where it
/// is in the current folder), with `set` overrides.
fn scenario(path: Option<&str>, set: &[String]) -> Result<Scenario, Failure> {
    fre::cli::load_scenario(path.map(std::path::Path::new), set).map_err(Failure::Input)
}

/// Runs `instances` whole on `backend` into one table, stopping at the next batch once the
/// caller is interrupted (`run_detached`).
fn run_table(
    instances: &(impl Instances + ?Sized),
    scenario: &Scenario,
    backend: &Backend,
) -> Result<RecordStream, Failure> {
    check_fits(instances).map_err(Failure::Input)?;
    let mut table = RecordsTable::new(instances);
    let ran = run_chunks(
        instances,
        0..instances.len(),
        PY_CHUNK,
        &scenario.regimes,
        backend,
        |_, _| Ok(None),
        |c: Chunk<'_>| {
            stop_if_interrupted()?;
            table.push(instances, &c)
        },
    );
    ran.map_err(|e| Failure::Run(e.into()))?;
    Ok(table.finish())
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
    run_detached(py, || {
        // A grid of no axes is the one design.
        let one = Sweep::new(s.params.clone(), Vec::new());
        let table = run_table(&one, &s, &backend)?;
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
#[pyo3(signature = (scenario, set, backend="cpu", precision=None, out=None, format="csv"))]
fn sweep(
    py: Python<'_>,
    scenario: String,
    set: Vec<String>,
    backend: &str,
    precision: Option<&str>,
    out: Option<PathBuf>,
    format: &str,
) -> PyResult<RecordStream> {
    let chosen = select_backend(backend, precision)?;
    match out {
        Some(out) => {
            let mut args: Vec<String> = vec!["fre".into(), "sweep".into(), scenario];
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
            drop(chosen);
            run_detached(py, || tapped(&args))
        }
        None => {
            run_detached(py, || {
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
                run_table(&run.sweep, &run.scenario, &chosen)
            })
        }
    }
}

/// Runs the command line `args` in this process with its records tapped into one table.
fn tapped(args: &[String]) -> Result<RecordStream, Failure> {
    let mut table: Option<RecordsTable> = None;
    let ran = fre::cli::run_args_tapped(args, &mut |instances, chunk| {
        stop_if_interrupted()?;
        if table.is_none() {
            check_fits(instances)?;
        }
        table
            .get_or_insert_with(|| RecordsTable::new(instances))
            .push(instances, chunk)
    });
    ran.map_err(Failure::Input)?;
    Ok(table
        .map(RecordsTable::finish)
        .expect("a sweep streams at least one chunk"))
}

/// The records of the points whose columns are `names` and whose values are `values` (float64,
/// row-major, native byte order: `len(names)` a row), each on the scenario `scenario` (default
/// the baseline) with `set` overrides; a scenario's `sweep.horizon` runs each to its own horizon,
/// as its sweep would. `origin` names the points in messages.
#[pyfunction]
#[pyo3(signature = (names, values, scenario=None, set=Vec::new(), backend="cpu", precision=None, origin="points"))]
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
) -> PyResult<RecordStream> {
    let backend = select_backend(backend, precision)?;
    let s = self::scenario(scenario.as_deref(), &set)?;
    // The points are checked with the GIL released too: a few million of them take seconds,
    // in which other threads run and Ctrl-C is honoured (before any instance runs).
    run_detached(py, || {
        let t_end_varied = names.iter().any(|n| n == "t_end");
        let (horizon, _) =
            point_settings(&s, t_end_varied).map_err(|m| Failure::Input(anyhow::anyhow!(m)))?;
        let flat: Vec<f64> = values
            .chunks_exact(8)
            .map(|b| f64::from_ne_bytes(b.try_into().expect("eight bytes")))
            .collect();
        let points = PointSet::from_flat(origin, s.params.clone(), &names, flat, horizon)
            .map_err(|e| Failure::Input(anyhow::anyhow!(e.to_string())))?;
        stop_if_interrupted().map_err(Failure::Run)?;
        run_table(&points, &s, &backend)
    })
}

/// The parameter table (`fre params --json`).
#[pyfunction]
fn params_json() -> String {
    fre::report::params_table::params_json()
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
    m.add_function(wrap_pyfunction!(params_json, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_json, m)?)?;
    m.add_function(wrap_pyfunction!(base_json, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
