//! `fre calibrate`: the calibration file's checks, and a small calibration end to end through
//! the real binary (its best candidate really is the lowest loss, and `--write-baseline`
//! writes scenarios that load and hold the best values).

use crate::common;

use std::path::{Path, PathBuf};

use common::repo_path;
use fre::paper::calibrate::config::Calibration;
use fre::paper::claims::ClaimId;

fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch("calibration", name);
    std::fs::copy(
        repo_path("scenarios/baseline.json"),
        dir.join("baseline.json"),
    )
    .unwrap();
    dir
}

/// A calibration file over two open parameters (plus the amended model's filter).
fn calibration_text(ranges: &str, candidates: usize) -> String {
    format!(
        r#"{{
  "name": "tiny",
  "baseline": "baseline.json",
  "search": {{ "candidates": {candidates}, "rounds": 1, "per_round": 4, "elites": 2, "shrink": 0.3 }},
  "ranges": {{ {ranges} }},
  "amended": {{ "description": "filtered derivative", "ranges": {{ "kd_filter_tau": {{ "min": 0.01, "max": 0.3, "scale": "log" }} }} }}
}}"#
    )
}

const TWO_RANGES: &str = r#""a_vane": { "min": 5e-5, "max": 1e-4, "scale": "log" }, "tau_em_max": { "min": 4, "max": 9 }"#;

fn load(dir: &Path, text: &str) -> Result<Calibration, String> {
    let path = dir.join("calibration.json");
    std::fs::write(&path, text).unwrap();
    Calibration::load(&path).map_err(|e| e.to_string())
}

#[test]
fn bad_calibration_files_are_refused_with_the_field_named() {
    let dir = scratch("bad");
    let cases = [
        (
            calibration_text(TWO_RANGES, 8).replace("\"rounds\"", "\"rouns\""),
            "rouns",
        ),
        (
            calibration_text(r#""inertia": { "min": 0.5, "max": 1 }"#, 8),
            "ranges.inertia",
        ),
        (
            calibration_text(r#""a_vane": { "min": 1e-4, "max": 5e-5 }"#, 8),
            "min < max",
        ),
        (
            calibration_text(r#""k_cw": { "min": 0, "max": 5, "scale": "log" }"#, 8),
            "log range",
        ),
        (
            calibration_text(r#""a_vain": { "min": 1, "max": 2 }"#, 8),
            "a_vain",
        ),
        (calibration_text(TWO_RANGES, 0), "candidates"),
        (
            calibration_text(r#""kd_filter_tau": { "min": 0.01, "max": 0.1 }"#, 8),
            "kd_filter_tau",
        ),
        (
            calibration_text(TWO_RANGES, 8).replace(
                "\"search\"",
                r#""priorities": { "speed_bond": 1 }, "search""#,
            ),
            "priorities.speed_bond: not a claim of the loss",
        ),
        (
            calibration_text(TWO_RANGES, 8)
                .replace("\"search\"", r#""priorities": { "walls": 0 }, "search""#),
            "priorities.walls: 0: a priority is 1, 2 or 3",
        ),
    ];
    for (text, needle) in cases {
        let err = load(&dir, &text).expect_err(needle);
        assert!(err.contains(needle), "{needle:?} not in {err:?}");
    }
    let ok = load(&dir, &calibration_text(TWO_RANGES, 8)).unwrap();
    assert_eq!(
        ok.priorities,
        vec![2; 15],
        "unranked claims share the default rank"
    );
    let ranked = load(
        &dir,
        &calibration_text(TWO_RANGES, 8)
            .replace("\"search\"", r#""priorities": { "walls": 1 }, "search""#),
    )
    .unwrap();
    assert_eq!(ranked.priorities[3], 1);
    assert_eq!(ranked.priorities.iter().filter(|&&p| p == 1).count(), 1);
    assert_eq!(ok.models.len(), 2);
    assert_eq!(ok.models[1].ranges.len(), 3);
    // Every other open parameter is reported as held.
    assert!(ok.held.contains(&"k_cw".to_string()) && !ok.held.contains(&"a_vane".to_string()));
}

#[test]
fn a_small_calibration_end_to_end() {
    let dir = scratch("e2e");
    std::fs::write(
        dir.join("calibration.json"),
        calibration_text(TWO_RANGES, 8),
    )
    .unwrap();
    let out = dir.join("out");
    // Loaded before the run, which rewrites the baseline (--write-baseline).
    let cal = load(&dir, &calibration_text(TWO_RANGES, 8)).unwrap();
    let output = common::fre_command(&dir)
        .args([
            "calibrate",
            "calibration.json",
            "--backend",
            "cpu",
            "--quiet",
            "--write-baseline",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    for model in ["paper", "amended"] {
        let best: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(model).join("best.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(best["candidates"], 12);
        let csv = std::fs::read_to_string(out.join(model).join("candidates.csv")).unwrap();
        let losses: Vec<f64> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect();
        assert_eq!(losses.len(), 12);
        let lowest = losses.iter().cloned().fold(f64::INFINITY, f64::min);
        assert_eq!(best["loss"].as_f64().unwrap(), lowest);
        // The per-claim scores add up to the loss (each capped at 4, plus 0.5 per missed claim).
        let sum: f64 = best["claims"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["score"].as_f64().unwrap())
            .map(|s| s.min(4.0) + if s > 0.0 { 0.5 } else { 0.0 })
            .sum();
        assert!((sum - lowest).abs() < 1e-9, "{sum} vs {lowest}");
        let a = best["params"]["a_vane"]["value"].as_f64().unwrap();
        assert!((5e-5..=1e-4).contains(&a), "{a}");
        // Where the fit came from: the build, the files, and a hash of the baseline it
        // started from, this model's ranges and the search plan.
        assert!(best["calibration_file"]
            .as_str()
            .unwrap()
            .ends_with("calibration.json"));
        let p = &best["provenance"];
        assert!(p["scenario_file"]
            .as_str()
            .unwrap()
            .ends_with("baseline.json"));
        let params = common::check_provenance(p, &[]);
        assert_eq!(params, cal.baseline.params);
        let space = cal.models.iter().find(|m| m.model == model).unwrap();
        assert_eq!(
            p["grid_hash"],
            fre::explore::fingerprint::grid_hash(&(&params, &space.ranges, &cal.search)).as_str()
        );
    }
    // The written scenarios load, carry the best values to four digits, and keep the notes.
    let baseline = fre::explore::load_scenario(&dir.join("baseline.json"), &[]).unwrap();
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("paper/best.json")).unwrap())
            .unwrap();
    let want = best["params"]["tau_em_max"]["value"].as_f64().unwrap();
    assert!((baseline.params.tau_em_max - want).abs() <= 1e-3 * want);
    assert!(baseline.notes["tau_em_max"].starts_with("open. Calibrated"));
    assert_eq!(baseline.notes["kp"], "paper 10.1");
    let amended = fre::explore::load_scenario(&dir.join("amended.json"), &[]).unwrap();
    assert!(amended.params.kd_filter_tau >= 0.01 && amended.params.kd_filter_tau <= 0.3);
    assert_eq!(baseline.params.kd_filter_tau, 0.0);
}

/// One candidate's claim measures on `backend`, through the same experiments and measure the
/// calibration uses.
fn measures_on(backend: common::Backend) -> fre::paper::calibrate::loss::ClaimMeasures {
    use fre::paper::experiments::Plan;
    let sc = common::scenario("scenarios/baseline.json");
    let params = Plan::calibration().params(&sc.params);
    let records = backend.run(&params);
    fre::paper::calibrate::loss::measure(&Plan::calibration().split(&records, &params), &sc.regimes)
}

// The calibration runs on any backend: the continuous measures of the shipped baseline agree
// with the f64 reference to f32 accuracy (the discrete ones, a knee or a regime share, may step
// where a run sits on a threshold, so they are not compared).
for_each_backend!(
    claim_measures_agree_across_backends,
    |backend: common::Backend| {
        let reference = measures_on(common::Backend::CpuF64);
        let m = measures_on(backend);
        // (claim, part, rel tol)
        let pairs = [
            // The EM side is a clamped, switching signal: f32 rounding moves it by up to ~2e-3
            // (tests/gpu/gpu_backend.rs), so its shares get 5e-3.
            (ClaimId::FEmStart, 0, 5e-3),
            (ClaimId::FEmMiddle, 0, 5e-3),
            // f32 temperatures near 400 °C, stepped by ~1e-3 °C a step, drift ~0.1 °C over 8000 steps.
            (ClaimId::Walls, 0, 5e-4),
            (ClaimId::Core, 0, 5e-4),
            (ClaimId::Recommended, 1, 5e-3),
            (ClaimId::SpeedBand, 0, 2e-2),
        ]
        .map(|(id, part, tol)| (id, m.of(id)[part], reference.of(id)[part], tol));
        for (name, got, want, tol) in pairs {
            assert!(
                common::rel_diff(got, want) <= tol,
                "{backend:?} {name}: {got} vs f64 {want} (rel tol {tol})"
            );
        }
    }
);

/// Where the calibration and `fre reproduce` run the same experiment (the 10.1 run, the gain
/// grid, the capped distributions), the loss's "met" (score 0) is `fre reproduce`'s verdict,
/// on both shipped fits. Both take the measure from the claims table, so what this still checks
/// is that the calibration's plan and the reproduction's lay those experiments out alike.
#[test]
fn the_loss_and_the_report_agree_where_they_run_the_same_experiment() {
    use fre::paper::calibrate::loss::{measure, LOSS_CLAIMS};
    use fre::paper::experiments::Plan;
    use fre::paper::reproduce::evaluate_claims;
    let same = [
        ClaimId::FEmStart,
        ClaimId::FEmMiddle,
        ClaimId::Walls,
        ClaimId::Core,
        ClaimId::Knee,
        ClaimId::Recommended,
        ClaimId::CappedSlope,
    ];
    for path in ["scenarios/baseline.json", "scenarios/amended.json"] {
        let sc = common::scenario(path);
        let params = Plan::calibration().params(&sc.params);
        let records = common::Backend::CpuF64.run(&params);
        let scores = measure(&Plan::calibration().split(&records, &params), &sc.regimes).scores();
        let evaluation = evaluate_claims(
            &sc.params,
            &sc.regimes,
            &fre::backend::Backend::Cpu(fre::model::Precision::F64),
        )
        .unwrap();
        for id in same {
            let i = LOSS_CLAIMS.iter().position(|c| c.id == id).unwrap();
            let verdict = evaluation.reproduced(id);
            assert_eq!(
                scores[i] == 0.0,
                verdict,
                "{path} {id}: score {} but verdict {verdict}",
                scores[i]
            );
        }
    }
}

/// The boundary measures read the grid as documented: the stall boundary is the midpoint
/// between the last running and the first stalled load, the collapse measure the lowest source
/// that does not collapse. Shown by editing one real candidate's records.
#[test]
fn boundary_measures_follow_the_grid() {
    use fre::paper::calibrate::loss::measure;
    use fre::paper::experiments::{Plan, LOADS, SOURCE_TEMPERATURES};
    let sc = common::scenario("scenarios/baseline.json");
    let params = Plan::calibration().params(&sc.params);
    let mut records = common::Backend::CpuF64.run(&params);
    let load0 = 1 + SOURCE_TEMPERATURES.len();
    // Stall from 7.0 N m on: a rotor that never turns.
    let first_stalled = LOADS.iter().position(|&t| t == 7.0).unwrap();
    for r in &mut records[load0 + first_stalled..load0 + LOADS.len()] {
        r.omega_max = 0.0;
    }
    // Collapse up to 325 °C: walls below t_min.
    for r in &mut records[1..4] {
        r.t_wall_mean = sc.params.t_min - 10.0;
    }
    let m = measure(&Plan::calibration().split(&records, &params), &sc.regimes);
    assert_eq!(m.of(ClaimId::Stall), [6.75]);
    assert_eq!(m.of(ClaimId::Collapse), [350.0]);
    assert_eq!(m.scores()[5], 0.0, "collapse boundary at 350 °C meets 10.2");
    assert_eq!(
        m.scores()[8],
        (0.75 - 0.5) / 0.5,
        "6.75 N m misses 7.5 ± 0.5 by half a tolerance"
    );
}

/// Off the grid the two pipelines read a boundary differently, as `OffGrid` documents: the
/// calibration extends it (9.25 N m when nothing stalls up to 9 N m, 0.25 N m when the first
/// load stalls, 25 °C past the hottest source when every source collapses), the report leaves
/// it unknown (NaN, not met).
#[test]
fn a_boundary_off_the_grid_is_extended_or_unknown() {
    use fre::paper::claim_records::OffGrid;
    use fre::paper::claims::claim;
    use fre::paper::experiments::{Plan, LOADS, SOURCE_TEMPERATURES};
    let sc = common::scenario("scenarios/baseline.json");
    let params = Plan::calibration().params(&sc.params);
    let base = common::Backend::CpuF64.run(&params);
    let load0 = 1 + SOURCE_TEMPERATURES.len();
    let loads = load0..load0 + LOADS.len();
    let stall = claim(ClaimId::Stall);
    let collapse = claim(ClaimId::Collapse);
    let read = |records: &[fre::SummaryRecord], off: OffGrid| {
        let e = Plan::calibration().split(records, &params).claim_records(
            &sc.regimes,
            &Default::default(),
            off,
        );
        (stall.measured(&e)[0], collapse.measured(&e)[0])
    };
    // Nothing stalls: the loads all run at the target.
    let mut running = base.clone();
    for r in &mut running[loads.clone()] {
        r.omega_max = sc.params.omega_target;
    }
    assert_eq!(read(&running, OffGrid::Extended).0, 9.25);
    assert!(read(&running, OffGrid::Unknown).0.is_nan());
    // Every load stalls.
    let mut stalled = base.clone();
    for r in &mut stalled[loads] {
        r.omega_max = 0.0;
    }
    assert_eq!(read(&stalled, OffGrid::Extended).0, 0.25);
    assert!(read(&stalled, OffGrid::Unknown).0.is_nan());
    // Every source collapses.
    let mut cold = base.clone();
    for r in &mut cold[1..load0] {
        r.t_wall_mean = sc.params.t_min - 10.0;
    }
    assert_eq!(read(&cold, OffGrid::Extended).1, 725.0);
    assert!(read(&cold, OffGrid::Unknown).1.is_nan());
    assert!(!collapse.met(&[f64::NAN]));
}
