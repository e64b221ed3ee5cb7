//! Helpers shared by the integration tests: scenarios, frozen-temperature variants, and the
//! backends every model test runs on (see [`for_each_backend!`]).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fre::cpu::run_ensemble;
use fre::gpu::GpuBackend;
use fre::model::{Params, Precision, Scenario, SummaryRecord};

pub fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn scenario(rel: &str) -> Scenario {
    Scenario::load(&repo_path(rel), &[]).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

pub fn baseline() -> Params {
    scenario("scenarios/baseline.json").params
}

/// The baseline with temperatures frozen and uniform: heat capacities so large that no step
/// can change a temperature by one ulp, core and walls at the same start temperature.
pub fn frozen(mut p: Params) -> Params {
    p.c_wall = 1e30;
    p.c_core = 1e30;
    p.t_core0 = Some(p.t_wall_initial());
    p
}

/// The GPU backend shared by every test of one test binary: building the pipeline costs
/// seconds on a software adapter. `None` when this machine has no adapter.
pub fn gpu() -> Option<&'static GpuBackend> {
    static GPU: OnceLock<Option<GpuBackend>> = OnceLock::new();
    GPU.get_or_init(|| match GpuBackend::new(None) {
        Ok(g) => {
            eprintln!("GPU tests run on {}", g.adapter_name());
            Some(g)
        }
        Err(e) => {
            // In CI the GPU tests must run (on lavapipe): a missing adapter is a failure there.
            assert!(
                std::env::var_os("CI").is_none(),
                "CI is set but no GPU adapter is available: {e}"
            );
            eprintln!("skipping GPU tests: {e}");
            None
        }
    })
    .as_ref()
}

/// A backend the model tests run on, with the tolerances its precision allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    CpuF64,
    CpuF32,
    /// The WGSL kernel (f32).
    Gpu,
}

impl Backend {
    /// Whether this backend can run here (the GPU needs an adapter; see [`gpu`]).
    pub fn available(self) -> bool {
        self != Backend::Gpu || gpu().is_some()
    }

    pub fn run(self, params: &[Params]) -> Vec<SummaryRecord> {
        match self {
            Backend::CpuF64 => run_ensemble(params, Precision::F64),
            Backend::CpuF32 => run_ensemble(params, Precision::F32),
            Backend::Gpu => gpu().expect("GPU adapter").run(params).expect("GPU run"),
        }
    }

    pub fn run_one(self, p: &Params) -> SummaryRecord {
        self.run(std::slice::from_ref(p)).remove(0)
    }

    /// Relative tolerance for the work–energy and heat balances (issue: ≤ 1e-9 in f64,
    /// ≤ 1e-4 in f32).
    pub fn balance_tol(self) -> f64 {
        match self {
            Backend::CpuF64 => 1e-9,
            Backend::CpuF32 | Backend::Gpu => 1e-4,
        }
    }
}

/// Defines `mod $name` with one `#[test]` per backend, each calling `$body(backend)`. The GPU
/// test returns early (and says so) on a machine without an adapter, unless `CI` is set.
#[macro_export]
macro_rules! for_each_backend {
    ($name:ident, $body:expr) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;
            #[test]
            fn cpu_f64() {
                ($body)($crate::common::Backend::CpuF64)
            }
            #[test]
            fn cpu_f32() {
                ($body)($crate::common::Backend::CpuF32)
            }
            #[test]
            fn gpu() {
                if $crate::common::Backend::Gpu.available() {
                    ($body)($crate::common::Backend::Gpu)
                }
            }
        }
    };
}

pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}
