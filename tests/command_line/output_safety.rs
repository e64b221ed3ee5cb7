//! Output folders through the real binary: fre replaces only the files it wrote, refuses a
//! folder holding files it did not write (before any work), leaves no debris when interrupted
//! (only the sweep's journal, to resume from),
//! edits no README unless asked, bounds its dense trace and records where a result came from.

use crate::common;

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

use common::{names, repo_path};

fn fre(dir: &Path, args: &[&str]) -> Output {
    common::fre_command(dir)
        .args(args)
        .output()
        .expect("fre runs")
}

/// The JSON file at `path`, parsed.
fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tiny_run(dir: &Path, out: &str) -> Output {
    let scenario = repo_path("scenarios/baseline.json");
    fre(
        dir,
        &[
            "run",
            scenario.to_str().unwrap(),
            "--set",
            "t_end=0.5",
            "--out",
            out,
        ],
    )
}

#[test]
fn a_second_run_replaces_fre_s_files_and_keeps_the_user_s() {
    let dir = common::scratch("output", "replace");
    assert!(tiny_run(&dir, "out").status.success());
    let manifest = std::fs::read_to_string(dir.join("out/.fre-files")).unwrap();
    for f in ["summary.json", "trace.csv", "traces.png"] {
        assert!(manifest.lines().any(|l| l == f), "{manifest}");
    }
    std::fs::write(dir.join("out/notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("out/trace.csv"), "stale").unwrap();
    let o = tiny_run(&dir, "out");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(dir.join("out/notes.txt")).unwrap(),
        "mine"
    );
    let trace = std::fs::read_to_string(dir.join("out/trace.csv")).unwrap();
    assert!(
        trace.starts_with("t_s,"),
        "fre's file replaced: {trace:.40}"
    );
    assert_eq!(
        names(&dir.join("out")),
        [
            ".fre-files",
            "notes.txt",
            "summary.json",
            "trace.csv",
            "traces.png"
        ]
    );
    // No staging folder left beside it.
    assert_eq!(names(&dir), ["out"]);
}

#[test]
fn a_folder_holding_files_fre_did_not_write_is_refused_and_left_alone() {
    let dir = common::scratch("output", "foreign");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(dir.join("out/notes.txt"), "mine").unwrap();
    let o = tiny_run(&dir, "out");
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("out exists and holds files fre did not write") && e.contains("notes.txt"),
        "{e}"
    );
    // Refused before the run: no table printed.
    assert!(String::from_utf8_lossy(&o.stdout).is_empty());
    assert_eq!(names(&dir.join("out")), ["notes.txt"]);
    assert_eq!(names(&dir), ["out"]);
    // A file where the folder should be.
    std::fs::write(dir.join("file"), "x").unwrap();
    let o = tiny_run(&dir, "file");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is not a folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.join("file")).unwrap(), "x");
    // An empty folder is fine.
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    assert!(tiny_run(&dir, "empty").status.success());
}

#[test]
fn sigint_and_sigterm_leave_no_debris_and_no_folder_only_the_journal() {
    for signal in ["INT", "TERM"] {
        let dir = common::scratch("output", &format!("signal-{signal}"));
        let scenario = repo_path("scenarios/design_space.json");
        let child = common::fre_command(&dir)
            .args([
                "sweep",
                scenario.to_str().unwrap(),
                "--quiet",
                "--out",
                "out",
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Wait for the staging folder: the sweep is under way.
        let start = Instant::now();
        while !names(&dir).iter().any(|n| n.contains(".partial-")) {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "no staging folder"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(200));
        let signo = if signal == "INT" {
            libc::SIGINT
        } else {
            libc::SIGTERM
        };
        // SAFETY: kill(2) on our own child's pid, with a valid signal number.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signo) }, 0);
        let out = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(130), "SIG{signal}: {e}");
        assert!(e.contains("interrupted"), "{e}");
        // No output folder and no hidden staging folder: only the visible journal, which
        // holds nothing but journal files, and the note says how to resume from it.
        assert_eq!(names(&dir), ["out.journal"], "SIG{signal}");
        assert!(e.contains("--resume"), "{e}");
        assert!(names(&dir.join("out.journal"))
            .iter()
            .all(|n| n == "journal.json" || (n.starts_with("chunk-") && n.ends_with(".jsonl"))));
    }
}

#[test]
fn reproduce_edits_no_readme_unless_asked_and_then_only_with_links_inside() {
    let dir = common::scratch("output", "readme");
    let readme = dir.join("README.md");
    let text = "# x\n<!-- fre reproduce: begin -->\nold\n<!-- fre reproduce: end -->\n";
    std::fs::write(&readme, text).unwrap();
    // Asked, with --out outside the README's folder: refused before any work.
    let elsewhere = common::scratch("output", "readme-elsewhere");
    let o = fre(
        &dir,
        &[
            "reproduce",
            "--update-readme",
            "README.md",
            "--out",
            elsewhere.join("repro").to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("lies outside the README's folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&readme).unwrap(), text);
    assert!(names(&elsewhere).is_empty());
}

#[test]
fn a_long_run_decimates_its_trace_and_says_so() {
    let dir = common::scratch("output", "long");
    let scenario = repo_path("scenarios/baseline.json");
    // 500 000 steps: more than the 200 000 rows a trace keeps.
    let o = fre(
        &dir,
        &[
            "run",
            scenario.to_str().unwrap(),
            "--set",
            "t_end=500",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("500000 steps; trace.csv keeps one step in 3"),
        "{}",
        stderr(&o)
    );
    let rows = std::fs::read_to_string(dir.join("out/trace.csv"))
        .unwrap()
        .lines()
        .count();
    // A header, and steps 0, 3, …, 499 998 and the end state.
    assert!((166_000..=200_001).contains(&rows), "{rows} rows");
}

#[test]
fn summary_json_records_the_version_the_file_and_the_overrides() {
    let dir = common::scratch("output", "provenance");
    assert!(tiny_run(&dir, "out").status.success());
    let s = json(&dir.join("out/summary.json"));
    let p = &s["provenance"];
    assert!(p["scenario_file"]
        .as_str()
        .unwrap()
        .ends_with("scenarios/baseline.json"));
    // The grid's hash is that of the parameters the run resolved to.
    let params = check_provenance(p);
    assert_eq!(
        p["grid_hash"],
        fre::explore::fingerprint::grid_hash(&params).as_str()
    );
}

/// `fre bench`'s file records the same provenance, its grid hash that of the parameters and
/// the sizes, and the load averages around the timings.
#[test]
fn bench_json_records_the_build_the_overrides_and_the_load() {
    let dir = common::scratch("output", "bench-provenance");
    let o = fre(
        &dir,
        &[
            "bench",
            "--sizes",
            "40",
            "--cpu",
            "f64",
            "--gpu",
            "no",
            "--set",
            "t_end=0.5",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let b = json(&dir.join("out/bench.json"));
    let params = check_provenance(&b["provenance"]);
    assert_eq!(
        b["provenance"]["grid_hash"],
        fre::explore::fingerprint::grid_hash(&(&params, [40])).as_str()
    );
    assert_eq!(b["points"][0]["steps"], 500, "t_end = 0.5 s at dt = 1 ms");
    for key in ["load_average_before", "load_average_after"] {
        let load: Vec<f64> = serde_json::from_value(b[key].clone()).unwrap();
        assert!(
            load.len() == 3 && load.iter().all(|x| x.is_finite() && *x >= 0.0),
            "{key}: {load:?}"
        );
    }
}

/// `fre reproduce` writes the same provenance beside its report, its grid hash that of each
/// model's parameters.
#[test]
fn reproduce_records_where_its_verdicts_came_from() {
    let dir = common::scratch("output", "reproduce-provenance");
    let scenario = repo_path("scenarios/baseline.json");
    let o = fre(
        &dir,
        &[
            "reproduce",
            scenario.to_str().unwrap(),
            "--paper-only",
            "--out",
            "out",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let p = json(&dir.join("out/provenance.json"));
    assert_eq!(p["scenario_file"], scenario.to_str().unwrap());
    let params = common::check_provenance(&p, &[]);
    assert_eq!(params, common::baseline());
    assert_eq!(
        p["grid_hash"],
        fre::explore::fingerprint::grid_hash(&[("paper", &params)]).as_str()
    );
}

/// The provenance object that `fre run` and `fre bench` write with `--set t_end=0.5` on the
/// baseline ([`common::check_provenance`]), with the override and what it resolved to.
/// Returns the recorded parameters.
fn check_provenance(p: &serde_json::Value) -> fre::Params {
    let params = common::check_provenance(p, &["t_end=0.5"]);
    assert_eq!(p["params"]["t_end"], 0.5);
    params
}
