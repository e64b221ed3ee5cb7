//! The command line, parsed by clap; no work is done here.

use std::path::PathBuf;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};

use crate::backend::BackendChoice;
use crate::model::Precision;
use crate::store::shard_files::Origin;

#[derive(Parser, Debug)]
#[command(
    name = "fre",
    version,
    about = "Design-space explorer for the Flash-Reluctance Engine",
    long_about = "Simulates Flash-Reluctance Engine designs from JSON scenario files (see scenarios/) \
                  under the model contract MODEL.md, and writes tables, JSON/CSV and plots to results/."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Simulate one design, print its summary table and write results/NAME/.
    Run(RunArgs),
    /// Run a scenario's sweep grid; write records, the Pareto front, regime maps and
    /// boundaries to results/NAME/.
    Sweep(SweepArgs),
    /// Evaluate the paper's Section 10 claims on the baseline; write
    /// results/reproduction/REPORT.md.
    Reproduce(ReproduceArgs),
    /// Time the backends on the baseline grid; write results/bench/bench.{json,png}.
    Bench(BenchArgs),
    /// Search the baseline's open parameters against the paper's claims; write
    /// results/calibration/MODEL/ and, with --write-baseline, the fits into scenarios/.
    Calibrate(CalibrateArgs),
    /// Print the parameter table: name, unit, default (paper, open or fre's), range, meaning.
    Params(ParamsArgs),
    /// Run every point of a CSV or Parquet file of parameter columns (a SALib or pyDOE
    /// sample, an optimiser's batch); write the same records a sweep writes to
    /// results/POINTS_STEM/. Sharded and resumable like a sweep.
    Eval(EvalArgs),
    /// Check a folder of sweep shards (fre sweep --shard) and build the sweep's products from
    /// them, as one unsharded sweep would.
    Merge(MergeArgs),
    /// Rewrite the sections of the README and docs/ that quote the committed results (the shipped sweeps'
    /// table, the design decision's headline) from results/*/summary.json.
    Readme(ReadmeArgs),
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The points: a CSV file (a header of parameter names, then one line of numbers per
    /// point) or a Parquet file (one numeric column per parameter). `fre params` lists the
    /// parameters; the others keep the scenario's values.
    pub points: PathBuf,
    /// The scenario the points start from (default: scenarios/baseline.json, or its built-in
    /// copy); a `sweep.horizon` of it runs each point to its own horizon, as the sweep would.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Output folder. Default: results/POINTS_NAME.eval (the points file's whole name:
    /// results/sample.csv.eval), never a sweep's folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a base parameter (repeatable); a column of the points replaces it.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The records' format, as for fre sweep.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: RecordsFormat,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub split: SplitArgs,
}

#[derive(Args, Debug)]
pub struct ReadmeArgs {
    /// The documents to rewrite, each generated section in the one that holds its markers
    /// (default: README.md and every docs/*.md).
    pub docs: Vec<PathBuf>,
    /// The results folder the sections quote.
    #[arg(long, default_value = "results")]
    pub results: PathBuf,
    /// Change nothing: exit 1 when a document's sections differ from the results.
    #[arg(long)]
    pub check: bool,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The folder the shards wrote (their --out).
    pub dir: PathBuf,
    /// Engine for the boundary bisection's extra runs (use the shards' backend for products
    /// identical to an unsharded sweep's).
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Output folder for the products. Default: DIR/merged.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The records' format, as for fre sweep.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: RecordsFormat,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct ParamsArgs {
    /// As JSON, for machines.
    #[arg(long, conflicts_with = "markdown")]
    pub json: bool,
    /// As a Markdown table.
    #[arg(long)]
    pub markdown: bool,
    /// Rewrite this document's parameter reference (between its markers) instead of printing
    /// (the shipped one: docs/guide.md).
    #[arg(long, value_name = "DOC", conflicts_with_all = ["json", "markdown"])]
    pub update_readme: Option<std::path::PathBuf>,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Calibration file: the baseline, the open parameters' ranges, the search plan.
    #[arg(default_value = "scenarios/calibration.json")]
    pub file: PathBuf,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Calibrate only this model of the file (`paper` or `amended`; default: every model).
    #[arg(long)]
    pub model: Option<String>,
    /// Override the first stage's candidate count (a quick look; the file's plan is the shipped one).
    #[arg(long)]
    pub candidates: Option<usize>,
    /// Write the paper model's fit into the baseline scenario and the amended model's into
    /// scenarios/amended.json, each value's note naming its range.
    #[arg(long)]
    pub write_baseline: bool,
    /// Output folder.
    #[arg(long, default_value = "results/calibration")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Baseline scenario (default: scenarios/baseline.json, or its built-in copy).
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Output folder.
    #[arg(long, default_value = "results/reproduction")]
    pub out: PathBuf,
    /// Where `fre calibrate` wrote its fits (cited as evidence).
    #[arg(long, default_value = "results/calibration")]
    pub calibration: PathBuf,
    /// Only the paper's model, not the amended scenario beside the baseline.
    #[arg(long)]
    pub paper_only: bool,
    /// Also rewrite the reproduction section (between its markers) of this document (the
    /// shipped one: docs/reproduction.md), with image links relative to it; --out must then lie
    /// in its folder or the repository it is in. Off unless asked: fre edits no file it was not
    /// told to (scripts/regenerate-results.sh asks).
    #[arg(long, value_name = "DOC")]
    pub update_readme: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Scenario file with a `sweep` section (see scenarios/gains.json).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Where the regime map and the boundaries cut the other axes, e.g. kp=0.8,kd=0.2 (nearest
    /// grid values; default: the scenario's `slice`, else each axis's middle value).
    #[arg(long)]
    pub slice: Option<String>,
    /// The regimes that count as feasible for fronts and knees, comma-separated, e.g.
    /// steady,oscillatory (default: the scenario's `sweep.feasible`, else steady).
    #[arg(long)]
    pub feasible: Option<String>,
    /// Output folder. Default: results/SCENARIO_NAME.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a base parameter (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The records' format: csv (records.csv, the default: any tool reads it), parquet
    /// (records.parquet: typed, compressed, for large studies and DataFrame readers) or both.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: RecordsFormat,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub split: SplitArgs,
    /// Search past the grid from the decision's answer: a pattern search from the
    /// recommendation over the design axes, past the grid's ends within the parameter table's
    /// bounds (the scenario's `decision.search`, else 10 rounds). `--refine` is its older name
    /// (a map's refinement is the scenario's `sweep.refine`).
    #[arg(long, visible_alias = "refine")]
    pub search: bool,
}

impl SweepArgs {
    /// How this sweep was asked for, as its shards' manifests record it to rebuild it.
    pub fn origin(&self) -> Origin<'_> {
        Origin {
            scenario: Some(&self.scenario),
            set: &self.set,
            feasible: self.feasible.as_deref(),
            slice: self.slice.as_deref(),
            search: self.search,
            points: None,
        }
    }
}

impl EvalArgs {
    /// How this evaluation was asked for, as its shards' manifests record it to rebuild it.
    pub fn origin(&self) -> Origin<'_> {
        Origin {
            scenario: self.scenario.as_deref(),
            set: &self.set,
            feasible: None,
            slice: None,
            search: false,
            points: Some(&self.points),
        }
    }
}

/// How a long run is split and resumed: one shard of it per array task, or the whole of it
/// continued from its journal. `fre sweep` and `fre eval` take the same flags.
#[derive(Args, Debug)]
pub struct SplitArgs {
    /// Run only shard I of N: the instances [⌊I·T/N⌋, ⌊(I+1)·T/N⌋), written as a part and a
    /// manifest into --out for `fre merge`. Without it, a Slurm, Kubernetes, AWS Batch or GCP
    /// Batch array task's variables give the shard.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The shard count, where the batch system gives only the index (a Kubernetes Indexed
    /// Job's JOB_COMPLETION_INDEX); also $FRE_SHARD_COUNT.
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// Continue an interrupted run from its journal (OUT.journal/): only the chunks not
    /// journaled are computed.
    #[arg(long, conflicts_with = "shard")]
    pub resume: bool,
}

/// The format of a sweep's records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RecordsFormat {
    Csv,
    Parquet,
    Both,
}

impl RecordsFormat {
    /// Whether `records.csv` is written.
    pub fn csv(self) -> bool {
        self != RecordsFormat::Parquet
    }

    /// Whether `records.parquet` is written.
    pub fn parquet(self) -> bool {
        self != RecordsFormat::Csv
    }
}

/// Whether `fre bench` times the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GpuBench {
    Auto,
    Yes,
    No,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Instance counts to time.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,10000,100000,1000000"
    )]
    pub sizes: Vec<usize>,
    /// Precisions of the CPU backend to time (`--cpu` with no value: none, e.g. to time the
    /// GPU alone).
    #[arg(long, value_delimiter = ',', value_parser = precisions(), default_value = "f32,f64", num_args = 0..)]
    pub cpu: Vec<Precision>,
    /// SIMD paths of the CPU backend to time: `auto` (the one this process runs: $FRE_SIMD,
    /// else the widest present), `all` (every path this processor has), or names
    /// (avx512, avx2, sse2 or neon).
    #[arg(long, value_delimiter = ',', default_value = "auto")]
    pub simd: Vec<String>,
    /// Also time the GPU kernel: `auto` when an adapter is present, `yes`, or `no`.
    #[arg(long, value_enum, default_value = "auto")]
    pub gpu: GpuBench,
    /// Instance counts for the GPU (default: --sizes). A software adapter is 3–4× slower than
    /// the CPU backend at six chambers and ~20× at 32.
    #[arg(long, value_delimiter = ',')]
    pub gpu_sizes: Option<Vec<usize>>,
    /// GPU adapter to use (part of its name; default: $FRE_ADAPTER, else the most capable).
    #[arg(long)]
    pub adapter: Option<String>,
    /// Timed runs per point (the best is kept).
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Also time whole sweeps (`fre sweep`'s pipeline: records streamed to disk, fronts, maps,
    /// boundaries) of these instance counts, multiples of 100, for wall time and peak memory,
    /// e.g. 10000,100000,1000000.
    #[arg(long, value_delimiter = ',')]
    pub scaling: Vec<usize>,
    /// Override a parameter of the baseline the grid is built on, e.g. --set n_chambers=32
    /// --set theta_pw_deg=9 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Also write the grid of the largest size to this file (JSON: the base parameters and
    /// each instance's kp and kd), for the peers of `benches/peers/`.
    #[arg(long)]
    pub write_grid: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "results/bench")]
    pub out: PathBuf,
}

/// Which engine integrates, on every command that simulates.
#[derive(Args, Debug, Clone)]
pub struct EngineArgs {
    /// cpu, gpu, or auto: the GPU when a hardware adapter is present and f64 is not asked for.
    #[arg(long, value_parser = backends(), default_value = "auto")]
    pub backend: BackendChoice,
    /// f64 (the reference; CPU only) or f32 (the GPU kernel's precision). Default: f64 on the
    /// CPU, f32 on the GPU.
    #[arg(long, value_parser = precisions())]
    pub precision: Option<Precision>,
    /// GPU adapter to use: part of its name, case-insensitive (default: $FRE_ADAPTER, else the
    /// most capable adapter).
    #[arg(long, conflicts_with = "adapter_index")]
    pub adapter: Option<String>,
    /// GPU adapter to use by position: 0 is the most capable, then the others in preference
    /// order (discrete GPUs first). One process per GPU on a multi-GPU node passes
    /// $SLURM_LOCALID or GNU parallel's {%} minus one.
    #[arg(long, value_name = "N")]
    pub adapter_index: Option<usize>,
}

impl EngineArgs {
    /// The adapter asked for: a name fragment, or `#N` for `--adapter-index N`.
    pub fn adapter(&self) -> Option<String> {
        self.adapter
            .clone()
            .or_else(|| self.adapter_index.map(|n| format!("#{n}")))
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file. Default: scenarios/baseline.json, or its built-in copy when that file is
    /// not in the current directory.
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Output folder. Default: results/SCENARIO_NAME.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a parameter, e.g. --set kp=1.2 --set distribution=proportional (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Write every k-th step to trace.csv (the plot uses the same samples).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub trace_every: u32,
    /// Run until the run has settled (or is decided), doubling the horizon from t_end up to
    /// --max-s, as a sweep's `horizon` does; the record and trace are those of the horizon
    /// it stopped at.
    #[arg(long, value_parser = ["settled"], requires = "max_s")]
    pub until: Option<String>,
    /// The longest horizon of --until settled, s.
    #[arg(long, value_name = "SECONDS", requires = "until")]
    pub max_s: Option<f64>,
}

/// `--precision`'s values, each with its help (the model knows their names, not clap).
fn precisions() -> impl TypedValueParser<Value = Precision> {
    const VALUES: &[(Precision, &str)] = &[
        (
            Precision::F32,
            "Single precision: the GPU kernel's, and CPU-f32 to match it",
        ),
        (Precision::F64, "Double precision: the reference"),
    ];
    named_values(VALUES, Precision::name)
}

/// `--backend`'s values, each with its help.
fn backends() -> impl TypedValueParser<Value = BackendChoice> {
    const VALUES: &[(BackendChoice, &str)] = &[
        (BackendChoice::Cpu, "The CPU backend (rayon, SIMD lanes)"),
        (
            BackendChoice::Gpu,
            "The GPU backend (WGSL through wgpu, f32)",
        ),
        (
            BackendChoice::Auto,
            "The GPU where an adapter is found, else the CPU",
        ),
    ];
    named_values(VALUES, BackendChoice::name)
}

/// A flag whose values are a lower layer's enum, named by that layer (`name`), listed with
/// their help as clap lists a `ValueEnum`'s: the layers below the binary stay free of clap.
fn named_values<T: Copy + Send + Sync + 'static>(
    values: &'static [(T, &'static str)],
    name: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T> {
    let possible = values
        .iter()
        .map(move |&(v, help)| PossibleValue::new(name(v)).help(help));
    PossibleValuesParser::new(possible).try_map(move |text: String| {
        values
            .iter()
            .find(|&&(v, _)| name(v) == text)
            .map(|&(v, _)| v)
            .ok_or_else(|| format!("{text:?} is not one of the listed values"))
    })
}
