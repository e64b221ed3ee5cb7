//! Which engine integrates an ensemble: the CPU backend (f32 or f64) or the GPU kernel (f32),
//! chosen with `--backend cpu|gpu|auto`.
//!
//! `auto` takes the GPU when the machine has a hardware adapter (discrete, integrated or
//! virtual) and f64 was not asked for; otherwise the CPU. Without `--precision`, the CPU runs
//! f64 (the reference) and the GPU f32 (its only precision). A software adapter (Mesa's llvmpipe) is never
//! chosen automatically: it runs the kernel on the same CPU cores, slower than the CPU backend
//! itself (docs/performance.md has the figures), so it is worth running only to test the
//! kernel (`--backend gpu`).

use fre_cpu::ensemble::{run_continued_on, StopAt};
use fre_cpu::{run_ensemble_interruptible, simulate_traced};
use fre_gpu::{list_adapters, Batching, GpuBackend, GpuError, GpuOptions};
use fre_model::trace::Trace;
use fre_model::{Params, Precision, SummaryRecord};

/// The CPU's SIMD path, which the layers above name in provenance and benchmarks.
pub use fre_cpu::SimdPath;

/// The `--backend` choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// The CPU backend (rayon, SIMD lanes).
    Cpu,
    /// The GPU backend (WGSL through wgpu, f32).
    Gpu,
    /// The GPU where an adapter is found, else the CPU.
    Auto,
}

impl BackendChoice {
    /// "cpu", "gpu" or "auto", as `--backend` takes it.
    pub fn name(self) -> &'static str {
        match self {
            BackendChoice::Cpu => "cpu",
            BackendChoice::Gpu => "gpu",
            BackendChoice::Auto => "auto",
        }
    }
}

/// An engine ready to run ensembles.
pub enum Backend {
    /// The CPU backend in the given precision.
    Cpu(Precision),
    /// The GPU backend, its pipeline built once.
    Gpu(Box<GpuBackend>),
}

impl Backend {
    /// Resolves `--backend` and `--precision`. `gpu` with f64 is refused: the kernel is f32.
    pub fn select(
        choice: BackendChoice,
        precision: Option<Precision>,
        gpu: &GpuOptions,
    ) -> Result<Backend, BackendError> {
        let cpu_precision = precision.unwrap_or(Precision::F64);
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu(cpu_precision)),
            BackendChoice::Gpu => {
                if precision == Some(Precision::F64) {
                    return Err(BackendError::Unsupported {
                        context: "--backend gpu --precision f64".into(),
                        message:
                            "the GPU kernel integrates in f32; use --precision f32 or --backend cpu"
                                .into(),
                    });
                }
                Ok(Backend::Gpu(Box::new(GpuBackend::new(gpu)?)))
            }
            BackendChoice::Auto => {
                let hardware = list_adapters().iter().any(|(_, hardware)| *hardware);
                if precision != Some(Precision::F64) && (hardware || gpu.adapter.is_some()) {
                    if let Ok(gpu) = GpuBackend::new(gpu) {
                        return Ok(Backend::Gpu(Box::new(gpu)));
                    }
                }
                Ok(Backend::Cpu(cpu_precision))
            }
        }
    }

    /// "cpu-f64", or "gpu (adapter name)".
    pub fn describe(&self) -> String {
        match self {
            Backend::Cpu(p) => format!("cpu-{}", p.name()),
            Backend::Gpu(g) => g.describe(),
        }
    }

    /// `cpu` or `gpu`: which engine's bits the records are (a study's identity names it).
    pub fn kind(&self) -> &'static str {
        match self {
            Backend::Cpu(_) => "cpu",
            Backend::Gpu(_) => "gpu",
        }
    }

    /// The precision records are computed in.
    pub fn precision(&self) -> Precision {
        match self {
            Backend::Cpu(p) => *p,
            Backend::Gpu(_) => Precision::F32,
        }
    }

    /// Runs every parameter set to its horizon; records in input order. Inside
    /// `fre_model::interrupt::scoped`, a set flag stops the run between batches:
    /// [`BackendError::Interrupted`].
    pub fn run(&self, params: &[Params]) -> Result<Vec<SummaryRecord>, BackendError> {
        match self {
            Backend::Cpu(p) => {
                run_ensemble_interruptible(params, *p).ok_or(BackendError::Interrupted)
            }
            Backend::Gpu(g) => match g.run(params) {
                Err(GpuError::Interrupted) => Err(BackendError::Interrupted),
                r => Ok(r?),
            },
        }
    }

    /// Runs `params` through the schedule `horizons` (at most [`Backend::continued_horizons`]),
    /// each continued from where it was until `stop` stops it
    /// (`fre_cpu::ensemble::run_continued_on`, `fre_gpu::continued`): each one's record and
    /// horizon index, in input order.
    pub fn run_continued(
        &self,
        params: &[Params],
        horizons: &[f64],
        stop: StopAt<'_>,
    ) -> Result<Vec<(SummaryRecord, usize)>, BackendError> {
        match self {
            Backend::Cpu(p) => run_continued_on(params, horizons, *p, SimdPath::current(), stop)
                .ok_or(BackendError::Interrupted),
            Backend::Gpu(g) => match g.run_continued(params, horizons, stop, Batching::default()) {
                Err(GpuError::Interrupted) => Err(BackendError::Interrupted),
                r => Ok(r?),
            },
        }
    }

    /// The most horizons one [`Backend::run_continued`] may take: the GPU carries the later
    /// horizons' sums in a fixed number of slots (`fre_gpu::layout::MAX_LATER`); the CPU has
    /// no limit.
    pub fn continued_horizons(&self) -> usize {
        match self {
            Backend::Cpu(_) => usize::MAX,
            Backend::Gpu(_) => fre_gpu::continued::MAX_HORIZONS,
        }
    }

    /// The dense trace of `p`, every `every`-th step, integrated on the CPU in this backend's
    /// precision (the kernel keeps records only), with the CPU's record.
    pub fn trace(&self, p: &Params, every: u32) -> Trace {
        simulate_traced(p, self.precision(), every)
    }

    /// [`Backend::trace`] with this backend's record, so that `fre run --backend gpu` reports
    /// the GPU's numbers beside the CPU's trace.
    pub fn traced_run(&self, p: &Params, every: u32) -> Result<Trace, BackendError> {
        let mut trace = self.trace(p, every);
        if let Backend::Gpu(_) = self {
            trace.record = self.run(std::slice::from_ref(p))?.remove(0);
        }
        Ok(trace)
    }
}

/// What running an ensemble can fail on: the GPU's errors, wrapped (the CPU backend does not
/// fail), and a request no backend serves. The layers above see only this type.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    /// The GPU backend's error (no adapter, device lost, out of memory, …).
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The caller asked the run to stop (`fre_model::interrupt`).
    #[error("interrupted")]
    Interrupted,
    /// A request no backend serves (`--backend gpu --precision f64`).
    #[error("{context}: {message}")]
    Unsupported {
        /// What was asked.
        context: String,
        /// Why it cannot be, and what to do instead.
        message: String,
    },
}
