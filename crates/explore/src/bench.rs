//! `fre bench`: throughput of the backends on the baseline grid, instance-steps per second
//! against instance count.

use std::time::Instant;

use serde::Serialize;

use crate::backend::Backend;
use crate::backend::BackendError;
use fre_cpu::{run_ensemble_on, SimdPath};
use fre_gpu::GpuBackend;
use fre_model::{Params, Precision};

/// Floating-point operations of one instance-step of the kernel, counted from the step
/// (`crates/model/src/engine.rs`, the same in `shaders/engine.wgsl`) for N chambers: per chamber about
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
    /// The CPU backend's SIMD path (`cpu::SimdPath::name`); none for the GPU.
    pub simd: Option<&'static str>,
    /// The instances one batch of that path steps side by side (`cpu::SimdPath::lanes`): one
    /// batch runs a whole time loop, so this is the smallest ensemble that fills one. None for
    /// the GPU.
    pub batch_lanes: Option<usize>,
    pub instances: usize,
    pub steps: u32,
    pub seconds: f64,
    pub instance_steps_per_second: f64,
    /// `instance_steps_per_second` × [`ops_per_instance_step`], in GFLOP/s.
    pub gflops: f64,
    /// The process's peak resident memory after this point, MiB (Linux; 0 elsewhere).
    pub peak_rss_mib: f64,
}

/// Instance i's gains (kp, kd) in the benchmark grid: spread over the paper's grid, so that
/// no two of the first 97·89 instances are identical (identical lanes could flatter a SIMD
/// backend). The grid of n instances is the first n of any larger one.
pub fn bench_gains(i: usize) -> (f64, f64) {
    (
        0.2 + 1.6 * ((i % 97) as f64 / 96.0),
        0.35 * ((i / 97 % 89) as f64 / 88.0),
    )
}

/// `n` copies of `base` with the gains of [`bench_gains`].
pub fn bench_grid(base: &Params, n: usize) -> Vec<Params> {
    (0..n)
        .map(|i| {
            let (kp, kd) = bench_gains(i);
            Params {
                kp,
                kd,
                ..base.clone()
            }
        })
        .collect()
}

/// The benchmark grid of `n` instances as the peers read it (`benches/peers/model.py`): the
/// base parameters and the per-instance gains.
#[derive(Serialize)]
pub struct GridFile<'a> {
    pub base: &'a Params,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
}

impl<'a> GridFile<'a> {
    pub fn of(base: &'a Params, n: usize) -> Self {
        let (kp, kd) = (0..n).map(bench_gains).unzip();
        GridFile { base, kp, kd }
    }
}

/// The process's peak resident set (VmHWM), MiB.
pub fn peak_rss_mib() -> f64 {
    peak_rss_mib_of("/proc/self/status").unwrap_or(0.0)
}

/// The peak resident set (VmHWM, MiB) in a Linux `/proc/<pid>/status` file; `None` where the
/// file cannot be read (the process has exited, or this is not Linux).
pub fn peak_rss_mib_of(status: &str) -> Option<f64> {
    std::fs::read_to_string(status)
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
}

/// The 1-, 5- and 15-minute load averages (Linux `/proc/loadavg`; `None` elsewhere): a
/// benchmark timed while other work ran reads low, so its record says how busy the machine was.
pub fn load_average() -> Option<[f64; 3]> {
    load_average_of(&std::fs::read_to_string("/proc/loadavg").ok()?)
}

/// The three load averages at the start of a `/proc/loadavg` line ("0.52 0.58 0.59 1/312 4021").
pub fn load_average_of(line: &str) -> Option<[f64; 3]> {
    let mut fields = line.split_whitespace().map(|f| f.parse::<f64>().ok());
    Some([fields.next()??, fields.next()??, fields.next()??])
}

/// What a benchmark times: the CPU backend in a precision on a SIMD path, or the GPU kernel.
pub enum Timed<'a> {
    Cpu(Precision, SimdPath),
    Gpu(&'a GpuBackend),
}

impl Timed<'_> {
    fn label(&self) -> String {
        match self {
            Timed::Cpu(p, _) => Backend::Cpu(*p).describe(),
            Timed::Gpu(g) => g.describe(),
        }
    }
    fn simd(&self) -> Option<&'static str> {
        match self {
            Timed::Cpu(_, path) => Some(path.name()),
            Timed::Gpu(_) => None,
        }
    }
    fn batch_lanes(&self) -> Option<usize> {
        match self {
            Timed::Cpu(p, path) => Some(path.lanes(*p)),
            Timed::Gpu(_) => None,
        }
    }
    fn run(&self, grid: &[Params]) -> Result<Vec<fre_model::SummaryRecord>, BackendError> {
        match self {
            Timed::Cpu(p, path) => Ok(run_ensemble_on(grid, *p, *path)),
            Timed::Gpu(g) => Ok(g.run(grid)?),
        }
    }
}

/// Times `what` on `n` instances; the best of `repeat` runs.
pub fn time_backend(
    what: &Timed<'_>,
    base: &Params,
    n: usize,
    repeat: usize,
) -> Result<BenchPoint, BackendError> {
    let grid = bench_grid(base, n);
    let steps = base.n_steps();
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let records = what.run(&grid)?;
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(records.len(), n);
    }
    let rate = n as f64 * steps as f64 / best;
    Ok(BenchPoint {
        backend: what.label(),
        simd: what.simd(),
        batch_lanes: what.batch_lanes(),
        instances: n,
        steps,
        seconds: best,
        instance_steps_per_second: rate,
        gflops: rate * ops_per_instance_step(base) / 1e9,
        peak_rss_mib: peak_rss_mib(),
    })
}

/// One sweep timed end to end: the whole `fre sweep` pipeline (records streamed to disk, the
/// Pareto front, the regime maps and the bisected boundaries) on a grid of `instances`.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingPoint {
    pub instances: usize,
    pub steps: u32,
    pub seconds: f64,
    pub instance_steps_per_second: f64,
    /// Peak resident memory of the sweep's process, MiB (Linux, sampled every 20 ms; 0
    /// elsewhere).
    pub peak_rss_mib: f64,
}

/// The scenario text of a sweep of `n` instances on the baseline: kp over 100 values, kd over
/// n/100 (n a multiple of 100, at least 200), both spanning the paper's gain grid. Overrides of
/// the base go to the sweep as `--set`.
pub fn scaling_scenario(n: usize) -> Result<String, String> {
    if n < 200 || !n.is_multiple_of(100) {
        return Err(format!("{n}: give a multiple of 100, at least 200"));
    }
    let scenario = serde_json::json!({
        "name": format!("scaling_{n}"),
        "description": "fre bench --scaling: a gain sweep on the baseline",
        "extends": "baseline.json",
        "base": {},
        "sweep": { "axes": [
            { "param": "kp", "linear": { "from": 0.2, "to": 1.8, "count": 100 } },
            { "param": "kd", "linear": { "from": 0.0, "to": 0.35, "count": n / 100 } }
        ]}
    });
    Ok(serde_json::to_string_pretty(&scenario).expect("JSON"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_load_averages_are_the_first_three_fields_of_proc_loadavg() {
        assert_eq!(
            load_average_of("0.52 0.58 0.59 1/312 4021\n"),
            Some([0.52, 0.58, 0.59])
        );
        assert_eq!(load_average_of("0.52 0.58"), None);
        assert_eq!(load_average_of("0.52 x 0.59 1/312 4021"), None);
        assert_eq!(load_average_of(""), None);
    }
}
