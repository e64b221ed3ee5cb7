//! `fre eval POINTS` through the real binary: the points of a grid, in any order and from CSV
//! or Parquet, give the sweep's records of those points value for value (a per-instance
//! horizon included); shards merge to the unsharded run's records; an interrupted run resumes
//! to them; a bad points file is refused naming its column and row, writing nothing.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{fre_command, ran, repo_path};

fn scratch(name: &str) -> PathBuf {
    common::scratch("eval", name)
}

/// records.csv as its header and rows of cells.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// Sweeps `scenario` into `dir/sweep` and writes its grid points as `dir/points.csv`, in
/// reverse grid order; returns the sweep's records.
fn sweep_and_points(dir: &Path, scenario: &str) -> (Vec<String>, Vec<Vec<String>>) {
    ran(fre_command(dir)
        .args(["sweep", &repo_path(scenario).display().to_string()])
        .args(["--backend", "cpu", "--quiet", "--out", "sweep"]))
    .ok();
    let (header, rows) = csv(&dir.join("sweep/records.csv"));
    let mut points = format!("{},{}\n", header[1], header[2]);
    for r in rows.iter().rev() {
        points += &format!("{},{}\n", r[1], r[2]);
    }
    std::fs::write(dir.join("points.csv"), points).unwrap();
    (header, rows)
}

/// The eval's row `k` is the sweep's row `n − 1 − k`, cell for cell but the index.
fn assert_reversed(
    sweep: &(Vec<String>, Vec<Vec<String>>),
    eval: &(Vec<String>, Vec<Vec<String>>),
) {
    assert_eq!(sweep.0, eval.0, "the same columns, in the same order");
    let n = sweep.1.len();
    assert_eq!(eval.1.len(), n);
    for (k, row) in eval.1.iter().enumerate() {
        assert_eq!(row[0], k.to_string(), "the index is the points' row");
        assert_eq!(
            row[1..],
            sweep.1[n - 1 - k][1..],
            "point {k}: the sweep's record of the same point"
        );
    }
}

#[test]
fn a_grid_s_points_evaluate_to_the_sweep_s_records() {
    for scenario in [
        "tests/scenarios/shard_grid.json",
        "tests/scenarios/horizon_grid.json",
    ] {
        let dir = scratch(scenario.rsplit('/').next().unwrap());
        let sweep = sweep_and_points(&dir, scenario);
        let scenario_path = repo_path(scenario).display().to_string();
        let o = ran(fre_command(&dir)
            .args(["eval", "points.csv", "--scenario", &scenario_path])
            .args(["--backend", "cpu", "--quiet", "--format", "both"]))
        .ok();
        assert!(o.stdout.contains("eval points: 20 points"), "{}", o.stdout);
        let eval = csv(&dir.join("results/points.csv.eval/records.csv"));
        assert_reversed(&sweep, &eval);
        if scenario.contains("horizon") {
            assert_eq!(
                eval.0.last().unwrap(),
                "stop_reason",
                "each record's own horizon"
            );
        }
        let summary: serde_json::Value = serde_json::from_slice(
            &std::fs::read(dir.join("results/points.csv.eval/summary.json")).unwrap(),
        )
        .unwrap();
        common::assert_products_listed(&dir.join("results/points.csv.eval"));
        let steady = sweep
            .1
            .iter()
            .filter(|r| r.contains(&"steady".into()))
            .count();
        assert_eq!(summary["points"], 20);
        assert_eq!(summary["regimes"]["steady"], steady);
        assert_eq!(summary["files"][1], "records.parquet");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_parquet_points_file_runs_as_its_csv() {
    let dir = scratch("parquet");
    sweep_and_points(&dir, "tests/scenarios/shard_grid.json");
    let script = "import pyarrow.csv as c, pyarrow.parquet as p\n\
                  t = c.read_csv('points.csv')\n\
                  p.write_table(t, 'points.parquet')\n\
                  import pyarrow as pa\n\
                  p.write_table(t.set_column(1, 'tau0', pa.array(['x'] * t.num_rows)), 'text.parquet')\n";
    let py = std::process::Command::new("python3")
        .current_dir(&dir)
        .args(["-c", script])
        .output();
    if !py.is_ok_and(|o| o.status.success()) {
        common::skip_unless_ci("python3 with pyarrow is missing", ".ci/run installs it");
        return;
    }
    let scenario = repo_path("tests/scenarios/shard_grid.json")
        .display()
        .to_string();
    for file in ["points.csv", "points.parquet"] {
        ran(fre_command(&dir)
            .args(["eval", file, "--scenario", &scenario])
            .args(["--out", &file.replace('.', "-")])
            .args(["--backend", "cpu", "--quiet"]))
        .ok();
    }
    assert_eq!(
        std::fs::read(dir.join("points-csv/records.csv")).unwrap(),
        std::fs::read(dir.join("points-parquet/records.csv")).unwrap(),
        "the same points from Parquet give the same records"
    );
    ran(fre_command(&dir).args(["eval", "text.parquet", "--scenario", &scenario]))
        .refused(&["text.parquet: row 0, column `tau0`", "is not a number"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_shards_merge_to_the_unsharded_records() {
    let dir = scratch("shards");
    sweep_and_points(&dir, "tests/scenarios/shard_grid.json");
    let scenario = repo_path("tests/scenarios/shard_grid.json")
        .display()
        .to_string();
    let eval = |extra: &[&str]| {
        ran(fre_command(&dir)
            .args(["eval", "points.csv", "--scenario", &scenario])
            .args(["--backend", "cpu", "--quiet"])
            .args(extra))
    };
    eval(&["--out", "whole"]).ok();
    for i in 0..3 {
        eval(&["--out", "parts", "--shard", &format!("{i}/3")]).ok();
    }
    ran(fre_command(&dir).args(["merge", "parts", "--quiet"])).ok();
    let whole = std::fs::read(dir.join("whole/records.csv")).unwrap();
    assert_eq!(
        whole,
        std::fs::read(dir.join("parts/merged/records.csv")).unwrap(),
        "three shards merge to the unsharded records"
    );
    let summary = |p: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(dir.join(p)).unwrap()).unwrap()
    };
    let (a, b) = (
        summary("whole/summary.json"),
        summary("parts/merged/summary.json"),
    );
    for key in ["points", "regimes", "front", "columns"] {
        assert_eq!(a[key], b[key], "summary.json's {key}");
    }
    // A points file changed after its shards ran is not merged as theirs.
    let points = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    std::fs::write(dir.join("points.csv"), points.replacen("250,", "251,", 1)).unwrap();
    ran(fre_command(&dir).args(["merge", "parts", "--quiet", "--out", "again"]))
        .refused(&["the shards ran other points", "values_fnv1a"]);
    assert!(!dir.join("again").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_interrupted_eval_resumes_to_the_uninterrupted_records() {
    let dir = scratch("resume");
    let mut points = String::from("kp,kd\n");
    for k in 0..20 {
        points += &format!("{},{}\n", 0.2 + 0.08 * k as f64, 0.015 * k as f64);
    }
    std::fs::write(dir.join("points.csv"), points).unwrap();
    let command = |out: &str, extra: &[&str]| {
        let mut c = fre_command(&dir);
        c.args(["eval", "points.csv", "--backend", "cpu", "--quiet"])
            .args(["--set", "t_end=1500", "--out", out])
            .args(extra)
            .env("FRE_SWEEP_CHUNK", "2");
        c
    };
    let child = command("run", &[])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let journaled = || {
        std::fs::read_dir(dir.join("run.journal")).map_or(0, |d| {
            d.filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                name.to_string_lossy().starts_with("chunk-")
            })
            .count()
        })
    };
    while journaled() < 1 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no chunk journaled"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::process::Command::new("kill")
        .args(["-9", &child.id().to_string()])
        .status()
        .unwrap();
    let _ = child.wait_with_output();
    assert!(
        !dir.join("run/records.csv").exists(),
        "killed before the end"
    );
    let o = ran(&mut command("run", &["--resume"])).ok();
    assert!(o.stderr.contains("resuming from"), "{}", o.stderr);
    ran(&mut command("whole", &[])).ok();
    assert_eq!(
        std::fs::read(dir.join("run/records.csv")).unwrap(),
        std::fs::read(dir.join("whole/records.csv")).unwrap(),
        "the resumed records are the uninterrupted run's"
    );
    assert!(
        !dir.join("run.journal").exists(),
        "the journal is removed at the end"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_points_file_is_refused_naming_its_column_and_row() {
    let dir = scratch("bad");
    let cases: BTreeMap<&str, (&str, Vec<&str>)> = BTreeMap::from([
        (
            "unknown.csv",
            (
                "kp,kq\n1,2\n",
                vec!["column `kq`", "not a numeric parameter"],
            ),
        ),
        (
            "text.csv",
            (
                "kp,kd\n1,0.1\n1,abc\n",
                vec!["row 1 (line 3), column `kd`", "`abc` is not a number"],
            ),
        ),
        (
            "nan.csv",
            (
                "kp,kd\n1,0.1\n1,0.2\n1,NaN\n",
                vec!["row 2 (line 4), column `kd`", "NaN is not a finite number"],
            ),
        ),
        (
            "twice.csv",
            ("kp,kp\n1,2\n", vec!["column `kp`: given twice"]),
        ),
        (
            "index.csv",
            (",kp\n0,1\n", vec!["column 0 has no name", "index=False"]),
        ),
        ("short.csv", ("kp,kd\n1,0.1\n1\n", vec!["row 1 (line 3)"])),
        ("empty.csv", ("kp,kd\n", vec!["no row"])),
        (
            "range.csv",
            (
                "kp,dt\n1,0.001\n1,50\n",
                vec!["row 1 (line 3), column `dt`"],
            ),
        ),
        (
            "whole.csv",
            (
                "n_chambers\n6\n6.5\n",
                vec!["row 1 (line 3), column `n_chambers`", "whole number"],
            ),
        ),
    ]);
    for (name, (text, needles)) in &cases {
        std::fs::write(dir.join(name), text).unwrap();
        let o = ran(fre_command(&dir).args(["eval", name, "--backend", "cpu", "--quiet"]));
        o.refused(needles);
    }
    ran(fre_command(&dir).args(["eval", "missing.csv"])).refused(&["cannot read missing.csv"]);
    // More points than their bookkeeping may take of the memory fre may use.
    std::fs::write(
        dir.join("many.csv"),
        "kp\n".to_string() + &"0.8\n".repeat(20),
    )
    .unwrap();
    ran(fre_command(&dir)
        .args(["eval", "many.csv", "--quiet"])
        .env("FRE_MEMORY_LIMIT", "1K"))
    .refused(&[
        "many.csv: 20 points; a run keeps",
        "bytes per point",
        "FRE_MEMORY_LIMIT=1K",
    ]);
    assert!(
        !dir.join("results").exists(),
        "a refused file writes nothing"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
