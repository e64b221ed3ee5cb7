//! The GPU backend: the WGSL ensemble kernel (`shaders/engine.wgsl`) through wgpu, f32, one
//! invocation per instance.

// The GPU structs' derive names this crate by its path (`::fre_gpu::layout::…`).
extern crate self as fre_gpu;

pub mod context;
pub mod continued;
pub mod engine;
pub mod error;
pub mod layout;

pub use context::{list_adapters, GpuContext};
pub use engine::{Batching, EngineKernel, WorkgroupRequest, WORKGROUP_SIZE};
pub use error::GpuError;

use fre_model::{Params, SummaryRecord};

/// What a program may ask of the GPU backend; the default is the most capable adapter at the
/// default workgroup size. The `fre` binary fills it from `--adapter`, `FRE_ADAPTER` and
/// `FRE_GPU_WORKGROUP`; nothing below the binary reads the environment.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GpuOptions {
    /// Part of the adapter's name, or `#N` for the N-th in preference order.
    pub adapter: Option<String>,
    /// A workgroup size other than the default.
    pub workgroup: Option<WorkgroupRequest>,
}

/// A device with the engine pipeline on it, built once and reused for every run.
pub struct GpuBackend {
    pub ctx: GpuContext,
    kernel: EngineKernel,
}

impl GpuBackend {
    /// Opens the adapter `options` name (substring, case-insensitive; `#N` the N-th in
    /// preference order), else the most capable one, with their workgroup size, else the
    /// default.
    pub fn new(options: &GpuOptions) -> Result<Self, GpuError> {
        let ctx = GpuContext::new(options.adapter.as_deref())?;
        let kernel = EngineKernel::new(&ctx, options.workgroup.as_ref())?;
        Ok(GpuBackend { ctx, kernel })
    }

    pub fn adapter_name(&self) -> String {
        self.ctx.adapter_name()
    }

    /// `"gpu-f32 on <adapter>"`, as `fre bench` and the products name it.
    pub fn describe(&self) -> String {
        format!("gpu-f32 on {}", self.adapter_name())
    }

    /// Invocations per workgroup of this backend's kernels.
    pub fn workgroup_size(&self) -> u32 {
        self.kernel.workgroup_size
    }

    /// The chamber counts whose kernels are compiled so far (one pipeline each, cached).
    pub fn compiled_chamber_counts(&self) -> Vec<u32> {
        self.kernel.compiled()
    }

    /// Runs every parameter set to its horizon; records in input order.
    pub fn run(&self, params: &[Params]) -> Result<Vec<SummaryRecord>, GpuError> {
        self.kernel.run(&self.ctx, params, Batching::default())
    }

    /// Runs `params` through the schedule `horizons`, each continued from where it was until
    /// `stop` stops it ([`continued`]): each one's record and horizon index, in input order.
    pub fn run_continued(
        &self,
        params: &[Params],
        horizons: &[f64],
        stop: continued::StopAt<'_>,
        batching: Batching,
    ) -> Result<Vec<(SummaryRecord, usize)>, GpuError> {
        self.kernel
            .run_continued(&self.ctx, params, horizons, stop, batching)
    }

    /// As [`run`](Self::run), with explicit batch and dispatch sizes (tests force tiny ones).
    pub fn run_batched(
        &self,
        params: &[Params],
        batching: Batching,
    ) -> Result<Vec<SummaryRecord>, GpuError> {
        self.kernel.run(&self.ctx, params, batching)
    }
}
