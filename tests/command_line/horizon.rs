//! Per-instance horizons (`sweep.horizon`, `explore::horizon`): every record of a sweep run
//! until settled is bit for bit a direct run of its instance to its own `t_end_s`, on a grid
//! where every stop reason occurs, in f64 and f32; on the GPU within the cross-backend
//! tolerances; a decided stop has the regime the run has at the maximum; a batch of mixed stop
//! times gives the records of its instances run alone; bad horizons are refused naming the field.

use crate::common;

use std::collections::BTreeMap;

use common::{fre_command, gpu, ran, repo_path, same_bits, scenario, scratch};
use fre::backend::Backend;
use fre::explore::horizon::{HorizonSpec, StopReason};
use fre::explore::run::run_sweep;
use fre::explore::sweep::Sweep;
use fre::model::{classify, Params, Precision, Scenario};

/// A grid where every stop reason of `until: settled` occurs: ordinary designs that settle, a
/// load no torque can ever move (stalled), a source below t_min (collapsed), a source that
/// overflows (non-finite); `max` is a shorter maximum's, below. Each test writes it into its
/// own folder (`test`): tests run in parallel, and a shared one is emptied under another's feet.
fn every_stop(test: &str) -> Scenario {
    let text = format!(
        r#"{{"name": "stops", "extends": {:?}, "base": {{"t_core0": null, "t_end": 1.0}},
        "sweep": {{"axes": [{{"param": "t_source", "values": [100, 450, 600, 1e306]}},
                          {{"param": "tau0", "values": [1.0, 3.0, 300.0]}}],
        "horizon": {{"until": "settled", "min_s": 2, "max_s": 128}}}}}}"#,
        repo_path("scenarios/baseline.json")
    );
    let dir = scratch("horizon", &format!("stops-{test}"));
    let path = dir.join("stops.json");
    std::fs::write(&path, text).unwrap();
    fre::explore::load_scenario(&path, &[]).unwrap()
}

#[test]
fn every_record_is_the_direct_run_at_its_own_horizon_for_every_stop_reason() {
    let sc = every_stop("every-record");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    for precision in [Precision::F64, Precision::F32] {
        let backend = Backend::Cpu(precision);
        let mut seen = BTreeMap::new();
        let mut direct_checked = 0;
        run_sweep(&sweep, &sc.regimes, &backend, |chunk| {
            let horizons = chunk.horizons.expect("a sweep with a horizon has them");
            for (k, (r, &(t_end, stop))) in chunk.records.iter().zip(horizons).enumerate() {
                *seen.entry(stop.name()).or_insert(0) += 1;
                let i = chunk.start + k;
                assert_eq!(chunk.params[k].t_end, t_end, "the chunk's params carry it");
                let direct = backend
                    .run(&[Params {
                        t_end,
                        ..sweep.point(i)
                    }])
                    .unwrap()
                    .remove(0);
                assert!(
                    same_bits(&direct, r),
                    "{precision:?}: {} at {t_end} s",
                    sweep.describe(i)
                );
                direct_checked += 1;
            }
            Ok(())
        })
        .unwrap();
        for stop in ["settled", "stalled", "collapsed", "non_finite"] {
            assert!(
                seen.contains_key(stop),
                "{precision:?}: no {stop} in {seen:?}"
            );
        }
        assert_eq!(direct_checked, sweep.len());
    }
    // `max`: the same grid with a maximum too short for any cell to settle.
    let short = HorizonSpec::parse(
        &serde_json::json!({"until": "settled", "min_s": 0.5, "max_s": 1.0}),
        sc.params.dt,
        false,
    )
    .unwrap();
    let (ext, _) = short
        .run(
            &[sweep.point(4)],
            &sc.regimes,
            &Backend::Cpu(Precision::F64),
        )
        .unwrap();
    assert_eq!(ext[0].stop, StopReason::Max);
    assert_eq!(ext[0].t_end_s, 1.0);
}

/// And through the binary: `records.csv`'s t_end_s and stop_reason, a row against `fre run`
/// of its instance at that horizon, and `until: horizon` (every run to the maximum).
#[test]
fn the_records_carry_their_horizon_and_match_fre_run() {
    let dir = scratch("horizon", "binary");
    let path = dir.join("h.json");
    for (until, reason) in [
        (r#""until": "settled", "min_s": 2"#, None),
        (r#""until": "horizon""#, Some("horizon")),
    ] {
        std::fs::write(
            &path,
            format!(
                r#"{{"name": "h", "extends": {:?}, "base": {{"t_core0": null}},
                "sweep": {{"axes": [{{"param": "tau0", "values": [1.0, 3.0]}}],
                "horizon": {{{until}, "max_s": 16}}}}}}"#,
                repo_path("scenarios/baseline.json")
            ),
        )
        .unwrap();
        ran(fre_command(&dir).args([
            "sweep",
            "h.json",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
            "o",
        ]))
        .ok();
        let text = std::fs::read_to_string(dir.join("o/records.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&header[header.len() - 2..], ["t_end_s", "stop_reason"]);
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        for row in &rows {
            if let Some(reason) = reason {
                assert_eq!(row[col("stop_reason")], reason);
                assert_eq!(row[col("t_end_s")], "16");
            }
            ran(fre_command(&dir)
                .args(["run", "h.json", "--backend", "cpu", "--out", "r"])
                .args(["--set", &format!("tau0={}", row[col("tau0")])])
                .args(["--set", &format!("t_end={}", row[col("t_end_s")])]))
            .ok();
            let s: serde_json::Value =
                serde_json::from_slice(&std::fs::read(dir.join("r/summary.json")).unwrap())
                    .unwrap();
            assert_eq!(
                s["record"]["eps_omega"].as_f64().unwrap().to_string(),
                row[col("eps_omega_rad_s")]
            );
            assert_eq!(
                s["record"]["e_th"].as_f64().unwrap().to_string(),
                row[col("e_th_J")]
            );
        }
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("o/summary.json")).unwrap()).unwrap();
        assert_eq!(
            s["horizon"]["until"],
            if reason.is_some() {
                "horizon"
            } else {
                "settled"
            }
        );
        assert_eq!(
            s["horizon"]["stops"]
                .as_object()
                .unwrap()
                .values()
                .map(|v| v.as_u64().unwrap())
                .sum::<u64>(),
            2
        );
    }
}

#[test]
fn a_decided_stop_has_the_regime_of_the_run_at_the_maximum() {
    let sc = every_stop("decided");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let spec = sweep.horizon.clone().unwrap();
    let backend = Backend::Cpu(Precision::F64);
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let (ext, _) = spec.run(&params, &sc.regimes, &backend).unwrap();
    let mut decided = 0;
    for (p, e) in params.iter().zip(&ext) {
        if !matches!(e.stop, StopReason::Stalled | StopReason::Collapsed) {
            continue;
        }
        assert!(e.t_end_s < spec.max_s, "stopped early");
        let at_max = Params {
            t_end: spec.max_s,
            ..p.clone()
        };
        let early = Params {
            t_end: e.t_end_s,
            ..p.clone()
        };
        let r = backend
            .run(std::slice::from_ref(&at_max))
            .unwrap()
            .remove(0);
        assert_eq!(
            classify(&e.record, &early, &sc.regimes),
            classify(&r, &at_max, &sc.regimes),
            "{:?} at {} s",
            e.stop,
            e.t_end_s
        );
        decided += 1;
    }
    assert!(decided >= 2, "{decided} decided runs");
}

/// A batch whose instances stop at different horizons (rounds regroup the ones still running)
/// gives each instance's record as it is run alone.
#[test]
fn a_batch_of_mixed_stop_times_gives_the_records_of_its_instances_alone() {
    let sc = every_stop("mixed");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let spec = sweep.horizon.clone().unwrap();
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    for precision in [Precision::F64, Precision::F32] {
        let backend = Backend::Cpu(precision);
        let (together, _) = spec.run(&params, &sc.regimes, &backend).unwrap();
        let horizons: std::collections::BTreeSet<String> =
            together.iter().map(|e| e.t_end_s.to_string()).collect();
        assert!(horizons.len() >= 2, "mixed stop times: {horizons:?}");
        for (p, t) in params.iter().zip(&together) {
            let (alone, _) = spec
                .run(std::slice::from_ref(p), &sc.regimes, &backend)
                .unwrap();
            assert!(same_bits(&alone[0].record, &t.record), "{precision:?}");
            assert_eq!((alone[0].t_end_s, alone[0].stop), (t.t_end_s, t.stop));
        }
    }
}

/// On the GPU: each record is the CPU-f32 direct run at the GPU's horizon, within the
/// cross-backend tolerance of the smooth columns.
#[test]
fn the_gpu_records_are_of_their_own_horizons() {
    if gpu().is_none() {
        return;
    }
    let sc = scenario("scenarios/baseline.json");
    let base = Params {
        t_core0: None,
        ..sc.params.clone()
    };
    let params: Vec<Params> = [1.0, 3.0, 5.0]
        .iter()
        .map(|&tau0| Params {
            tau0,
            ..base.clone()
        })
        .collect();
    let spec = HorizonSpec::parse(
        &serde_json::json!({"until": "settled", "min_s": 4, "max_s": 64}),
        base.dt,
        false,
    )
    .unwrap();
    let gpu = Backend::Gpu(Box::new(
        fre::gpu::GpuBackend::new(&Default::default()).unwrap(),
    ));
    let (ext, _) = spec.run(&params, &sc.regimes, &gpu).unwrap();
    for (p, e) in params.iter().zip(&ext) {
        let cpu = fre::cpu::run_ensemble(
            &[Params {
                t_end: e.t_end_s,
                ..p.clone()
            }],
            Precision::F32,
        )
        .remove(0);
        assert_eq!(cpu.steps_run, e.record.steps_run);
        for (name, a, b) in [
            ("e_th", cpu.e_th, e.record.e_th),
            ("t_wall_mean", cpu.t_wall_mean, e.record.t_wall_mean),
            ("t_core_final", cpu.t_core_final, e.record.t_core_final),
        ] {
            assert!((a - b).abs() <= 1e-3 * a.abs(), "{name}: cpu {a} gpu {b}");
        }
    }
}

#[test]
fn bad_horizons_are_refused_naming_the_field() {
    let dir = scratch("horizon", "bad");
    for (horizon, axes, needle) in [
        (
            r#"{"until": "settled", "min_s": 8, "max_s": 4}"#,
            "",
            "horizon.min_s",
        ),
        (r#"{"until": "forever", "max_s": 4}"#, "", "horizon.until"),
        (r#"{"until": "settled", "max_s": 4}"#, "", "horizon.min_s"),
        (
            r#"{"until": "settled", "min_s": 1, "max_s": 1e-9}"#,
            "",
            "horizon.max_s",
        ),
        (
            r#"{"until": "settled", "min_s": 1, "max_s": 4}"#,
            r#", {"param": "t_end", "values": [2, 4]}"#,
            "an axis sweeps t_end",
        ),
    ] {
        std::fs::write(
            dir.join("b.json"),
            format!(
                r#"{{"name": "b", "extends": {:?},
                "sweep": {{"axes": [{{"param": "tau0", "values": [1.0]}}{axes}], "horizon": {horizon}}}}}"#,
                repo_path("scenarios/baseline.json")
            ),
        )
        .unwrap();
        ran(fre_command(&dir).args(["sweep", "b.json", "--quiet", "--out", "o"]))
            .refused(&[needle]);
        assert!(!dir.join("o").exists());
    }
}

/// Shards and a resumed journal carry each record's horizon: a sharded sweep with a horizon
/// merges, and an interrupted one resumes, to the unsharded sweep's records byte for byte.
#[test]
fn shards_and_a_resumed_journal_keep_every_record_s_horizon() {
    let dir = scratch("horizon", "shards");
    std::fs::write(
        dir.join("h.json"),
        format!(
            r#"{{"name": "h", "extends": {:?}, "base": {{"t_core0": null}},
            "sweep": {{"axes": [{{"param": "t_source", "values": [100, 450, 600]}},
                              {{"param": "tau0", "values": [1.0, 3.0, 300.0]}}],
            "horizon": {{"until": "settled", "min_s": 2, "max_s": 64}}}}}}"#,
            repo_path("scenarios/baseline.json")
        ),
    )
    .unwrap();
    let fre = |args: &[&str], chunk: &str| {
        ran(fre_command(&dir)
            .args(args)
            .args(["--backend", "cpu", "--quiet"])
            .env("FRE_SWEEP_CHUNK", chunk))
    };
    fre(&["sweep", "h.json", "--out", "whole"], "65536").ok();
    let want = std::fs::read(dir.join("whole/records.csv")).unwrap();
    for s in ["0/2", "1/2"] {
        fre(&["sweep", "h.json", "--shard", s, "--out", "sh"], "65536").ok();
    }
    fre(&["merge", "sh"], "65536").ok();
    assert_eq!(
        std::fs::read(dir.join("sh/merged/records.csv")).unwrap(),
        want
    );
    // Interrupted with SIGKILL once a chunk (one record each) is journaled, then resumed.
    let mut tries = 0;
    loop {
        tries += 1;
        assert!(tries <= 20, "never caught the sweep mid-run");
        let _ = std::fs::remove_dir_all(dir.join("cut.journal"));
        let mut child = fre_command(&dir)
            .args([
                "sweep",
                "h.json",
                "--backend",
                "cpu",
                "--quiet",
                "--out",
                "cut",
            ])
            .env("FRE_SWEEP_CHUNK", "1")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let chunk = dir.join("cut.journal/chunk-0000001.jsonl");
        while !chunk.exists() && child.try_wait().unwrap().is_none() {
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGKILL) };
        let _ = child.wait();
        if dir.join("cut.journal/journal.json").exists() && !dir.join("cut").exists() {
            break;
        }
    }
    let r = fre(&["sweep", "h.json", "--out", "cut", "--resume"], "1").ok();
    assert!(r.stderr.contains("journaled"), "{}", r.stderr);
    assert_eq!(std::fs::read(dir.join("cut/records.csv")).unwrap(), want);
}

/// The indices of the Pareto front of (`x`, ε_ω) over the steady rows of `records.csv`, by brute
/// force (a row is off the front when another is no worse in both and better in one).
fn brute_front(records: &str, x: &str) -> Vec<usize> {
    let mut lines = records.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let points: Vec<(f64, f64, usize)> = lines
        .map(|l| l.split(',').collect::<Vec<&str>>())
        .filter(|r| r[col("regime")] == "steady")
        .map(|r| {
            (
                r[col(x)].parse().unwrap(),
                r[col("eps_omega_rad_s")].parse().unwrap(),
                r[col("index")].parse().unwrap(),
            )
        })
        .collect();
    let mut front: Vec<usize> = points
        .iter()
        .filter(|&&(x, y, _)| {
            !points
                .iter()
                .any(|&(a, b, _)| a <= x && b <= y && (a < x || b < y))
        })
        .map(|p| p.2)
        .collect();
    front.sort();
    front
}

/// Every object key of `v`, at any depth.
fn keys(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                out.push(k.clone());
                keys(x, out);
            }
        }
        serde_json::Value::Array(xs) => xs.iter().for_each(|x| keys(x, out)),
        _ => {}
    }
}

#[test]
fn a_study_whose_records_have_different_horizons_ranks_its_front_by_power() {
    let dir = scratch("horizon", "effort");
    let base = repo_path("scenarios/baseline.json");
    let grid = r#"{"param": "kp", "values": [0.4, 0.6, 0.8, 1.0]},
                  {"param": "kd", "values": [0.05, 0.15, 0.25]}"#;
    // A t_end axis (4, 8, 16 s): energy would favour the short runs; the same grid at one
    // horizon; and a per-instance horizon until settled.
    let studies = [
        (
            "axis",
            r#", {"param": "t_end", "values": [4, 8, 16]}"#,
            "",
            "p_ctrl",
        ),
        ("fixed", "", "", "e_ctrl"),
        (
            "settled",
            "",
            r#", "horizon": {"until": "settled", "min_s": 2, "max_s": 16}"#,
            "p_ctrl",
        ),
    ];
    for (name, extra_axis, horizon, key) in studies {
        std::fs::write(
            dir.join(format!("{name}.json")),
            format!(
                r#"{{"name": "{name}", "extends": {base:?},
                "sweep": {{"axes": [{grid}{extra_axis}]{horizon}}}}}"#
            ),
        )
        .unwrap();
        ran(fre_command(&dir)
            .args(["sweep", &format!("{name}.json"), "--quiet"])
            .args(["--backend", "cpu", "--out", name]))
        .ok();
        let out = dir.join(name);
        let records = std::fs::read_to_string(out.join("records.csv")).unwrap();
        let pareto = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
        let column = if key == "p_ctrl" {
            "p_ctrl_W"
        } else {
            "e_ctrl_J"
        };
        let record_column = if key == "p_ctrl" {
            "p_em_w2_W"
        } else {
            "e_em_J"
        };
        let header: Vec<&str> = pareto.lines().next().unwrap().split(',').collect();
        assert!(header.contains(&column), "{name}: {header:?}");
        let mut listed: Vec<usize> = pareto
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        listed.sort();
        assert_eq!(listed, brute_front(&records, record_column), "{name}");
        if name == "axis" {
            // The test can fail: by energy the front is another set.
            assert_ne!(listed, brute_front(&records, "e_em_J"));
        }
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        let mut all = Vec::new();
        keys(&summary, &mut all);
        let other = if key == "p_ctrl" { "e_ctrl" } else { "p_ctrl" };
        assert!(
            !all.iter().any(|k| k.contains(other)),
            "{name}: {other} in {all:?}"
        );
        assert!(summary["knee"][key].is_f64(), "{name}: {}", summary["knee"]);
        // The explorer page shows the effort's record column first.
        let page = std::fs::read_to_string(out.join("explorer.html")).unwrap();
        assert!(
            page.contains(&format!(r#""shown":[{{"name":"{record_column}""#)),
            "{name}"
        );
    }
    // `fre eval` of points with a t_end column: its front is by power too.
    let mut points = String::from("kp,kd,t_end\n");
    for kp in [0.4, 0.6, 0.8, 1.0] {
        for t_end in [4, 8, 16] {
            points.push_str(&format!("{kp},0.05,{t_end}\n"));
        }
    }
    std::fs::write(dir.join("points.csv"), points).unwrap();
    ran(fre_command(&dir)
        .args(["eval", "points.csv", "--scenario", &base.to_string_lossy()])
        .args(["--backend", "cpu", "--quiet", "--out", "eval"]))
    .ok();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("eval/summary.json")).unwrap()).unwrap();
    let records = std::fs::read_to_string(dir.join("eval/records.csv")).unwrap();
    let mut front: Vec<usize> = summary["front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            assert!(p["p_ctrl"].is_f64() && p.get("e_ctrl").is_none(), "{p}");
            p["index"].as_u64().unwrap() as usize
        })
        .collect();
    front.sort();
    assert_eq!(front, brute_front(&records, "p_em_w2_W"));
}
