//! The CPU backend's SIMD paths (`fre::cpu::simd`): every path this processor has gives the
//! portable path's records bit for bit, over designs that take every branch of the step, and
//! the dispatch picks the widest path the processor reports.
//!
//! Bit for bit is stronger than the f32/f64 tolerance rules of the model tests: every path does
//! the same IEEE operations lane by lane, with no fused multiply-add, so any difference at all
//! is a bug in a path.
//!
//! A processor without AVX-512 runs that path too, under emulation: the last test boots a
//! guest whose emulated processor has it (`emulated`) and runs the other tests there.

mod common;
mod emulated;

use std::path::PathBuf;
use std::time::Duration;

use fre::cpu::ensemble::run_continued_on;
use fre::cpu::{run_ensemble_on, SimdPath};
use fre::model::{Params, Precision, Scenario};

/// The baseline with `overrides` (`--set` syntax) over a 2 s horizon.
fn design(overrides: &[&str]) -> Params {
    let mut all: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    all.push("t_end=2".into());
    Scenario::builtin_baseline(&all)
        .unwrap_or_else(|e| panic!("{overrides:?}: {e}"))
        .params
}

/// Designs of several shapes, each with enough gain variants to fill a batch of every path
/// (32 f32 lanes on AVX-512) and leave a partial one, taking the step's branches: one, six and
/// 32 chambers; arcs that overlap (the pulse per chamber) and that do not (one pulse per
/// lane); dark chambers; a stalled, clamped rotor; every option of the step
/// (`common::options`), integral action beside instances without it in the same batches; and
/// one instance that goes non-finite among healthy ones.
fn designs() -> Vec<Params> {
    // The shapes and states the vectors' masks must handle (a rotor started fast, which the
    // governor brakes, among them), then every option of the step (`common::options`).
    let shapes: [&[&str]; 6] = [
        &[],
        &["n_chambers=1"],
        &["n_chambers=32", "theta_pw_deg=20"],
        &["theta_pw_deg=100", "omega0=40"],
        &["t_min=480"],
        &["tau0=40"],
    ];
    let mut variants: Vec<Params> = shapes.iter().map(|v| design(v)).collect();
    variants.extend(
        common::options::options(&design(&[]))
            .into_iter()
            .map(|(_, p)| p),
    );
    let mut out = Vec::new();
    for base in variants {
        // A full batch of the widest path (32 f32 lanes) and a partial one.
        for i in 0..35 {
            out.push(Params {
                kp: 0.2 + 0.045 * i as f64,
                kd: 0.35 * (i % 5) as f64 / 4.0,
                // Every third instance of an integral variant without it.
                ki: if i % 3 == 0 { 0.0 } else { base.ki },
                ..base.clone()
            });
        }
    }
    out[40].t_source = 1e306;
    out
}

#[test]
fn every_available_path_gives_the_portable_records_bit_for_bit() {
    let designs = designs();
    for precision in [Precision::F32, Precision::F64] {
        let reference = run_ensemble_on(&designs, precision, SimdPath::Portable);
        assert!(
            reference[40].status != fre::model::RunStatus::Ok,
            "the blow-up instance must fail: {:?}",
            reference[40]
        );
        for path in SimdPath::available() {
            let got = run_ensemble_on(&designs, precision, path);
            for (i, (g, r)) in got.iter().zip(&reference).enumerate() {
                // Debug text compares NaN fields too (a NaN is not == itself).
                assert_eq!(
                    format!("{g:?}"),
                    format!("{r:?}"),
                    "{} {precision:?}, design {i}",
                    path.name()
                );
            }
            eprintln!(
                "{} {precision:?}: {} records identical",
                path.name(),
                got.len()
            );
        }
    }
}

/// A run continued past its horizons (`continue_all`, what `until: settled` runs on the
/// CPU) gives, on every path, each instance's record bit for bit the portable path's direct
/// run to the horizon it stopped at. A quarter of the designs (every branch still taken), a
/// schedule of 0.25, 0.5 and 1 s, and a stop rule that stops some lanes of each batch at each
/// horizon while the others go on.
#[test]
fn every_path_continues_a_run_to_the_direct_run_s_records() {
    let designs: Vec<Params> = designs().into_iter().step_by(4).collect();
    let horizons = [0.25, 0.5, 1.0];
    let stops = |i: usize, h: usize| (i + h).is_multiple_of(3);
    for precision in [Precision::F32, Precision::F64] {
        let direct = common::continued::direct_runs(&designs, &horizons, |at| {
            run_ensemble_on(at, precision, SimdPath::Portable)
        });
        for path in SimdPath::available() {
            let stop = |i: usize, h: usize, _: &fre::model::SummaryRecord| stops(i, h);
            let got = run_continued_on(&designs, &horizons, precision, path, &stop)
                .expect("not interrupted");
            common::continued::assert_continued_as_direct(
                &got,
                &direct,
                &horizons,
                stops,
                &format!("{} {precision:?}", path.name()),
            );
            eprintln!(
                "{} {precision:?}: {} continued records identical",
                path.name(),
                got.len()
            );
        }
    }
}

/// The processor's feature flags as the kernel reports them (x86-64 Linux).
fn cpu_flags() -> Option<Vec<String>> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("flags"))?;
    Some(
        line.split(':')
            .nth(1)?
            .split_whitespace()
            .map(String::from)
            .collect(),
    )
}

#[test]
fn the_dispatch_picks_the_widest_path_the_processor_reports() {
    let widest = SimdPath::widest();
    match (cfg!(target_arch = "x86_64"), cpu_flags()) {
        (true, Some(flags)) => {
            let has = |f: &str| flags.iter().any(|x| x == f);
            let expected = if has("avx512f") {
                SimdPath::Avx512
            } else if has("avx2") && has("fma") {
                SimdPath::Avx2
            } else {
                SimdPath::Portable
            };
            assert_eq!(widest, expected, "cpuinfo flags say {}", expected.name());
        }
        _ => assert_eq!(widest, SimdPath::Portable),
    }
    assert_eq!(SimdPath::available()[0], widest);
    assert!(SimdPath::available().contains(&SimdPath::Portable));
    // Nothing below the binary reads FRE_SIMD: a library caller runs the widest path until it
    // chooses another (the binary chooses from its settings), and can go back.
    assert_eq!(SimdPath::current(), widest);
    SimdPath::choose(Some(SimdPath::Portable));
    assert_eq!(SimdPath::current(), SimdPath::Portable);
    SimdPath::choose(None);
    assert_eq!(SimdPath::current(), widest);
}

/// `fre bench` names the path it ran and its batch width, and FRE_SIMD chooses it (unset,
/// empty or `auto`: the widest).
#[test]
fn fre_bench_names_the_path_and_fre_simd_chooses_it() {
    let out = std::env::temp_dir().join(format!("fre-simd-bench-{}", std::process::id()));
    for (env, want) in [
        (None, SimdPath::widest()),
        // Empty and `auto` are the default, not path names.
        (Some(""), SimdPath::widest()),
        (Some("auto"), SimdPath::widest()),
        (Some("sse2"), SimdPath::Portable),
    ] {
        if env == Some("sse2") && !cfg!(target_arch = "x86_64") {
            continue;
        }
        let mut cmd = common::fre_command(&common::repo_path(""));
        cmd.args([
            "bench", "--sizes", "40", "--cpu", "f64", "--gpu", "no", "--out",
        ])
        .arg(&out)
        .env_remove(fre::cli::settings::SIMD);
        if let Some(v) = env {
            cmd.env(fre::cli::settings::SIMD, v);
        }
        let run = cmd.output().unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("bench.json")).unwrap()).unwrap();
        assert_eq!(json["points"][0]["simd"], want.name(), "{env:?}: {json}");
        assert_eq!(
            json["points"][0]["batch_lanes"],
            want.lanes(Precision::F64),
            "{env:?}: {json}"
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
    let bad = common::fre_command(&common::repo_path(""))
        .args(["run"])
        .env(fre::cli::settings::SIMD, "avx9")
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("FRE_SIMD=avx9: not a SIMD path"),
        "{stderr}"
    );
}

/// The AVX-512 path where this processor lacks it: the tests above, run again in a guest whose
/// emulated processor has AVX-512F (`emulated`, Bochs), must pick AVX-512 there and find its
/// records, f32 and f64, bit for bit the portable path's. Skipped, and says so, where the
/// processor has AVX-512 (the tests above ran it) or the emulator is missing, except under
/// `CI`, where `.ci/run` installs it and a missing piece fails the test.
#[test]
fn the_avx512_path_under_emulation_gives_the_portable_records_bit_for_bit() {
    if !cfg!(target_arch = "x86_64") {
        eprintln!("skipped: AVX-512 is an x86-64 path");
        return;
    }
    if SimdPath::available().contains(&SimdPath::Avx512) {
        eprintln!("skipped: this processor has AVX-512, which the tests above ran directly");
        return;
    }
    if let Err(what) = emulated::check() {
        common::skip_unless_ci(
            &format!("{what} is missing"),
            ".ci/run installs it: scripts/emulation/install.sh",
        );
        return;
    }
    let dir = std::env::temp_dir().join(format!("fre-emulated-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // This test binary, and fre at the path the bench test calls it by.
    let fre = PathBuf::from(env!("CARGO_BIN_EXE_fre"));
    let binaries = [
        (
            std::env::current_exe().unwrap(),
            PathBuf::from("/simd_paths"),
        ),
        (fre.clone(), fre),
    ];
    let run = emulated::run_in_guest(
        &dir,
        &binaries,
        "/simd_paths --skip under_emulation --test-threads=1 --nocapture 2>&1",
        Duration::from_secs(1200),
    );
    eprintln!("the guest ran for {:.0} s", run.seconds);
    let console = &run.console;
    assert!(
        run.cpu_flags().contains(&"avx512f"),
        "the guest's processor lacks avx512f: {:?}\n{console}",
        run.cpu_flags()
    );
    for precision in [Precision::F32, Precision::F64] {
        for line in [
            format!(
                "avx512 {precision:?}: {} records identical",
                designs().len()
            ),
            format!(
                "avx512 {precision:?}: {} continued records identical",
                designs().len().div_ceil(4)
            ),
        ] {
            assert!(
                console.contains(&line),
                "no '{line}' in the guest's console:\n{console}"
            );
        }
    }
    let picked = "test the_dispatch_picks_the_widest_path_the_processor_reports ... ok";
    assert!(console.contains(picked), "{console}");
    assert_eq!(
        run.exit_code(),
        Some(0),
        "the guest's tests failed:\n{console}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
