//! The `fre` command line: argument parsing (`args`) apart from the work of each command.

mod args;
mod bench;
mod calibrate;
mod eval;
mod merge;
mod params;
mod readme;
mod reproduce;
mod run;
pub mod settings;
mod shard_run;
mod split;
mod sweep;
mod sweep_output;
mod sweep_refined;

use std::path::Path;

use anyhow::Result;
use clap::Parser;

use crate::explore::instances::Instances;
use crate::explore::run::Chunk;
use crate::model::Scenario;

/// A sweep as `fre sweep` reads its scenario and flags (the Python package's sweeps read it so).
pub use sweep_output::{prepare, Prepared};

/// The scenario `fre` uses when none is named.
pub const DEFAULT_SCENARIO: &str = "scenarios/baseline.json";

/// The whole command `args` (the program name first) as a process runs it: its error printed
/// once with its causes, and the exit status (0, or 1 for any error). The `fre` binary is this,
/// and so is the Python package's `fre` console script.
pub fn command_line<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    // Rust ignores SIGPIPE, so that printing to a closed pipe (`fre run | head`) is an error,
    // which println! turns into a panic. A command-line tool ends quietly there instead.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default; the process is this command.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match main_from(args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("fre: error: {e:#}");
            1
        }
    }
}

/// Parses the command line `args` (the program name first) and runs the command, the whole
/// process being it (its Ctrl-C handler); `command_line` prints the error once.
fn main_from<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match args::Cli::try_parse_from(args) {
        Ok(cli) => cli,
        // --help and --version print and succeed.
        Err(e) if !e.use_stderr() => e.exit(),
        // A bad flag or value: clap's message names it; the status is 1, as for every error.
        Err(e) => {
            let _ = e.print();
            std::process::exit(1);
        }
    };
    // SIGINT (Ctrl-C) and SIGTERM (a batch system's time limit) end the process without running
    // destructors: remove the unfinished staging folders first, so that nothing half-written
    // is left, and say that the output folder is as it was.
    let _ = ctrlc::set_handler(|| {
        crate::store::output_dir::remove_unfinished();
        eprintln!("fre: interrupted; nothing was written (an earlier output folder is unchanged)");
        if let Some(note) = crate::store::output_dir::interrupt_note() {
            eprintln!("fre: {note}");
        }
        std::process::exit(130);
    });
    run(&cli, None)
}

/// Runs the command line `args` (the program name first) in this process, as `fre` would:
/// `Ok` where `fre` exits with 0, `Err` where it exits with 1 (a usage error included). The
/// fuzz test drives the whole command line through it.
pub fn run_args<I, T>(args: I) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = args::Cli::try_parse_from(args)?;
    run(&cli, None)
}

/// Err unless `name` is a records format `fre sweep --format` takes, naming them: the Python
/// package checks its `format=` here, before any work, with or without an output folder.
pub fn check_records_format(name: &str) -> Result<()> {
    use clap::ValueEnum;
    let names: Vec<String> = args::RecordsFormat::value_variants()
        .iter()
        .filter_map(|v| v.to_possible_value())
        .map(|v| v.get_name().to_string())
        .collect();
    if names.iter().any(|n| n == name) {
        return Ok(());
    }
    anyhow::bail!("format: `{name}` is not one of {}", names.join(", "))
}

/// What sees every chunk of records a `fre sweep` or `fre eval` writes, as it is written: the
/// instances it is of (a grid, a point list) and the chunk.
pub type Tap<'a> = &'a mut dyn FnMut(&dyn Instances, &Chunk<'_>) -> Result<()>;

/// As [`run_args`], with every chunk of records that `fre sweep` or `fre eval` writes handed to
/// `tap` as well (the Python package's tables of a run that also writes its files). Err, before
/// any work, for a run whose records are not streamed in order (a shard, a refined map), or for
/// another command.
pub fn run_args_tapped<I, T>(args: I, tap: Tap<'_>) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = args::Cli::try_parse_from(args)?;
    run(&cli, Some(tap))
}

fn run(cli: &args::Cli, tap: Option<Tap<'_>>) -> Result<()> {
    // Every FRE_* variable is read here, once; a bad value is refused before any work,
    // whatever the command.
    let settings = settings::Settings::read(settings::var)?;
    settings.install();
    let s = &settings;
    if tap.is_some()
        && !matches!(
            cli.command,
            args::Command::Sweep(_) | args::Command::Eval(_)
        )
    {
        anyhow::bail!("only fre sweep and fre eval stream their records");
    }
    match &cli.command {
        args::Command::Run(a) => run::run(a, s),
        args::Command::Sweep(a) => sweep::sweep(a, s, tap),
        args::Command::Reproduce(a) => reproduce::reproduce(a, s),
        args::Command::Bench(a) => bench::bench(a, s),
        args::Command::Calibrate(a) => calibrate::calibrate(a, s),
        args::Command::Params(a) => params::params(a),
        args::Command::Eval(a) => eval::eval(a, s, tap),
        args::Command::Merge(a) => merge::merge(a, s),
        args::Command::Readme(a) => readme::readme(a),
    }
}

/// Loads `path`, or the default scenario (from disk when present, else the built-in copy).
pub fn load_scenario(path: Option<&Path>, overrides: &[String]) -> Result<Scenario> {
    let scenario = match path {
        Some(p) => crate::explore::load_scenario(p, overrides)?,
        None if Path::new(DEFAULT_SCENARIO).exists() => {
            crate::explore::load_scenario(Path::new(DEFAULT_SCENARIO), overrides)?
        }
        None => Scenario::builtin_baseline(overrides)?,
    };
    Ok(scenario)
}
