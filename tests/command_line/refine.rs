//! Maps refined only where the regime changes (`sweep.refine`, `explore::refine`): the refined
//! map agrees with the full finest grid except beside a regime change of the full grid; every
//! run's record is the direct run of its point (with the per-instance horizon too); each design's
//! map is refined on its own; the CLI writes the products the README lists and refuses bad
//! sections, naming the field. (The quadtree's own rules, a known boundary and an island, are the
//! unit tests of `analysis::quadtree`.)

use crate::common;

use common::{fre_command, ran, ran_within, repo_path, same_bits, scratch};
use fre::backend::Backend;
use fre::explore::refine::{on_backend, run_refined, RefinedStudy};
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
    fre::explore::load_scenario(&path, &[]).unwrap()
}

fn refined(sc: &Scenario, precision: Precision) -> (Sweep, RefinedStudy) {
    let sweep = Sweep::from_scenario(sc).unwrap();
    let backend = Backend::Cpu(precision);
    let study = run_refined(
        &sweep,
        &sc.regimes,
        on_backend(&sweep, &sc.regimes, &backend, |_, _| {}),
    )
    .unwrap();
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
    let printed = ran(fre_command(&dir)
        .args(["sweep", &sc.origin, "--out"])
        .arg(&out)
        .arg("--quiet"))
    .ok()
    .stdout;
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    common::assert_products_listed(&out);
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
    // The summary's counts are the files' (issue 36's mutation run found them held by no
    // test): the finest grid's regimes of map.csv, the runs' regimes of records.csv, the
    // boundary cells of map_boundaries.csv per boundary, the share of the runs that settled.
    let count = |lines: Vec<&str>| {
        let mut m = std::collections::BTreeMap::<String, u64>::new();
        for l in lines {
            *m.entry(l.to_string()).or_default() += 1;
        }
        serde_json::to_value(m).unwrap()
    };
    let map_header: Vec<&str> = map.lines().next().unwrap().split(',').collect();
    let regime_at = map_header.iter().position(|h| *h == "regime").unwrap();
    let map_regimes = map_rows
        .iter()
        .map(|l| l.split(',').nth(regime_at).unwrap())
        .collect();
    assert_eq!(summary["regime_counts"], count(map_regimes));
    let run_regime = header.iter().position(|h| *h == "regime").unwrap();
    assert_eq!(
        summary["run_regime_counts"],
        count(rows.iter().map(|r| r[run_regime]).collect())
    );
    let by_boundary = count(
        cells
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect(),
    );
    let counted = r["boundary_cells"].as_object().unwrap();
    let mut kinds: Vec<&str> = fre::explore::boundaries::BoundaryKind::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    kinds.sort();
    assert_eq!(
        counted.keys().map(String::as_str).collect::<Vec<_>>(),
        kinds
    );
    for (kind, n) in counted {
        assert_eq!(
            n,
            by_boundary.get(kind).unwrap_or(&serde_json::json!(0)),
            "{kind}"
        );
    }
    let all: u64 = counted.values().map(|n| n.as_u64().unwrap()).sum();
    assert_eq!(all as usize, cells.lines().count() - 1);
    let share = summary["settled_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share) && share > 0.0, "{share}");
    // What it prints: the runs and rounds, each regime's points and each boundary's cells.
    assert!(
        printed.contains(&format!(
            "{runs} runs in {} rounds for a 21 × 21 finest grid",
            r["runs_per_round"].as_array().unwrap().len()
        )),
        "{printed}"
    );
    for (regime, n) in summary["regime_counts"].as_object().unwrap() {
        assert!(
            printed.contains(&format!("{regime:<17} {n} points")),
            "{regime}: {printed}"
        );
    }
    for (kind, n) in r["boundary_cells"].as_object().unwrap() {
        let line = format!("{kind} boundary: {n} finest cells");
        assert_eq!(
            printed.contains(&line),
            n.as_u64() > Some(0),
            "{line}: {printed}"
        );
    }
    // A map no boundary crosses (hot sources, light loads: steady throughout) prints none.
    let calm = dir.join("calm.json");
    std::fs::write(
        &calm,
        format!(
            r#"{{"name": "calm", "extends": {:?}, "base": {{"t_end": 8.0}}, "sweep": {{"axes": [
                {{"param": "t_source", "values": [600, 700]}},
                {{"param": "tau0", "values": [0.5, 1.0]}}], "refine": {{"levels": 1}}}}}}"#,
            repo_path("scenarios/regime_map.json")
        ),
    )
    .unwrap();
    let quiet = ran(fre_command(&dir)
        .args(["sweep", calm.to_str().unwrap(), "--out"])
        .arg(dir.join("calm"))
        .arg("--quiet"))
    .ok()
    .stdout;
    assert!(!quiet.contains("boundary:"), "{quiet}");
    assert!(quiet.contains("points"), "{quiet}");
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
    // A refined sweep is not resumed (it is not journaled; its shards go on from their parts),
    // has no decision for --refine to refine, and its shards write JSON-line parts only.
    let sc = map_scenario("flags", "", "", r#"{"levels": 1}"#);
    for (flags, needles) in [
        (&["--resume"][..], &["--resume", "sweep.refine"][..]),
        (&["--refine"][..], &["--refine", "sweep.refine"]),
        (&["--search"][..], &["--search", "sweep.refine"]),
        (
            &["--shard", "0/2", "--format", "parquet"],
            &["--format parquet", "fre merge"],
        ),
        (&["--shard", "0/37"], &["37 shards", "36"]),
    ] {
        ran(fre_command(&dir)
            .args(["sweep", &sc.origin, "--out", "flagged", "--quiet"])
            .args(flags))
        .refused(needles);
        assert!(!dir.join("flagged").exists());
    }
}

/// Runs shard `shard` of `sc` into `dir/out`, returning what it printed (failing the test
/// should it wait for more than two minutes).
fn shard_of(dir: &std::path::Path, sc: &Scenario, shard: &str, out: &str) -> common::Ran {
    ran_within(
        fre_command(dir).args([
            "sweep", &sc.origin, "--out", out, "--quiet", "--shard", shard,
        ]),
        120,
    )
}

/// Asserts that `merged` holds the files of `whole`, byte for byte, except `summary.json`'s
/// timings (`seconds`, the shards' summed compute time there, and when it ran).
fn same_products(whole: &std::path::Path, merged: &std::path::Path) {
    let names: Vec<_> = std::fs::read_dir(whole)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.len() >= 6, "{names:?}");
    for name in names {
        let (a, b) = (
            std::fs::read(whole.join(&name)).unwrap(),
            std::fs::read(merged.join(&name)).unwrap_or_default(),
        );
        if name == "summary.json" {
            let mut a: serde_json::Value = serde_json::from_slice(&a).unwrap();
            let mut b: serde_json::Value = serde_json::from_slice(&b).unwrap();
            for v in [&mut a, &mut b] {
                v["seconds"] = 0.into();
                v["provenance"]["started_utc"] = "".into();
                v["provenance"]["finished_utc"] = "".into();
            }
            assert_eq!(a, b, "summary.json");
        } else {
            assert!(a == b, "{name} differs between the whole run and the merge");
        }
    }
}

#[test]
fn shards_of_a_refined_map_share_its_rounds_and_merge_to_the_whole_run() {
    // Two maps (a design axis), the per-instance horizon: every round's parts are shared.
    let sc = map_scenario(
        "sharded",
        r#", {"param": "kp", "values": [0.6, 1.2]}"#,
        r#", "horizon": {"until": "settled", "min_s": 2, "max_s": 8}"#,
        r#"{"levels": 2}"#,
    );
    let dir = scratch("refine", "shards-run");
    ran(fre_command(&dir).args(["sweep", &sc.origin, "--out", "whole", "--quiet"])).ok();
    // One after another: the first shard finds no one else and computes every part of every
    // round; the later ones find them all and compute nothing.
    let first = shard_of(&dir, &sc, "0/3", "seq").ok();
    let rounds = first
        .stdout
        .split(" rounds")
        .next()
        .and_then(|s| s.rsplit('(').next())
        .and_then(|n| n.parse::<usize>().ok())
        .expect("the shard says its rounds");
    assert!(rounds >= 3, "{}", first.stdout);
    assert!(
        first.stdout.contains(&format!(
            "computed {} of its {} parts",
            3 * rounds,
            3 * rounds
        )),
        "{}",
        first.stdout
    );
    for s in ["1/3", "2/3"] {
        let later = shard_of(&dir, &sc, s, "seq").ok();
        assert!(later.stdout.contains("computed 0 of"), "{}", later.stdout);
        assert!(
            !later.stderr.contains("refine round"),
            "--quiet: {}",
            later.stderr
        );
    }
    // Without --quiet a shard says each round as it reads it.
    let told = ran_within(
        fre_command(&dir).args(["sweep", &sc.origin, "--out", "seq", "--shard", "1/3"]),
        120,
    )
    .ok();
    assert!(
        told.stderr.contains("refine round 0: 72 points in 3 parts"),
        "{}",
        told.stderr
    );
    ran(fre_command(&dir).args(["merge", "seq", "--quiet"])).ok();
    same_products(&dir.join("whole"), &dir.join("seq/merged"));
    // The merge's compute time is the parts' summed.
    let parts_seconds: f64 = std::fs::read_dir(dir.join("seq"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".manifest.json"))
        .map(|p| {
            let m: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
            // Each part says when and by whom it was computed.
            for key in ["started_utc", "finished_utc"] {
                assert!(m[key].as_str().unwrap().ends_with('Z'), "{key}: {m}");
            }
            assert!(m["round"]["by"].as_str().unwrap().contains('-'), "{m}");
            m["seconds"].as_f64().unwrap()
        })
        .sum();
    let merged: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("seq/merged/summary.json")).unwrap())
            .unwrap();
    let seconds = merged["seconds"].as_f64().unwrap();
    assert!(
        parts_seconds > 0.0 && (seconds - parts_seconds).abs() <= 1e-9 * parts_seconds,
        "{seconds} vs {parts_seconds}"
    );
    // All at once, as an array's tasks run: the same products.
    std::thread::scope(|s| {
        let tasks: Vec<_> = ["0/3", "1/3", "2/3"]
            .map(|k| {
                let (dir, sc) = (&dir, &sc);
                s.spawn(move || shard_of(dir, sc, k, "par"))
            })
            .into_iter()
            .collect();
        for t in tasks {
            t.join().unwrap().ok();
        }
    });
    ran(fre_command(&dir).args(["merge", "par", "--quiet"])).ok();
    same_products(&dir.join("whole"), &dir.join("par/merged"));
    // No claim is left behind.
    for e in std::fs::read_dir(dir.join("par")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.ends_with(".claim"), "{name}");
    }
}

#[test]
fn a_refined_map_s_missing_parts_are_named_and_a_dead_shard_s_claims_are_taken_over() {
    let sc = map_scenario("claims", "", "", r#"{"levels": 2}"#);
    let dir = scratch("refine", "claims-run");
    ran(fre_command(&dir).args(["sweep", &sc.origin, "--out", "whole", "--quiet"])).ok();
    shard_of(&dir, &sc, "0/2", "parts").ok();
    let parts = dir.join("parts");
    let stem = |round: u32, shard: u32| format!("refine-r{round:04}-{shard:05}-of-00002");
    // A lost part: the merge names its round and the array to rerun.
    for ext in [".jsonl", ".manifest.json"] {
        std::fs::remove_file(parts.join(stem(1, 1) + ext)).unwrap();
    }
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"])).refused(&[
        "round 1",
        "1 of its 2 parts are missing",
        "--array=1",
    ]);
    assert!(!parts.join("merged").exists());
    // An edited part: refused by the merge, computed again by a shard.
    let edited = parts.join(stem(0, 1) + ".jsonl");
    let text = std::fs::read_to_string(&edited).unwrap();
    std::fs::write(&edited, text.replacen("\"e_th\":", "\"e_th\":1", 1)).unwrap();
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"])).refused(&[
        "round 0",
        &stem(0, 1),
        "run shard 1 again",
    ]);
    // The lost part is claimed by a process of this host that is gone, and round 2's part of
    // shard 0 (removed too) by a process of another host whose claim was last touched a minute
    // ago: a shard takes both over.
    for ext in [".jsonl", ".manifest.json"] {
        std::fs::remove_file(parts.join(stem(2, 0) + ext)).unwrap();
    }
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    gone.wait().unwrap();
    let here = fre::store::debris::owner_tag();
    let host = here.split('-').next().unwrap();
    std::fs::write(
        parts.join(format!(".{}.claim", stem(1, 1))),
        format!("{host}-{}", gone.id()),
    )
    .unwrap();
    let other = parts.join(format!(".{}.claim", stem(2, 0)));
    std::fs::write(&other, "0badc0de-1").unwrap();
    std::fs::File::options()
        .write(true)
        .open(&other)
        .unwrap()
        .set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(60))
        .unwrap();
    let again = shard_of(&dir, &sc, "1/2", "parts").ok();
    assert!(again.stdout.contains("computed 3 of"), "{}", again.stdout);
    assert!(
        again.stderr.contains("computing it again"),
        "{}",
        again.stderr
    );
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"])).ok();
    same_products(&dir.join("whole"), &parts.join("merged"));
    // A part whose manifest names other points than its round's (a replay that went another
    // way): refused by the merge, computed again by a shard.
    let manifest = parts.join(stem(1, 0) + ".manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&manifest).unwrap()).unwrap();
    m["round"]["points_hash"] = "0123456789abcdef".into();
    std::fs::write(&manifest, serde_json::to_vec_pretty(&m).unwrap()).unwrap();
    ran(fre_command(&dir).args(["merge", "parts", "--quiet", "--out", "m2"]))
        .refused(&["not the part of round 1", &stem(1, 0)]);
    let again = shard_of(&dir, &sc, "0/2", "parts").ok();
    assert!(again.stdout.contains("computed 1 of"), "{}", again.stdout);
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"])).ok();
    same_products(&dir.join("whole"), &parts.join("merged"));
    // Parts of two counts in one folder: the merge cannot tell which array to read.
    let copied = parts.join("refine-r0000-00000-of-00003.manifest.json");
    std::fs::copy(parts.join(stem(0, 0) + ".manifest.json"), &copied).unwrap();
    ran(fre_command(&dir).args(["merge", "parts", "--quiet", "--out", "m3"])).refused(&[
        "holds a refined map's parts of",
        "one folder holds one array's parts",
    ]);
    std::fs::remove_file(&copied).unwrap();
    // Another study's shard, another count, and a grid's shard are refused in this folder.
    ran(fre_command(&dir).args([
        "sweep", &sc.origin, "--out", "parts", "--quiet", "--shard", "0/2", "--set", "kp=0.9",
    ]))
    .refused(&["another study", "params.kp"]);
    shard_of(&dir, &sc, "0/3", "parts").refused(&["parts of 2 shards", "--shard 0/3"]);
    let grid = common::repo_path("scenarios/regime_map.json");
    ran(fre_command(&dir)
        .args(["sweep", grid.to_str().unwrap(), "--out", "parts", "--quiet"])
        .args(["--shard", "0/2", "--set", "t_end=1"]))
    .ok();
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"]))
        .refused(&["a refined map's parts", "a grid's shards"]);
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
    let gpu = Backend::Gpu(Box::new(
        fre::gpu::GpuBackend::new(&Default::default()).unwrap(),
    ));
    let study = run_refined(
        &sweep,
        &sc.regimes,
        on_backend(&sweep, &sc.regimes, &gpu, |_, _| {}),
    )
    .unwrap();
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

/// Issue 36's mutation run of `explore::refine` found the refined study's bookkeeping held by
/// no test: the maps' slice indices, the rounds each run is counted in, the boundary cells and
/// the cost figures of a map with a horizon. Each is checked here against its definition, on
/// two design maps (a third axis) with a per-instance horizon.
#[test]
fn a_refined_study_s_indices_rounds_boundaries_and_costs_hold_to_their_definitions() {
    // Two axes besides the map's, so that a map's index is a mixed-radix number of both.
    let kd_kp =
        r#", {"param": "kd", "values": [0.05, 0.6]}, {"param": "kp", "values": [0.5, 0.8, 1.2]}"#;
    let horizon = r#", "horizon": {"until": "settled", "min_s": 2, "max_s": 16}"#;
    let sc = map_scenario("bookkeeping", kd_kp, horizon, r#"{"levels": 2}"#);
    let (_, study) = refined(&sc, Precision::F64);
    let fine = &study.fine;
    let (x, y) = study.axes;
    // Every fine point of every map: its grid indices are (the map's slice, i, j), and the
    // map of that slice is the map.
    for map in 0..study.grid.maps {
        for (i, j) in [
            (0, 0),
            (1, 2),
            (study.grid.fine_nx() - 1, study.grid.fine_ny() - 1),
        ] {
            let p = fre::analysis::quadtree::FinePoint { map, i, j };
            let idx = fine.indices(study.fine_index(p));
            assert_eq!((idx[x], idx[y]), (i, j));
            assert_eq!(idx[2] * 3 + idx[3], map, "the kd and kp axes are the map");
            assert_eq!(study.map_at(&idx), map);
        }
        let (kd, kp) = ([0.05, 0.6][map / 3], [0.5, 0.8, 1.2][map % 3]);
        assert_eq!(study.map_values(map), vec![("kd", kd), ("kp", kp)]);
    }
    assert_eq!(study.grid.maps, 6);
    // The rounds: one per entry of per_round, each run counted in the round that ran it.
    assert_eq!(study.cost.rounds, study.per_round.len());
    for (round, &n) in study.per_round.iter().enumerate() {
        assert_eq!(
            study.runs.iter().filter(|r| r.round == round).count(),
            n,
            "round {round}"
        );
    }
    assert!(study.per_round.len() > 1, "refined past the coarse grid");
    // A boundary cell is a finest cell whose corners disagree on that boundary's predicate.
    let at = |map, i, j| {
        let k = study.fine_index(fre::analysis::quadtree::FinePoint { map, i, j });
        &study.runs[study.runs.binary_search_by_key(&k, |r| r.index).unwrap()].predicates
    };
    assert!(!study.boundary_cells.is_empty());
    for c in &study.boundary_cells {
        let kind = fre::explore::boundaries::BoundaryKind::ALL
            .into_iter()
            .find(|k| k.name() == c.boundary)
            .unwrap();
        let corners =
            [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(di, dj)| at(c.map, c.i + di, c.j + dj));
        assert!(
            corners
                .iter()
                .any(|p| kind.holds(p) != kind.holds(corners[0])),
            "{c:?}: its corners agree"
        );
    }
    // The costs: the full grid at the horizon's maximum, each run once at the maximum, and the
    // horizon's cost the study's.
    let steps_at_max = (16.0 / sc.params.dt).round() as u64;
    assert_eq!(
        study.full_grid_instance_steps,
        fine.len() as u64 * steps_at_max
    );
    let h = study.horizon.as_ref().expect("a horizon");
    assert_eq!(
        h.fixed_at_max_instance_steps,
        study.runs.len() as u64 * steps_at_max
    );
    assert_eq!(
        (h.cost.rounds, h.cost.runs, h.cost.instance_steps),
        (
            study.cost.rounds,
            study.cost.runs,
            study.cost.instance_steps
        )
    );
    // Each point continued from where it stopped through the doubling schedule from min_s
    // (2, 4, 8, 16 s: continuable), never rerun: one run each, and exactly its own horizon's
    // steps.
    let (mut runs, mut steps) = (0usize, 0u64);
    for r in &study.runs {
        let (t_end, _) = r.horizon.expect("every run has its horizon");
        runs += 1;
        steps += (t_end / sc.params.dt).round() as u64;
        assert_eq!(
            r.record.steps_run as u64,
            (t_end / sc.params.dt).round() as u64
        );
    }
    assert_eq!((study.cost.runs, study.cost.instance_steps), (runs, steps));
}
