//! `fre bench`: throughput of the backends on the baseline grid, instance-steps per second
//! against instance count.

use std::time::Instant;

use serde::Serialize;

use crate::cpu::run_ensemble;
use crate::model::{Params, Precision};

/// One timed ensemble.
#[derive(Clone, Debug, Serialize)]
pub struct BenchPoint {
    pub backend: String,
    pub instances: usize,
    pub steps: u32,
    pub seconds: f64,
    pub instance_steps_per_second: f64,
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

/// Times one CPU ensemble of `n` instances; the best of `repeat` runs.
pub fn time_cpu(base: &Params, n: usize, precision: Precision, repeat: usize) -> BenchPoint {
    let grid = bench_grid(base, n);
    let steps = base.n_steps();
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let records = run_ensemble(&grid, precision);
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(records.len(), n);
    }
    BenchPoint {
        backend: format!("cpu-{}", precision.name()),
        instances: n,
        steps,
        seconds: best,
        instance_steps_per_second: n as f64 * steps as f64 / best,
    }
}
