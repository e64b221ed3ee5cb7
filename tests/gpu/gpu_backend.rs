//! The GPU backend against the CPU backend: batching changes nothing, and the kernel agrees
//! with CPU-f32 and CPU-f64 on the baseline and on 20 random scenarios away from regime
//! boundaries. On a machine without an adapter these tests say so and pass, unless `CI` is set
//! (CI runs them on lavapipe).

use crate::common;

use common::{assert_columns_agree, baseline, gpu, nudged, rel_diff, spread_of, Backend, NUDGES};
use fre::gpu::Batching;
use fre::model::columns::{Column, Sensitivity};
use fre::model::record::COLUMNS;
use fre::model::{classify, Params, Precision, RegimeThresholds};

#[test]
fn batching_does_not_change_a_bit() {
    let Some(gpu) = gpu() else { return };
    let base = baseline();
    let params: Vec<Params> = (0..10)
        .map(|i| Params {
            kp: 0.4 + 0.1 * i as f64,
            t_end: 0.5,
            n_chambers: if i == 7 { 5 } else { 6 },
            ..base.clone()
        })
        .collect();
    let whole = gpu
        .run_batched(
            &params,
            Batching {
                instances: Some(params.len()),
                steps: Some(500),
            },
        )
        .unwrap();
    let tiny = gpu
        .run_batched(
            &params,
            Batching {
                instances: Some(3),
                steps: Some(7),
            },
        )
        .unwrap();
    assert_eq!(whole, tiny);
    assert!(whole.iter().all(|r| r.steps_run == 500));
}

/// Largest relative differences seen, per metric, over all compared scenarios.
#[derive(Default)]
struct Worst(std::collections::BTreeMap<&'static str, f64>);

impl Worst {
    fn note(&mut self, name: &'static str, d: f64) {
        let e = self.0.entry(name).or_insert(0.0);
        *e = e.max(d);
    }
}

/// Compares the GPU record of each scenario with CPU-f32 and CPU-f64.
fn compare(scenarios: &[Params], worst_f32: &mut Worst, worst_f64: &mut Worst) {
    let thresholds = RegimeThresholds::default();
    let on_gpu = Backend::Gpu.run(scenarios);
    let on_f32 = Backend::CpuF32.run(scenarios);
    let on_f64 = Backend::CpuF64.run(scenarios);
    // The model's own spread (see `nudged`), in f32 on both f32 backends.
    let nudges: Vec<Params> = scenarios.iter().flat_map(nudged).collect();
    let spread_gpu = Backend::Gpu.run(&nudges);
    let spread_cpu = Backend::CpuF32.run(&nudges);
    for (i, p) in scenarios.iter().enumerate() {
        let g = &on_gpu[i];
        let regime = classify(g, p, &thresholds);
        let range = NUDGES * i..NUDGES * (i + 1);
        // The spread of either f32 backend around its own unnudged run, the larger.
        let spread = |c: &Column<fre::model::SummaryRecord>| {
            spread_of(c, g, &spread_gpu[range.clone()]).max(spread_of(
                c,
                &on_f32[i],
                &spread_cpu[range.clone()],
            ))
        };
        // Against f64 the EM side also carries f32's own accumulated rounding of a clamped,
        // switching signal (seen: 1.8e-3 on a coil's energy where GPU and CPU f32 agree), so
        // its relative floor is 3e-3 rather than 1e-3.
        for (label, other, worst, floor) in [
            ("cpu-f32", &on_f32[i], &mut *worst_f32, 1e-3),
            ("cpu-f64", &on_f64[i], &mut *worst_f64, 3e-3),
        ] {
            assert_eq!(
                classify(other, p, &thresholds),
                regime,
                "scenario {i}: regime differs"
            );
            assert_columns_agree(
                &format!("scenario {i} ({regime}), gpu vs {label}"),
                g,
                other,
                spread,
                floor,
                |name, d| worst.note(name, d),
            );
        }
    }
}

/// 20 scenarios drawn around the baseline, away from regime boundaries: kept only when (a) the
/// regime does not change under ±2 % of load and source temperature and (b) the model is well
/// conditioned there: on the f64 reference, perturbing omega0 and t_source by 2e-7 relative (a
/// couple of f32 ulps) moves no compared metric by more than 2e-4 (an amplification of at most
/// 1000). Near a boundary (a wall
/// hovering at t_min, a crawling stall) a one-ulp change flips gates and the metrics move by
/// percents whatever the backend; those scenarios test the model's sensitivity, not the kernel.
fn random_scenarios() -> Vec<Params> {
    let base = baseline();
    let thresholds = RegimeThresholds::default();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut kept = Vec::new();
    let mut tried = 0;
    while kept.len() < 20 {
        tried += 1;
        assert!(
            tried < 2000,
            "only {} well-conditioned scenarios in {tried} draws",
            kept.len()
        );
        let p = Params {
            kp: uniform(0.3, 1.6),
            kd: uniform(0.05, 0.35),
            kw: uniform(0.2, 1.0),
            t_source: uniform(380.0, 700.0),
            tau0: uniform(0.5, 6.0),
            n_chambers: uniform(3.0, 9.0).floor() as u32,
            ..base.clone()
        };
        let scaled = |tau0: f64, t_source: f64, omega0: f64| Params {
            tau0: p.tau0 * tau0,
            t_source: p.t_source * t_source,
            omega0: p.omega0 * omega0,
            ..p.clone()
        };
        let probes = [
            scaled(1.0, 1.0, 1.0),
            scaled(0.98, 1.0, 1.0),
            scaled(1.02, 1.0, 1.0),
            scaled(1.0, 0.98, 1.0),
            scaled(1.0, 1.02, 1.0),
            scaled(1.0, 1.0, 1.0 + 2e-7),
            scaled(1.0, 1.0 + 2e-7, 1.0),
        ];
        let records = fre::cpu::run_ensemble(&probes, Precision::F64);
        let regimes: Vec<_> = records
            .iter()
            .zip(&probes)
            .map(|(r, q)| classify(r, q, &thresholds))
            .collect();
        let same_regime = regimes.iter().all(|r| *r == regimes[0]);
        // Judged on the smooth columns: the rippling ones are held to the spread measured
        // around each scenario, which is what an ill-conditioned one widens.
        let well_conditioned = records[5..].iter().all(|r| {
            COLUMNS
                .iter()
                .filter(|c| c.sensitivity == Sensitivity::Smooth)
                .all(|c| rel_diff((c.value)(r), (c.value)(&records[0])) <= 2e-4)
        });
        if same_regime && well_conditioned {
            kept.push(p);
        }
    }
    println!("kept {} of {tried} random scenarios", kept.len());
    kept
}

#[test]
fn gpu_agrees_with_cpu_f32_and_f64() {
    if gpu().is_none() {
        return;
    }
    let mut scenarios = vec![baseline()];
    scenarios.extend(random_scenarios());
    // On the baseline the final speed meets 1e-3 outright.
    let on_baseline = Backend::Gpu.run_one(&scenarios[0]);
    for other in [Backend::CpuF32, Backend::CpuF64] {
        let d = rel_diff(
            on_baseline.omega_final,
            other.run_one(&scenarios[0]).omega_final,
        );
        assert!(
            d <= 1e-3,
            "baseline final ω: gpu vs {other:?} differ by {d:.2e}"
        );
    }
    let (mut w32, mut w64) = (Worst::default(), Worst::default());
    compare(&scenarios, &mut w32, &mut w64);
    let thresholds = RegimeThresholds::default();
    let regimes: Vec<String> = Backend::CpuF64
        .run(&scenarios)
        .iter()
        .zip(&scenarios)
        .map(|(r, p)| classify(r, p, &thresholds).to_string())
        .collect();
    println!(
        "{} scenarios, regimes: {}",
        scenarios.len(),
        regimes.join(", ")
    );
    for (name, d) in &w32.0 {
        println!(
            "largest relative difference gpu vs cpu-f32 {name:>12}: {d:.2e}; vs cpu-f64: {:.2e}",
            w64.0[name]
        );
    }
}

/// One kernel per chamber count: a batch mixing 1, 6 and 32 chambers (interleaved, so the
/// host's grouping must put each record back in place) agrees with the CPU backend under the
/// rule of `compare`, and each count's pipeline is compiled once and cached.
#[test]
fn the_per_n_kernels_agree_with_the_cpu_for_1_6_and_32_chambers() {
    let Some(gpu) = gpu() else { return };
    let b = baseline();
    let one = Params {
        n_chambers: 1,
        theta_pw_deg: 300.0,
        ..b.clone()
    };
    let many = Params {
        n_chambers: 32,
        theta_pw_deg: 9.0,
        dt: 2.5e-4,
        ..b.clone()
    };
    let batch = vec![many.clone(), b.clone(), one.clone(), b.clone(), many, one];
    let (mut w32, mut w64) = (Worst::default(), Worst::default());
    compare(&batch, &mut w32, &mut w64);
    let compiled = gpu.compiled_chamber_counts();
    for n in [1, 6, 32] {
        assert!(
            compiled.contains(&n),
            "no kernel for {n} chambers: {compiled:?}"
        );
    }
    // Running again compiles nothing new.
    Backend::Gpu.run(&batch);
    assert_eq!(gpu.compiled_chamber_counts(), compiled);
    for (name, d) in &w32.0 {
        println!("per-N: largest relative difference gpu vs cpu-f32 {name:>12}: {d:.2e}");
    }
}

#[test]
fn an_unknown_adapter_is_an_error_that_lists_the_adapters() {
    if gpu().is_none() {
        return;
    }
    let out = common::fre_command(&common::repo_path(""))
        .args([
            "run",
            "--backend",
            "gpu",
            "--adapter",
            "no-such-adapter-xyz",
            "--out",
        ])
        .arg(std::env::temp_dir().join("fre-no-adapter"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        stderr.contains("no-such-adapter-xyz") && stderr.contains("available"),
        "{stderr}"
    );
}

#[test]
fn no_adapter_at_all_says_what_to_install() {
    // Point the Vulkan loader at no driver: the machine then has no adapter.
    let out = common::fre_command(&common::repo_path(""))
        .args(["run", "--backend", "gpu", "--out"])
        .arg(std::env::temp_dir().join("fre-no-driver"))
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("no GPU adapter") && stderr.contains("mesa-vulkan-drivers"),
        "{stderr}"
    );
}

#[test]
fn gpu_agrees_across_the_kernels_options() {
    if gpu().is_none() {
        return;
    }
    // Every branch of the kernel: every option of the step (`common::options`), and the
    // chamber counts at both ends of 1..=32.
    let b = baseline();
    let mut variants: Vec<Params> = common::options::options(&b)
        .into_iter()
        .map(|(_, p)| p)
        .collect();
    variants.extend([
        // 32 chambers with 9° arcs: a finer step, so that each arc still spans ~20 steps.
        Params {
            n_chambers: 32,
            theta_pw_deg: 9.0,
            dt: 2.5e-4,
            ..b.clone()
        },
        Params {
            n_chambers: 1,
            theta_pw_deg: 300.0,
            ..b.clone()
        },
    ]);
    let (mut w32, mut w64) = (Worst::default(), Worst::default());
    compare(&variants, &mut w32, &mut w64);
    for (name, d) in &w32.0 {
        println!("options: largest relative difference gpu vs cpu-f32 {name:>12}: {d:.2e}; vs cpu-f64: {:.2e}", w64.0[name]);
    }
}
