//! Maps refined only where the regime changes (`sweep.refine`, `explore::refine`): the refined
//! map agrees with the full finest grid except beside a regime change of the full grid; every
//! run's record is the direct run of its point (with the per-instance horizon too); each design's
//! map is refined on its own; the CLI writes the products the README lists and refuses bad
//! sections, naming the field. (The quadtree's own rules, a known boundary and an island, are the
//! unit tests of `analysis::quadtree`.)

mod common;

use common::{fre_command, ran, repo_path, same_bits, scratch};
use fre::backend::Backend;
use fre::explore::refine::{run_refined, RefinedStudy};
use fre::explore::sweep::Sweep;
use fre::model::{Precision, Regime, Scenario};

/// The regime map's scenario over a coarse `t_source` × `tau0` grid (with `extra` axes after
/// them and `sweep` keys added), refined by `refine`.
fn map_scenario(name: &str, extra_axes: &str, sweep: &str, refine: &str) -> Scenario {
    let text = format!(
        r#"{{"name": "{name}", "extends": {:?}, "base": {{"t_end": 8.0}},
        "sweep": {{"axes": [
            {{"param": "t_source", "values": [200, 300, 400, 500, 600, 700]}},
            {{"param": "tau0", "values": [0.5, 4, 8, 12, 16, 20]}}{extra_axes}],
          "refine": {refine}{sweep}}}}}"#,
        repo_path("scenarios/regime_map.json")
    );
    let dir = scratch("refine", name);
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    Scenario::load(&path, &[]).unwrap()
}

fn refined(sc: &Scenario, precision: Precision) -> (Sweep, RefinedStudy) {
    let sweep = Sweep::from_scenario(sc).unwrap();
    let study = run_refined(&sweep, &sc.regimes, &Backend::Cpu(precision), |_, _| {}).unwrap();
    (sweep, study)
}

#[test]
fn the_refined_map_agrees_with_the_full_grid_except_beside_its_regime_changes() {
    let sc = map_scenario("agree", "", "", r#"{"levels": 2}"#);
    let full_sc = map_scenario("full", "", "", r#"{"levels": 2, "min_level": 2}"#);
    let (_, study) = refined(&sc, Precision::F64);
    let (_, full) = refined(&full_sc, Precision::F64);
    let (nx, ny) = (study.grid.fine_nx(), study.grid.fine_ny());
    assert_eq!((nx, ny), (21, 21));
    assert_eq!(
        full.runs.len(),
        nx * ny,
        "min_level = levels runs every point"
    );
    assert!(full.ran.iter().all(|&r| r));
    assert!(
        study.runs.len() < full.runs.len(),
        "the refinement ran {} of {} points",
        study.runs.len(),
        full.runs.len()
    );
    let at = |s: &RefinedStudy, i: usize, j: usize| -> Regime {
        s.regimes[s.fine_index(fre::analysis::quadtree::FinePoint { map: 0, i, j })]
    };
    let mut disagree = 0;
    let mut changes = std::collections::BTreeSet::new();
    for i in 0..nx {
        for j in 0..ny {
            let g = at(&full, i, j);
            changes.insert(g);
            if at(&study, i, j) == g {
                continue;
            }
            disagree += 1;
            // Beside a regime change of the full grid: a neighbour (of the 8) differs.
            let beside = (i.saturating_sub(1)..=(i + 1).min(nx - 1))
                .any(|a| (j.saturating_sub(1)..=(j + 1).min(ny - 1)).any(|b| at(&full, a, b) != g));
            assert!(
                beside,
                "({i}, {j}): {g:?} on the full grid, away from any change"
            );
        }
    }
    assert!(changes.len() >= 3, "the map has regions: {changes:?}");
    // The README's figure is on the 401 × 313 map; this coarse 6 × 6 map is harder (each coarse
    // cell spans a sixth of the map), so its bound is looser: at most 3 % of the points.
    let share = disagree as f64 / (nx * ny) as f64;
    eprintln!(
        "refined: {} of {} points ran, {disagree} disagree; regimes {changes:?}",
        study.runs.len(),
        nx * ny
    );
    assert!(share <= 0.03, "{disagree} of {} points disagree", nx * ny);
    // Every point that ran has its own regime, the same as on the full grid.
    for r in &study.runs {
        let f = &full.runs[full
            .runs
            .binary_search_by_key(&r.index, |f| f.index)
            .unwrap()];
        assert!(
            same_bits(&r.record, &f.record),
            "{}",
            study.fine.describe(r.index)
        );
        assert_eq!(study.regimes[r.index], r.predicates.regime());
    }
}

#[test]
fn every_run_is_the_direct_run_of_its_point_and_composes_with_the_horizon() {
    let horizon = r#", "horizon": {"until": "settled", "min_s": 2, "max_s": 16}"#;
    for (extra, name) in [("", "plain"), (horizon, "horizon")] {
        let sc = map_scenario(name, "", extra, r#"{"levels": 1}"#);
        for precision in [Precision::F64, Precision::F32] {
            let (_, study) = refined(&sc, precision);
            let backend = Backend::Cpu(precision);
            let params: Vec<_> = study.runs.iter().map(|r| r.params.clone()).collect();
            let direct = backend.run(&params).unwrap();
            let mut stops = std::collections::BTreeSet::new();
            for (r, d) in study.runs.iter().zip(&direct) {
                let point = study.fine.point(r.index);
                match r.horizon {
                    None => assert_eq!(r.params.t_end, point.t_end),
                    Some((t_end, stop)) => {
                        assert_eq!(r.params.t_end, t_end, "the run's own horizon");
                        assert!((2.0..=16.0).contains(&t_end));
                        stops.insert(stop.name());
                    }
                }
                assert_eq!(r.params.t_source, point.t_source);
                assert_eq!(r.params.tau0, point.tau0);
                assert!(
                    same_bits(&r.record, d),
                    "{precision:?} {name}: {}",
                    study.fine.describe(r.index)
                );
            }
            assert_eq!(
                study.horizon.is_some(),
                name == "horizon",
                "the horizon block is there when the sweep has one"
            );
            if name == "horizon" {
                assert!(stops.len() >= 2, "{precision:?}: stops {stops:?}");
            }
        }
    }
}

#[test]
fn each_design_map_is_refined_on_its_own() {
    let kd = r#", {"param": "kd", "values": [0.05, 0.6]}"#;
    let sc = map_scenario("designs", kd, "", r#"{"levels": 2}"#);
    let (_, both) = refined(&sc, Precision::F64);
    assert_eq!(both.grid.maps, 2);
    for (m, kd) in [0.05, 0.6].into_iter().enumerate() {
        let one = map_scenario(
            &format!("kd{m}"),
            &format!(r#", {{"param": "kd", "values": [{kd}]}}"#),
            "",
            r#"{"levels": 2}"#,
        );
        let (_, alone) = refined(&one, Precision::F64);
        assert_eq!(both.map_values(m), vec![("kd", kd)]);
        let (nx, ny) = (both.grid.fine_nx(), both.grid.fine_ny());
        let mut ran = 0;
        for i in 0..nx {
            for j in 0..ny {
                let p = |map| fre::analysis::quadtree::FinePoint { map, i, j };
                let (a, b) = (both.fine_index(p(m)), alone.fine_index(p(0)));
                assert_eq!(both.regimes[a], alone.regimes[b], "kd {kd} ({i}, {j})");
                assert_eq!(both.ran[a], alone.ran[b], "kd {kd} ({i}, {j})");
                ran += usize::from(alone.ran[b]);
            }
        }
        assert!(ran < nx * ny);
    }
}

#[test]
fn the_cli_writes_the_refined_products_with_axis_values() {
    let sc = map_scenario("cli", "", "", r#"{"levels": 2}"#);
    let dir = scratch("refine", "cli-run");
    let out = dir.join("out");
    ran(fre_command(&dir)
        .args(["sweep", &sc.origin, "--out"])
        .arg(&out)
        .arg("--quiet"))
    .ok();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let r = &summary["refine"];
    assert_eq!(r["levels"], 2);
    assert_eq!(r["full_grid_runs"], 21 * 21);
    let runs = r["runs"].as_u64().unwrap() as usize;
    assert!((36..21 * 21).contains(&runs), "{runs}");
    let rounds: u64 = r["runs_per_round"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(rounds as usize, runs);
    // records.csv: a row per run, named by its axis values on the finest grid.
    let records = std::fs::read_to_string(out.join("records.csv")).unwrap();
    let mut lines = records.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (ts, tau) = (
        header.iter().position(|h| *h == "t_source").unwrap(),
        header.iter().position(|h| *h == "tau0").unwrap(),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), runs);
    assert!(rows.iter().any(|r| r[ts] == "225" && r[tau] == "2.25"));
    // map.csv: every point of the finest grid, its regime, whether it ran.
    let map = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let map_rows: Vec<&str> = map.lines().skip(1).collect();
    assert_eq!(map_rows.len(), 21 * 21);
    let ran_rows = map_rows.iter().filter(|l| l.ends_with(",1")).count();
    assert_eq!(ran_rows, runs);
    // map_boundaries.csv: the cells each boundary crosses, with their corners' axis values.
    let cells = std::fs::read_to_string(out.join("map_boundaries.csv")).unwrap();
    assert!(cells.starts_with("boundary,"), "{cells}");
    assert!(cells.lines().skip(1).any(|l| l.starts_with("collapse,")));
    for f in ["regimes.png", "regimes.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn bad_refine_sections_are_refused_naming_the_field() {
    let dir = scratch("refine", "bad");
    let base = repo_path("scenarios/regime_map.json");
    let two =
        r#"[{"param": "t_source", "values": [300, 500]}, {"param": "tau0", "values": [1, 2]}]"#;
    let cases: Vec<(String, &[&str])> = vec![
        (format!(r#"{{"axes": {two}, "refine": {{"levels": 0}}}}"#), &["refine.levels", "0"]),
        (format!(r#"{{"axes": {two}, "refine": {{"levels": 9}}}}"#), &["refine.levels", "9"]),
        (
            format!(r#"{{"axes": {two}, "refine": {{"levels": 2, "min_level": 3}}}}"#),
            &["refine.min_level", "3"],
        ),
        (
            format!(r#"{{"axes": {two}, "refine": {{"levels": 2, "depth": 3}}}}"#),
            &["depth"],
        ),
        (
            r#"{"axes": [{"param": "tau0", "values": [1, 2]}], "refine": {"levels": 2}}"#.into(),
            &["refine", "two axes"],
        ),
        (
            r#"{"axes": [{"param": "t_source", "values": [300]}, {"param": "tau0", "values": [1, 2]}], "refine": {"levels": 2}}"#.into(),
            &["refine", "t_source", "one value"],
        ),
        (
            format!(r#"{{"axes": {two}, "refine": {{"levels": 2}}, "decision": {{}}}}"#),
            &["refine", "decision"],
        ),
        // A whole-number axis cannot be refined: its finest grid needs fractions.
        (
            r#"{"axes": [{"param": "n_chambers", "values": [4, 6]}, {"param": "tau0", "values": [1, 2]}], "refine": {"levels": 2}}"#.into(),
            &["refine", "n_chambers", "4.5"],
        ),
        (format!(r#"{{"axes": {two}, "refine": "yes"}}"#), &["refine: invalid type"]),
        // The finest grid is checked against the memory limit before anything runs (the run
        // below sets FRE_MEMORY_LIMIT=1M; 257 × 257 points need more).
        (
            format!(r#"{{"axes": {two}, "refine": {{"levels": 8}}}}"#),
            &["sweep.refine's finest grid", "257"],
        ),
    ];
    for (k, (sweep, needles)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{k}.json"));
        std::fs::write(
            &path,
            format!(r#"{{"name": "bad{k}", "extends": {base:?}, "sweep": {sweep}}}"#),
        )
        .unwrap();
        let r = ran(fre_command(&dir)
            .args(["sweep"])
            .arg(&path)
            .args(["--out", "out", "--quiet"])
            .env("FRE_MEMORY_LIMIT", "1M"))
        .refused(needles);
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        assert!(!dir.join("out").exists(), "case {k} wrote a folder");
    }
    // A refined sweep is neither sharded nor resumed (each round reads the last one's records),
    // and has no decision for --refine to refine.
    let sc = map_scenario("flags", "", "", r#"{"levels": 1}"#);
    for (flags, needle) in [
        (&["--shard", "0/2"][..], "--shard"),
        (&["--resume"][..], "--resume"),
        (&["--refine"][..], "--refine"),
    ] {
        ran(fre_command(&dir)
            .args(["sweep", &sc.origin, "--out", "flagged", "--quiet"])
            .args(flags))
        .refused(&[needle, "sweep.refine"]);
        assert!(!dir.join("flagged").exists());
    }
}

/// The refinement on the GPU: every run's record is the GPU's direct run of its point, bit for
/// bit (one invocation per instance, whatever its batch), and the map is refined past the
/// coarse grid.
#[test]
fn on_the_gpu_every_run_is_the_gpu_s_direct_run_of_its_point() {
    if common::gpu().is_none() {
        return;
    }
    let sc = map_scenario("gpu", "", "", r#"{"levels": 1}"#);
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let gpu = Backend::Gpu(Box::new(fre::gpu::GpuBackend::new(None).unwrap()));
    let study = run_refined(&sweep, &sc.regimes, &gpu, |_, _| {}).unwrap();
    assert!(study.per_round.len() >= 2, "rounds {:?}", study.per_round);
    let params: Vec<_> = study.runs.iter().map(|r| r.params.clone()).collect();
    // In reverse order, so that each point's batch neighbours differ from the refinement's.
    let mut reversed = params.clone();
    reversed.reverse();
    let mut direct = gpu.run(&reversed).unwrap();
    direct.reverse();
    for (r, d) in study.runs.iter().zip(&direct) {
        assert!(same_bits(&r.record, d), "{}", study.fine.describe(r.index));
    }
}
