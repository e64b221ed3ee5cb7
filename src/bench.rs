//! `fre bench`: throughput of the backends on the baseline grid, instance-steps per second
//! against instance count.

use std::time::Instant;

use serde::Serialize;

use crate::backend::Backend;
use crate::gpu::GpuError;
use crate::model::Params;

/// Floating-point operations of one instance-step of the kernel, counted from the step
/// (`src/model/engine.rs`, the same in `shaders/engine.wgsl`) for N chambers: per chamber about
/// 36 (arc test 4, heat flows and wall update 12, slope weight 3, sums 6, coil share and cap 3,
/// coil energy with its Kahan sum 5, statistics 3), the flash pulse about 25 for each chamber in
/// its arc (a fraction N·θ_pw/2π of them on average; exp counted as 10), and about 80 for the
/// rotor, controller, energies and their Kahan sums. For the baseline (N = 6, 40°) that is
/// about 313. A count for the ratio to a device's arithmetic ceiling, not a measurement.
pub fn ops_per_instance_step(p: &Params) -> f64 {
    let n = p.n_chambers as f64;
    let in_arc = n * p.theta_pw() / std::f64::consts::TAU;
    36.0 * n + 25.0 * in_arc + 80.0
}

/// One timed ensemble.
#[derive(Clone, Debug, Serialize)]
pub struct BenchPoint {
    pub backend: String,
    pub instances: usize,
    pub steps: u32,
    pub seconds: f64,
    pub instance_steps_per_second: f64,
    /// `instance_steps_per_second` × [`ops_per_instance_step`], in GFLOP/s.
    pub gflops: f64,
    /// The process's peak resident memory after this point, MiB (Linux; 0 elsewhere).
    pub peak_rss_mib: f64,
}

/// `n` distinct copies of `base`: the gains spread over the paper's grid, so that no two
/// instances are identical (identical lanes could flatter a SIMD backend).
pub fn bench_grid(base: &Params, n: usize) -> Vec<Params> {
    (0..n)
        .map(|i| Params {
            kp: 0.2 + 1.6 * ((i % 97) as f64 / 96.0),
            kd: 0.35 * ((i / 97 % 89) as f64 / 88.0),
            ..base.clone()
        })
        .collect()
}

/// The process's peak resident set (VmHWM), MiB.
pub fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// Times `backend` on `n` instances; the best of `repeat` runs.
pub fn time_backend(
    backend: &Backend,
    base: &Params,
    n: usize,
    repeat: usize,
) -> Result<BenchPoint, GpuError> {
    let grid = bench_grid(base, n);
    let steps = base.n_steps();
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let records = backend.run(&grid)?;
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(records.len(), n);
    }
    let rate = n as f64 * steps as f64 / best;
    Ok(BenchPoint {
        backend: backend.describe(),
        instances: n,
        steps,
        seconds: best,
        instance_steps_per_second: rate,
        gflops: rate * ops_per_instance_step(base) / 1e9,
        peak_rss_mib: peak_rss_mib(),
    })
}
