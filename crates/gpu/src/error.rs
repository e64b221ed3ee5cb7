//! What can go wrong on the GPU path, with the context a user needs to act on it.

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found{hint}. On Debian, install Mesa's Vulkan drivers for a software or \
         integrated GPU (`apt-get install mesa-vulkan-drivers`), or the vendor's driver for a \
         discrete one; `--backend cpu` runs without any"
    )]
    NoAdapter { hint: String },
    #[error("no GPU adapter matches {wanted:?}; available: {available}")]
    AdapterNotFound { wanted: String, available: String },
    #[error("cannot open a device on adapter {adapter}: {message}")]
    RequestDevice { adapter: String, message: String },
    #[error("the GPU ran out of memory {context}: {message}")]
    OutOfMemory { context: String, message: String },
    #[error("the GPU rejected {context}: {message}")]
    Validation { context: String, message: String },
    #[error("the GPU device was lost {context}: {message}; no partial result was kept")]
    DeviceLost { context: String, message: String },
    #[error("reading results back from the GPU failed {context}: {message}")]
    Readback { context: String, message: String },
    /// The caller asked the run to stop (`fre_model::interrupt`); no partial result was kept.
    #[error("interrupted")]
    Interrupted,
    #[error("the instance needs {needed} bytes per buffer, more than adapter {adapter} allows ({limit} bytes)")]
    TooLarge {
        adapter: String,
        needed: u64,
        limit: u64,
    },
}
