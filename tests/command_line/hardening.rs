//! The surfaces of issue 36 under hostile use, each case reproduced as it was reported: a
//! folder belongs to its study (no command replaces another study's products); points read
//! once from any stream (a pipe, standard input), with their CSV lines counted as an editor
//! counts them, and Parquet of every codec pyarrow writes; every horizon a point may run to
//! validated; a refined map's claims always expire, whatever their dates and contents, and
//! its explorer page states the records that ran.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, SystemTime};

use common::{fre_command, ran, ran_within, repo_path};

fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch("hardening", name);
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    dir
}

/// Writes `dir/scenarios/NAME.json`: the scenario `name` extending the repository's `extends`,
/// with the sections `rest` (JSON members); its path.
fn write_scenario(dir: &Path, name: &str, extends: &str, rest: &str) -> String {
    let path = dir.join("scenarios").join(format!("{name}.json"));
    let text = format!(
        r#"{{"name": "{name}", "extends": {:?}, {rest}}}"#,
        repo_path(extends)
    );
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// A small sweep named `name` (two runs of 0.5 s), with `sweep_extra` in its sweep section.
fn small_sweep(dir: &Path, name: &str, sweep_extra: &str) -> String {
    let rest = format!(
        r#""base": {{"t_end": 0.5}},
           "sweep": {{"axes": [{{"param": "kp", "values": [0.5, 0.9]}}]{sweep_extra}}}"#
    );
    write_scenario(dir, name, "scenarios/baseline.json", &rest)
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_folder_belongs_to_its_study_and_fre_eval_never_lands_on_a_sweep_s() {
    let dir = scratch("owner");
    let desc = small_sweep(&dir, "desc", "");
    ran(fre_command(&dir).args(["sweep", &desc, "--quiet"])).ok();
    let sweep_files = listing(&dir.join("results/desc"));
    assert!(
        sweep_files.contains(&"pareto.png".to_string()),
        "{sweep_files:?}"
    );
    // A points file named as the sweep: its default folder is its own.
    std::fs::write(dir.join("desc.csv"), "kp\n0.5\n").unwrap();
    let o = ran(fre_command(&dir).args(["eval", "desc.csv", "--set", "t_end=0.5", "--quiet"])).ok();
    assert!(o.stdout.contains("results/desc.csv.eval"), "{}", o.stdout);
    assert_eq!(
        listing(&dir.join("results/desc")),
        sweep_files,
        "the sweep's products kept"
    );
    // Into the sweep's folder by --out: refused, naming both studies, nothing changed.
    let before = common::snapshot(&dir.join("results/desc"));
    ran(fre_command(&dir).args([
        "eval",
        "desc.csv",
        "--set",
        "t_end=0.5",
        "--out",
        "results/desc",
    ]))
    .refused(&[
        "results/desc",
        "another study",
        "fre sweep of the scenario `desc`",
        "fre eval of",
    ]);
    // `fre run` of the same scenario is another study as well.
    ran(fre_command(&dir).args(["run", &desc, "--out", "results/desc"]))
        .refused(&["another study", "fre run of the scenario `desc`"]);
    assert_eq!(common::snapshot(&dir.join("results/desc")), before);
    // Two points files of one name in two folders, and one name in two formats.
    for d in ["a", "b"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
        std::fs::write(dir.join(d).join("sample.csv"), "kp\n0.6\n").unwrap();
    }
    ran(fre_command(&dir).args(["eval", "a/sample.csv", "--set", "t_end=0.5", "--quiet"])).ok();
    let a = common::snapshot(&dir.join("results/sample.csv.eval"));
    ran(fre_command(&dir).args(["eval", "b/sample.csv", "--set", "t_end=0.5", "--quiet"]))
        .refused(&["results/sample.csv.eval", "a/sample.csv", "b/sample.csv"]);
    assert_eq!(common::snapshot(&dir.join("results/sample.csv.eval")), a);
    // The same study again replaces its own products (a rerun after an edit).
    std::fs::write(dir.join("a/sample.csv"), "kp\n0.7\n").unwrap();
    ran(fre_command(&dir).args(["eval", "a/sample.csv", "--set", "t_end=0.5", "--quiet"])).ok();
    assert_ne!(common::snapshot(&dir.join("results/sample.csv.eval")), a);
    ran(fre_command(&dir).args(["sweep", &desc, "--quiet"])).ok();
    // A points file named `..csv` writes beside the others, not into results/.. .
    std::fs::write(dir.join("..csv"), "kp\n0.6\n").unwrap();
    ran(fre_command(&dir).args(["eval", "..csv", "--set", "t_end=0.5", "--quiet"])).ok();
    assert!(dir.join("results/..csv.eval/records.csv").is_file());
    assert!(!dir.join("records.csv").exists());
}

#[test]
fn points_are_read_once_from_a_pipe_standard_input_and_a_fifo() {
    let dir = scratch("pipes");
    let points = "kp\n0.5\n0.6\n";
    // Standard input, as /dev/stdin.
    let mut child = fre_command(&dir)
        .args([
            "eval",
            "/dev/stdin",
            "--set",
            "t_end=0.5",
            "--quiet",
            "--out",
            "stdin",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(points.as_bytes())
            .unwrap();
    }
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let records = std::fs::read_to_string(dir.join("stdin/records.csv")).unwrap();
    assert_eq!(
        records.lines().count(),
        3,
        "both points, the header read: {records}"
    );
    // A FIFO, written once by another process.
    let fifo = dir.join("points.fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let writer = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::write(fifo, points).unwrap())
        };
        ran_within(
            fre_command(&dir)
                .args(["eval", "points.fifo", "--set", "t_end=0.5"])
                .args(["--quiet", "--out", "fifo"]),
            120,
        )
        .ok();
        writer.join().unwrap();
        let fifo_records = std::fs::read_to_string(dir.join("fifo/records.csv")).unwrap();
        assert_eq!(fifo_records, records);
    }
}

#[test]
fn a_bad_cell_s_line_counts_blank_lines_and_quoted_newlines() {
    let dir = scratch("lines");
    for (text, line, row) in [
        ("kp,kd\n\n0.8,0.2\n\n1.0,abc\n", 5, 1),
        ("kp,kd\r\n0.8,0.2\r\n\r\n1.0,abc\r\n", 4, 1),
        ("kp,kd\n0.8,\"0.2\"\n\"1.0\n\",abc\n", 3, 1),
        ("kp,kd\n0.8,-1\n", 2, 0),
    ] {
        std::fs::write(dir.join("p.csv"), text).unwrap();
        ran(fre_command(&dir).args(["eval", "p.csv", "--quiet"]))
            .refused(&[&format!("row {row} (line {line}), column `kd`")]);
    }
}

#[test]
fn every_horizon_a_point_may_run_to_is_validated_with_its_own_step() {
    let dir = scratch("horizons");
    // Below the report's 8 steps at min_s, as `fre run --set t_end=0.004` refuses it.
    let short = small_sweep(
        &dir,
        "short",
        r#", "horizon": {"until": "settled", "min_s": 0.001, "max_s": 0.004}"#,
    );
    ran(fre_command(&dir).args(["sweep", &short, "--quiet"]))
        .refused(&["horizon.min_s", "at least 8"]);
    assert!(!dir.join("results/short").exists());
    // A point's own dt against the horizon.
    let fixed = small_sweep(
        &dir,
        "fixed",
        r#", "horizon": {"until": "horizon", "max_s": 0.02}"#,
    );
    std::fs::write(dir.join("dt.csv"), "dt,kp\n0.005,0.6\n").unwrap();
    ran(fre_command(&dir).args(["eval", "dt.csv", "--scenario", &fixed, "--quiet"])).refused(&[
        "row 0",
        "horizon.max_s",
        "dt = 0.005",
    ]);
    // At the top: bounded as t_end is, and written as a number, not 309 digits.
    let huge = small_sweep(
        &dir,
        "huge",
        r#", "horizon": {"until": "horizon", "max_s": 1e308}"#,
    );
    let o = ran(fre_command(&dir).args(["sweep", &huge, "--quiet"]))
        .refused(&["horizon.max_s", "1e308"]);
    assert!(!o.stderr.contains("00000000000"), "{}", o.stderr);
    ran(fre_command(&dir).args(["run", "--until", "settled", "--max-s", "NaN"])).refused(&[
        "--max-s",
        "NaN",
        "not a finite number",
    ]);
}

/// A 6 × 6 t_source × tau0 map refined two levels, short runs: a few seconds a shard.
fn refined_map(dir: &Path, name: &str) -> String {
    let rest = r#""base": {"t_end": 4.0},
        "sweep": {"axes": [
          {"param": "t_source", "values": [200, 300, 400, 500, 600, 700]},
          {"param": "tau0", "values": [0.5, 4, 8, 12, 16, 20]}],
        "refine": {"levels": 2}}"#;
    write_scenario(dir, name, "scenarios/regime_map.json", rest)
}

#[test]
fn a_refined_shard_takes_over_any_claim_that_cannot_be_live_and_says_what_it_waits_on() {
    let dir = scratch("claims");
    let map = refined_map(&dir, "rmap");
    let here = fre::store::debris::owner_tag();
    let host = here.split('-').next().unwrap().to_string();
    // The reported hang: round 0's other part claimed a day in the future (clock skew, or a
    // touch -d); then the same with the tag of a live process of this host that is not fre
    // (pid 1), and random contents at random dates far from now, past or future.
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut cases: Vec<(String, i64)> = vec![
        ("x\n".into(), 86_400),
        (format!("{host}-1"), 86_400),
        (format!("{host}-1"), -3_600),
    ];
    for _ in 0..3 {
        let len = (next() % 24) as usize;
        let tag: String = (0..len)
            .map(|_| char::from(b' ' + (next() % 95) as u8))
            .collect();
        let secs = 60 + (next() % 10_000_000) as i64;
        cases.push((tag, if next() % 2 == 0 { secs } else { -secs }));
    }
    for (k, (tag, offset)) in cases.iter().enumerate() {
        let out = dir.join(format!("sh{k}"));
        std::fs::create_dir_all(&out).unwrap();
        let claim = out.join(".refine-r0000-00001-of-00002.claim");
        std::fs::write(&claim, tag).unwrap();
        let at = if *offset >= 0 {
            SystemTime::now() + Duration::from_secs(*offset as u64)
        } else {
            SystemTime::now() - Duration::from_secs(offset.unsigned_abs())
        };
        std::fs::File::options()
            .write(true)
            .open(&claim)
            .unwrap()
            .set_modified(at)
            .unwrap();
        // Alone, the shard computes every part: bounded by its own work, not by the claim.
        ran_within(
            fre_command(&dir)
                .args(["sweep", &map, "--shard", "0/2", "--out"])
                .arg(&out)
                .arg("--quiet"),
            240,
        )
        .ok();
        ran(fre_command(&dir).args(["merge"]).arg(&out).arg("--quiet")).ok();
        assert!(
            out.join("merged/records.csv").is_file(),
            "case {k} ({tag:?}, {offset} s)"
        );
    }
    // A claim a live shard keeps fresh is waited on, and the wait is said, naming the part,
    // the claim and its holder.
    let out = dir.join("live");
    std::fs::create_dir_all(&out).unwrap();
    let claim = out.join(".refine-r0000-00001-of-00002.claim");
    std::fs::write(&claim, format!("{host}-1")).unwrap();
    let mut child = fre_command(&dir)
        .args(["sweep", &map, "--shard", "0/2", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        use std::io::BufRead;
        let mut seen = String::new();
        for line in std::io::BufReader::new(stderr).lines() {
            let line = line.unwrap();
            seen += &line;
            seen.push('\n');
            if line.contains("waiting for part 1 of 2") {
                break;
            }
        }
        seen
    });
    // Kept fresh for the next 12 s, as its holder's heartbeat would.
    for _ in 0..6 {
        std::thread::sleep(Duration::from_secs(2));
        let _ = std::fs::File::options()
            .write(true)
            .open(&claim)
            .and_then(|f| f.set_modified(SystemTime::now()));
        if reader.is_finished() {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    let said = reader.join().unwrap();
    assert!(said.contains("waiting for part 1 of 2"), "{said}");
    assert!(
        said.contains(".refine-r0000-00001-of-00002.claim"),
        "{said}"
    );
    assert!(said.contains(&format!("held by {host}-1")), "{said}");
}

/// The JSON a page embeds (`<script type="application/json" id="fre-data">`).
fn page_data(page: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(page).unwrap();
    let open = "<script type=\"application/json\" id=\"fre-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn a_refined_map_s_page_states_and_samples_the_records_that_ran() {
    let dir = scratch("refined-page");
    let map = refined_map(&dir, "rpage");
    ran(fre_command(&dir).args(["sweep", &map, "--quiet", "--out", "out"])).ok();
    let records = std::fs::read_to_string(dir.join("out/records.csv")).unwrap();
    let ran_count = records.lines().count() - 1;
    let data = page_data(&dir.join("out/explorer.html"));
    // The finest grid is 21 × 21 = 441 points; fewer ran.
    assert!(ran_count < 441, "{ran_count}");
    assert_eq!(data["total"], serde_json::json!(ran_count));
    assert_eq!(data["seen"], serde_json::json!(ran_count));
    let drawn = data["rows"].as_array().unwrap().len();
    assert_eq!(drawn, ran_count, "every record drawn below the limit");
    assert_eq!(data["grid"]["every"], serde_json::json!(1));
    // The cost figures against their definitions: the runs and instance-steps are the
    // records' own (each record's steps_run), the full grid's every point of the finest grid
    // run once to t_end (4 s at dt = 1 ms), its runs that grid's size.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/summary.json")).unwrap()).unwrap();
    let refine = &summary["refine"];
    let header: Vec<&str> = records.lines().next().unwrap().split(',').collect();
    let steps = header.iter().position(|h| *h == "steps_run").unwrap();
    let steps_run: u64 = records
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(steps).unwrap().parse::<u64>().unwrap())
        .sum();
    assert_eq!(refine["runs"], serde_json::json!(ran_count));
    assert_eq!(refine["instance_steps"], serde_json::json!(steps_run));
    assert_eq!(refine["full_grid_runs"], serde_json::json!(21 * 21));
    assert_eq!(
        refine["full_grid_instance_steps"],
        serde_json::json!(21 * 21 * 4000)
    );
    let per_round: u64 = refine["runs_per_round"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_u64().unwrap())
        .sum();
    assert_eq!(
        per_round, ran_count as u64,
        "the rounds' runs add up to the runs"
    );
}

#[test]
fn parquet_of_every_codec_pyarrow_writes_and_float16_columns_are_read() {
    let dir = scratch("codecs");
    let script = r#"
import sys, numpy as np, pyarrow as pa, pyarrow.parquet as pq
for codec in ["snappy", "zstd", "gzip", "lz4", "brotli", "none"]:
    t = pa.table({"kp": pa.array([0.5, 0.75], pa.float64()), "kd": pa.array(np.array([0.125, 0.25], np.float16))})
    pq.write_table(t, f"{sys.argv[1]}/{codec}.parquet", compression=codec)
"#;
    let wrote = std::process::Command::new("python3")
        .args(["-c", script])
        .arg(&dir)
        .output();
    match wrote {
        Ok(o) if o.status.success() => {}
        _ => {
            common::skip_unless_ci("pyarrow is missing", ".ci/run installs pyarrow");
            return;
        }
    }
    let mut first: Option<String> = None;
    for codec in ["snappy", "zstd", "gzip", "lz4", "brotli", "none"] {
        let out = format!("out-{codec}");
        ran(fre_command(&dir)
            .args(["eval", &format!("{codec}.parquet"), "--set", "t_end=0.5"])
            .args(["--quiet", "--out", &out]))
        .ok();
        let records = std::fs::read_to_string(dir.join(&out).join("records.csv")).unwrap();
        let header: Vec<&str> = records.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = records.lines().nth(2).unwrap().split(',').collect();
        let kd = header.iter().position(|h| *h == "kd").unwrap();
        assert_eq!(row[kd], "0.25", "float16 0.25 read exactly ({codec})");
        let body: Vec<&str> = records.lines().collect();
        let body = body.join("\n");
        match &first {
            None => first = Some(body),
            Some(f) => assert_eq!(f, &body, "{codec}: the same records"),
        }
    }
}

/// A small design × condition grid with `decision` as its decision section.
fn with_decision(dir: &Path, name: &str, decision: &str) -> String {
    let rest = format!(
        r#""base": {{"t_end": 1.0}},
           "sweep": {{"axes": [
             {{"param": "kp", "values": [0.4, 0.8]}},
             {{"param": "kd", "values": [0.0, 0.2]}},
             {{"param": "tau0", "values": [1.0, 2.0]}}],
           "conditions": ["tau0"], "decision": {decision}}}"#
    );
    write_scenario(dir, name, "scenarios/baseline.json", &rest)
}

#[test]
fn the_smaller_items_say_what_a_user_would_expect() {
    let dir = scratch("smaller");
    // A decision section that is not an object: named as what it should be, not as a type.
    let d = with_decision(&dir, "list", "[1]");
    let o =
        ran(fre_command(&dir).args(["sweep", &d, "--quiet"])).refused(&["decision", "an object"]);
    assert!(!o.stderr.contains("File"), "{}", o.stderr);
    // A structure with an empty list, or with no axis, and `by` without structures: refused.
    let d = with_decision(&dir, "empty", r#"{"structures": {"a": {"kp": []}}}"#);
    ran(fre_command(&dir).args(["sweep", &d, "--quiet"])).refused(&[
        "decision.structures.a",
        "kp",
        "at least one value",
    ]);
    let d = with_decision(&dir, "noaxis", r#"{"structures": {"a": {}}}"#);
    ran(fre_command(&dir).args(["sweep", &d, "--quiet"]))
        .refused(&["decision.structures.a", "at least one design axis"]);
    // A structure is a set of designs: a condition axis, an unknown parameter or a value the
    // parameter table refuses is named.
    for (name, spec, words) in [
        (
            "condition",
            r#"{"tau0": [1.0]}"#,
            &["decision.structures.a", "tau0", "condition axis"][..],
        ),
        (
            "unknown",
            r#"{"nope": [1.0]}"#,
            &["decision.structures.a", "nope", "not a numeric parameter"],
        ),
        (
            "bound",
            r#"{"ki": [-1.0]}"#,
            &["decision.structures.a", "ki", "-1"],
        ),
        (
            "twice",
            r#"{"ki": [0.5, 0.5]}"#,
            &["decision.structures.a", "ki", "more than once"],
        ),
    ] {
        let d = with_decision(&dir, name, &format!(r#"{{"structures": {{"a": {spec}}}}}"#));
        ran(fre_command(&dir).args(["sweep", &d, "--quiet"])).refused(words);
    }
    let d = with_decision(&dir, "by", r#"{"by": "kp"}"#);
    ran(fre_command(&dir).args(["sweep", &d, "--quiet"]))
        .refused(&["decision.by", "no `structures`"]);
    // A count out of range is out of range, not "not a whole number".
    std::fs::write(dir.join("n.csv"), "n_chambers\n1e10\n").unwrap();
    let o = ran(fre_command(&dir).args(["eval", "n.csv", "--quiet"]))
        .refused(&["n_chambers", "out of range"]);
    assert!(!o.stderr.contains("whole number"), "{}", o.stderr);
    // A folder of shards is for its shards and `fre merge`.
    std::fs::write(dir.join("p.csv"), "kp\n0.5\n0.6\n").unwrap();
    ran(fre_command(&dir).args([
        "eval",
        "p.csv",
        "--set",
        "t_end=0.5",
        "--quiet",
        "--shard",
        "0/2",
        "--out",
        "sh",
    ]))
    .ok();
    ran(fre_command(&dir).args([
        "eval",
        "p.csv",
        "--set",
        "t_end=0.5",
        "--quiet",
        "--out",
        "sh",
    ]))
    .refused(&["holds shard parts", "fre merge sh"]);
}

#[test]
fn a_single_valued_design_axis_is_held_by_the_refinement() {
    let dir = scratch("held-axis");
    // decision_small's grid with a design axis of one value, the EM cap: the refinement moves
    // kp and kd only (a step of one unit would have probed 10.52 and 12.52 N m).
    let path = dir.join("scenarios/held.json");
    let mut sc: serde_json::Value = serde_json::from_slice(
        &std::fs::read(repo_path("tests/scenarios/decision_small.json")).unwrap(),
    )
    .unwrap();
    sc["name"] = "held".into();
    sc["extends"] = repo_path("scenarios/baseline.json")
        .display()
        .to_string()
        .into();
    sc["sweep"]["axes"].as_array_mut().unwrap().insert(
        2,
        serde_json::json!({"param": "tau_em_max", "values": [11.52]}),
    );
    sc["sweep"]["decision"]["refine"] = serde_json::json!({"rounds": 2});
    sc["sweep"]["decision"]["margins"] = false.into();
    std::fs::write(&path, sc.to_string()).unwrap();
    ran(fre_command(&dir).args(["sweep", path.to_str().unwrap(), "--quiet", "--out", "out"])).ok();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/summary.json")).unwrap()).unwrap();
    let refinement = &summary["decision"]["refinement"];
    assert!(refinement.is_object(), "{summary:#}");
    assert_eq!(
        refinement["to"]["tau_em_max"],
        serde_json::json!(11.52),
        "{refinement:#}"
    );
    // Two rounds of kp ± and kd ± probes, none of the cap.
    assert_eq!(
        refinement["candidates"],
        serde_json::json!(8),
        "{refinement:#}"
    );
}

/// Every numeric leaf of `v` (a scenario's JSON), by its path, with a number array's last
/// element standing for the array.
fn numeric_leaves(v: &serde_json::Value, at: Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        serde_json::Value::Number(_) => out.push(at),
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let mut p = at.clone();
                p.push(k.clone());
                numeric_leaves(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let mut p = at.clone();
                p.push(i.to_string());
                numeric_leaves(x, p, out);
            }
        }
        _ => {}
    }
}

fn leaf<'a>(v: &'a mut serde_json::Value, path: &[String]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |v, k| match v {
        serde_json::Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
        other => &mut other[k.as_str()],
    })
}

#[test]
fn a_change_to_any_number_of_a_scenario_that_changes_its_records_changes_its_study() {
    // Every number of a scenario that has every section a record depends on (base, regimes,
    // axes, a per-instance horizon), each changed in turn: where the change changes
    // records.csv, the study is another, and a shard of it is refused beside the first's.
    let dir = scratch("identity");
    let scenario = serde_json::json!({
        "name": "ident",
        "extends": repo_path("scenarios/baseline.json"),
        "base": {"t_end": 0.5, "kp": 0.7, "t_source": 500.0},
        "regimes": {"speed_band": 0.1, "stall_speed_fraction": 0.05},
        "sweep": {
            "axes": [
                {"param": "kd", "values": [0.0, 0.2]},
                {"param": "tau0", "values": [1.0, 2.0]}
            ],
            "boundary_tolerance": {"tau0": 0.1},
            "horizon": {"until": "settled", "min_s": 0.25, "max_s": 1.0}
        }
    });
    let write = |name: &str, v: &serde_json::Value| {
        let path = dir.join("scenarios").join(format!("{name}.json"));
        std::fs::write(&path, v.to_string()).unwrap();
        path.display().to_string()
    };
    let first = write("first", &scenario);
    ran(fre_command(&dir).args(["sweep", &first, "--quiet", "--out", "first"])).ok();
    let records = std::fs::read(dir.join("first/records.csv")).unwrap();
    let mut leaves = Vec::new();
    numeric_leaves(&scenario, Vec::new(), &mut leaves);
    let mut changed_records = 0;
    for (k, path) in leaves.iter().enumerate() {
        let mut other = scenario.clone();
        let x = leaf(&mut other, path);
        *x = (x.as_f64().unwrap() * 1.25 + 0.01).into();
        let name = format!("v{k}");
        let file = write(&name, &other);
        let whole = ran(fre_command(&dir).args(["sweep", &file, "--quiet", "--out", &name]));
        if whole.code != Some(0) {
            continue; // a value the scenario refuses: no records to compare
        }
        if std::fs::read(dir.join(&name).join("records.csv")).unwrap() == records {
            continue;
        }
        changed_records += 1;
        let shards = dir.join(format!("{name}-shards"));
        ran(fre_command(&dir)
            .args(["sweep", &first, "--quiet", "--shard", "0/2", "--out"])
            .arg(&shards))
        .ok();
        let shard = ran(fre_command(&dir)
            .args(["sweep", &file, "--quiet", "--shard", "1/2", "--out"])
            .arg(&shards));
        // Refused by the shard, or else by the merge of the two.
        let o = if shard.code == Some(0) {
            ran(fre_command(&dir).args(["merge", "--quiet"]).arg(&shards))
        } else {
            shard
        };
        assert_eq!(
            o.code,
            Some(1),
            "{}: changed its records, yet its shard merged with the first's: {}",
            path.join("."),
            o.stderr
        );
        assert!(
            !shards.join("merged").exists(),
            "{}: a merge was written",
            path.join(".")
        );
    }
    assert!(
        changed_records >= 6,
        "the changes reached the records: {changed_records}"
    );
}

#[test]
fn a_map_over_values_out_of_order_is_not_drawn_and_says_why() {
    let dir = scratch("unsorted");
    let path = write_scenario(
        &dir,
        "unsorted",
        "scenarios/baseline.json",
        r#""base": {"t_end": 0.5}, "sweep": {"axes": [
             {"param": "t_source", "values": [500, 300, 400]},
             {"param": "tau0", "values": [1.0, 2.0]}]}"#,
    );
    let o = ran(fre_command(&dir).args(["sweep", &path, "--out", "out"])).ok();
    let said = format!("{}{}", o.stdout, o.stderr);
    assert!(
        said.contains("the t_source axis's values are not in increasing order (500, 300, 400)"),
        "{said}"
    );
    assert!(!dir.join("out/regimes.png").exists());
    assert!(
        dir.join("out/records.csv").is_file(),
        "the records are written all the same"
    );
}

/// `fre run | head -1`: a reader that closes the pipe early ends fre quietly (SIGPIPE's
/// default, as every Unix tool), never with a panic in println!. The reader here closes the
/// pipe before fre prints anything, so that every print meets a closed pipe.
#[test]
fn a_closed_pipe_on_standard_output_ends_fre_without_a_panic() {
    let dir = scratch("closed_pipe");
    let mut child = fre_command(&dir)
        .args(["run", "--backend", "cpu", "--set", "t_end=0.5"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert!(
            out.status.success() || out.status.signal() == Some(libc::SIGPIPE),
            "{:?}: {stderr}",
            out.status
        );
    }
}

/// `t_s` through the command line: a sample period that is not a whole multiple of dt is
/// refused naming `t_s`, with exit status 1; a multiple runs.
#[test]
fn a_sample_period_off_the_step_grid_is_refused_on_the_command_line() {
    let dir = scratch("t_s");
    let r = ran(fre_command(&dir).args(["run", "--backend", "cpu", "--set", "t_s=0.0015"]));
    r.refused(&["`t_s` = 0.0015", "whole multiple of dt"]);
    ran(fre_command(&dir).args([
        "run",
        "--backend",
        "cpu",
        "--set",
        "t_s=0.004",
        "--set",
        "t_end=1",
    ]))
    .ok();
}
