//! `fre bench`: times each backend on the baseline grid at each size, prints a table and writes
//! results/bench/{bench.json, bench.png}.

use anyhow::Result;
use serde::Serialize;

use super::args::{BenchArgs, GpuBench};
use super::settings::Settings;
use crate::bench::{
    load_average, ops_per_instance_step, peak_rss_mib_of, scaling_scenario, time_backend,
    BenchPoint, GridFile, ScalingPoint, Timed,
};
use crate::cpu::SimdPath;
use crate::explore::limits::memory_limit;
use crate::gpu::GpuBackend;
use crate::model::scenario::BUILTIN_BASELINE;
use crate::model::Scenario;
use crate::report::figures::bench_plot::draw_bench;
use crate::store::output_dir::{check_writable, Owner, StagedDir};
use crate::store::provenance::Provenance;

#[derive(Serialize)]
struct BenchFile<'a> {
    scenario: &'a str,
    /// fre's version and commit, the baseline's `--set` overrides and the parameters they
    /// resolved to, and when the benchmark started and finished. Its grid hash is of those
    /// parameters and `--sizes`: each instance's gains follow from its index (`bench_gains`).
    provenance: Provenance<'a>,
    /// The 1-, 5- and 15-minute load averages before the first timing and after the last
    /// (Linux): a machine that was busy reads slow.
    load_average_before: Option<[f64; 3]>,
    load_average_after: Option<[f64; 3]>,
    n_chambers: u32,
    horizon_s: f64,
    dt_s: f64,
    ops_per_instance_step: f64,
    cpu_model: String,
    cpu_threads: usize,
    /// The SIMD paths this processor has, widest first.
    cpu_simd_available: Vec<&'static str>,
    gpu_adapter: Option<String>,
    /// Invocations per workgroup of the GPU kernels (`FRE_GPU_WORKGROUP`, else the default).
    gpu_workgroup_size: Option<u32>,
    points: &'a [BenchPoint],
    /// Whole sweeps (`--scaling`), CPU backend in f64 (a sweep's default).
    scaling: &'a [ScalingPoint],
}

/// The processor's name, for the record of where a benchmark ran.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

pub fn bench(args: &BenchArgs, settings: &Settings) -> Result<()> {
    check_writable(&args.out, &Owner::bench())?;
    check_sizes(args)?;
    let scenario = Scenario::builtin_baseline(&args.set)?;
    let mut provenance = Provenance::of(&scenario, &(&scenario.params, &args.sizes));
    let base = &scenario.params;
    let threads = rayon::current_num_threads();
    let cpu = cpu_model();
    let ops = ops_per_instance_step(base);
    let paths = simd_paths(&args.simd)?;
    // The sweeps' scenarios, checked before anything is timed.
    let scaling_texts = args
        .scaling
        .iter()
        .map(|&n| scaling_scenario(n).map_err(|e| anyhow::anyhow!("--scaling {e}")))
        .collect::<Result<Vec<_>>>()?;
    if let Some(path) = &args.write_grid {
        let n = args.sizes.iter().copied().max().unwrap_or(0);
        let text = serde_json::to_string(&GridFile::of(base, n))?;
        // create_new: a file already there is the user's, never overwritten.
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .and_then(|mut f| std::io::Write::write_all(&mut f, text.as_bytes()))
            .map_err(|e| anyhow::anyhow!("--write-grid {}: {e}", path.display()))?;
    }
    let mut gpu = None;
    if args.gpu != GpuBench::No {
        match GpuBackend::new(&settings.gpu_options(args.adapter.clone())) {
            Ok(g) => {
                // The first dispatch compiles the kernel (seconds on a software adapter): do it
                // before the clock starts.
                let warm = crate::model::Params {
                    t_end: 10.0 * base.dt,
                    ..base.clone()
                };
                g.run(std::slice::from_ref(&warm))?;
                gpu = Some(g);
            }
            Err(e) if args.gpu == GpuBench::Auto => eprintln!("fre: no GPU timed: {e}"),
            Err(e) => return Err(e.into()),
        }
    }
    let mut timed: Vec<Timed<'_>> = Vec::new();
    for &p in &args.cpu {
        timed.extend(paths.iter().map(|&path| Timed::Cpu(p, path)));
    }
    timed.extend(gpu.as_ref().map(Timed::Gpu));
    if timed.is_empty() {
        anyhow::bail!(
            "nothing to time: --cpu names no precision and no GPU is timed (--gpu yes, or auto with an adapter present)"
        );
    }
    let load_before = load_average();
    println!(
        "baseline grid{}, {} s at dt = {} s ({} steps, ~{ops:.0} FLOP per instance-step); CPU: {cpu}, {threads} threads{}",
        if args.set.is_empty() { String::new() } else { format!(" with {}", args.set.join(", ")) },
        base.t_end,
        base.dt,
        base.n_steps(),
        describe_load(load_before)
    );
    println!(
        "{:>44} {:>7} {:>10} {:>9} {:>18} {:>8} {:>10}",
        "backend", "simd", "instances", "seconds", "instance-steps/s", "GFLOP/s", "peak MiB"
    );
    let mut points = Vec::new();
    for what in &timed {
        let sizes = match (what, &args.gpu_sizes) {
            (Timed::Gpu(_), Some(gpu_sizes)) => gpu_sizes,
            _ => &args.sizes,
        };
        for &n in sizes {
            let p = time_backend(what, base, n, args.repeat)?;
            println!(
                "{:>44} {:>7} {:>10} {:>9.3} {:>18.4e} {:>8.2} {:>10.0}",
                p.backend,
                p.simd.unwrap_or("-"),
                p.instances,
                p.seconds,
                p.instance_steps_per_second,
                p.gflops,
                p.peak_rss_mib
            );
            points.push(p);
        }
    }
    let scaling = time_sweeps(&args.scaling, &scaling_texts, &args.set, base.n_steps())?;
    let load_after = load_average();
    println!("after the timings{}", describe_load(load_after));
    let staged = StagedDir::new(&args.out, Owner::bench())?;
    provenance.finish();
    let file = BenchFile {
        scenario: &scenario.name,
        provenance,
        load_average_before: load_before,
        load_average_after: load_after,
        n_chambers: base.n_chambers,
        horizon_s: base.t_end,
        dt_s: base.dt,
        ops_per_instance_step: ops,
        cpu_model: cpu.clone(),
        cpu_threads: threads,
        cpu_simd_available: SimdPath::available().iter().map(|p| p.name()).collect(),
        gpu_adapter: gpu.as_ref().map(GpuBackend::adapter_name),
        gpu_workgroup_size: gpu.as_ref().map(GpuBackend::workgroup_size),
        points: &points,
        scaling: &scaling,
    };
    staged.write(
        "bench.json",
        serde_json::to_string_pretty(&file)?.as_bytes(),
    )?;
    draw_bench(
        &staged.file("bench.png"),
        &points,
        &format!(
            "fre bench: baseline, {} steps ({cpu}, {threads} threads)",
            base.n_steps()
        ),
    )?;
    let dir = staged.commit()?;
    println!("wrote {}", dir.display());
    Ok(())
}

/// "; load average 0.52 0.58 0.59 (1, 5, 15 min)", or nothing where it is unknown.
fn describe_load(load: Option<[f64; 3]>) -> String {
    load.map_or(String::new(), |[a, b, c]| {
        format!("; load average {a:.2} {b:.2} {c:.2} (1, 5, 15 min)")
    })
}

/// Runs `fre sweep` (with the `--set` `overrides`) on each of `texts`, the gain grids of the
/// `--scaling` `sizes`, each in a child process of this binary (so that its peak memory is its own), in a folder of its own
/// under the temporary directory (removed afterwards: fre wrote everything in it), and times
/// each end to end.
fn time_sweeps(
    sizes: &[usize],
    texts: &[String],
    overrides: &[String],
    steps: u32,
) -> Result<Vec<ScalingPoint>> {
    if sizes.is_empty() {
        return Ok(Vec::new());
    }
    let dir = std::env::temp_dir().join(format!("fre-bench-scaling-{}", std::process::id()));
    std::fs::create_dir(&dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let result = (|| -> Result<Vec<ScalingPoint>> {
        std::fs::write(dir.join("baseline.json"), BUILTIN_BASELINE)?;
        println!(
            "\n{:>10} {:>9} {:>18} {:>10}   whole sweeps (fre sweep, cpu-f64)",
            "instances", "seconds", "instance-steps/s", "peak MiB"
        );
        let mut points = Vec::new();
        for (&n, text) in sizes.iter().zip(texts) {
            let scenario = dir.join(format!("scaling_{n}.json"));
            std::fs::write(&scenario, text)?;
            let out = dir.join(format!("out_{n}"));
            let (seconds, peak) = time_child_sweep(&scenario, overrides, &out)?;
            let p = ScalingPoint {
                instances: n,
                steps,
                seconds,
                instance_steps_per_second: n as f64 * steps as f64 / seconds,
                peak_rss_mib: peak,
            };
            println!(
                "{:>10} {:>9.3} {:>18.4e} {:>10.0}",
                p.instances, p.seconds, p.instance_steps_per_second, p.peak_rss_mib
            );
            points.push(p);
        }
        Ok(points)
    })();
    std::fs::remove_dir_all(&dir)?;
    result
}

/// `fre sweep SCENARIO [--set O]… --backend cpu --quiet --out OUT` in a child process: its
/// wall time and its peak resident memory, sampled every 20 ms while it runs.
fn time_child_sweep(
    scenario: &std::path::Path,
    overrides: &[String],
    out: &std::path::Path,
) -> Result<(f64, f64)> {
    let t0 = std::time::Instant::now();
    let mut child = std::process::Command::new(std::env::current_exe()?)
        .arg("sweep")
        .arg(scenario)
        .args(overrides.iter().flat_map(|o| ["--set", o.as_str()]))
        .args(["--backend", "cpu", "--quiet", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .spawn()?;
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0.0f64;
    let status = loop {
        if let Some(mib) = peak_rss_mib_of(&status_file) {
            peak = peak.max(mib);
        }
        if let Some(status) = child.try_wait()? {
            break status;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    if !status.success() {
        anyhow::bail!(
            "--scaling: fre sweep {} failed ({status})",
            scenario.display()
        );
    }
    Ok((t0.elapsed().as_secs_f64(), peak))
}

/// The paths `--simd` names: `auto`, `all`, or path names, each available here.
fn simd_paths(names: &[String]) -> Result<Vec<SimdPath>> {
    let mut paths = Vec::new();
    for name in names {
        match name.as_str() {
            "auto" => paths.push(SimdPath::current()),
            "all" => paths.extend(SimdPath::available()),
            other => paths.push(SimdPath::parse(other, "--simd")?),
        }
    }
    paths.dedup();
    Ok(paths)
}

/// Refuses, before anything is allocated, an instance count of 0 or one whose parameters and
/// records would not fit the memory fre may use (`explore::limits`).
fn check_sizes(args: &BenchArgs) -> Result<()> {
    let limit = memory_limit();
    let per = (std::mem::size_of::<crate::model::Params>()
        + std::mem::size_of::<crate::model::SummaryRecord>()) as f64;
    for (flag, sizes) in [
        ("--sizes", Some(&args.sizes)),
        ("--gpu-sizes", args.gpu_sizes.as_ref()),
    ] {
        for &n in sizes.into_iter().flatten() {
            if n == 0 {
                anyhow::bail!("{flag}: 0 instances; give counts of at least 1");
            }
            if let Some(why) = limit.exceeded_by(n as f64 * per) {
                anyhow::bail!("{flag}: {n} instances hold parameters and records of {why}");
            }
        }
    }
    Ok(())
}
