//! The GPU backend: the shader's layout against naga's reflection, and its records against both CPU
//! precisions on every column.
//!
//! One test binary for these suites, so that the workspace is linked once for them all
//! (tests/common is the harness every binary shares).

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod gpu_backend;
mod gpu_continued;
mod gpu_layout;
