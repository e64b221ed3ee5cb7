//! The GPU backend: the WGSL ensemble kernel (`shaders/engine.wgsl`) through wgpu, f32, one
//! invocation per instance.

pub mod context;
pub mod engine;
pub mod error;
pub mod layout;

pub use context::{list_adapters_typed, GpuContext, ADAPTER_ENV};
pub use engine::{Chunking, EngineKernel, WORKGROUP_ENV, WORKGROUP_SIZE};
pub use error::GpuError;

use crate::model::{Params, SummaryRecord};

/// A device with the engine pipeline on it, built once and reused for every run.
pub struct GpuBackend {
    pub ctx: GpuContext,
    kernel: EngineKernel,
}

impl GpuBackend {
    /// Opens the adapter named by `adapter` (substring, case-insensitive), else by the
    /// `FRE_ADAPTER` environment variable, else the most capable one.
    pub fn new(adapter: Option<&str>) -> Result<Self, GpuError> {
        let ctx = GpuContext::new(adapter)?;
        let kernel = EngineKernel::new(&ctx)?;
        Ok(GpuBackend { ctx, kernel })
    }

    pub fn adapter_name(&self) -> String {
        self.ctx.adapter_name()
    }

    /// "gpu-f32 on <adapter>", as `fre bench` and the products name it.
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
        self.kernel.run(&self.ctx, params, Chunking::default())
    }

    /// As [`run`](Self::run), with explicit chunk sizes (tests force tiny ones).
    pub fn run_chunked(
        &self,
        params: &[Params],
        chunking: Chunking,
    ) -> Result<Vec<SummaryRecord>, GpuError> {
        self.kernel.run(&self.ctx, params, chunking)
    }
}
