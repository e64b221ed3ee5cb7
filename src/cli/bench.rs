//! `fre bench`: times each backend on the baseline grid at each size, prints a table and writes
//! results/bench/{bench.json, bench.png}.

use anyhow::Result;
use serde::Serialize;

use super::args::BenchArgs;
use crate::bench::{time_cpu, BenchPoint};
use crate::model::Scenario;
use crate::report::bench_plot::draw_bench;
use crate::report::output_dir::StagedDir;

#[derive(Serialize)]
struct BenchFile<'a> {
    scenario: &'a str,
    horizon_s: f64,
    dt_s: f64,
    cpu_model: String,
    cpu_threads: usize,
    points: &'a [BenchPoint],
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

pub fn bench(args: &BenchArgs) -> Result<()> {
    let scenario = Scenario::builtin_baseline(&[])?;
    let base = &scenario.params;
    let threads = rayon::current_num_threads();
    let cpu = cpu_model();
    println!(
        "baseline grid, {} s at dt = {} s ({} steps); CPU: {cpu}, {threads} threads",
        base.t_end,
        base.dt,
        base.n_steps()
    );
    println!(
        "{:>10} {:>12} {:>10} {:>22}",
        "backend", "instances", "seconds", "instance-steps/s"
    );
    let mut points = Vec::new();
    for &precision in &args.cpu {
        for &n in &args.sizes {
            let p = time_cpu(base, n, precision, args.repeat);
            println!(
                "{:>10} {:>12} {:>10.3} {:>22.4e}",
                p.backend, p.instances, p.seconds, p.instance_steps_per_second
            );
            points.push(p);
        }
    }
    let staged = StagedDir::new(&args.out)?;
    let file = BenchFile {
        scenario: &scenario.name,
        horizon_s: base.t_end,
        dt_s: base.dt,
        cpu_model: cpu.clone(),
        cpu_threads: threads,
        points: &points,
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
