//! Nothing the user has is lost or silently mixed: output folders, journals and shard sets
//! under hostile conditions, through the real binary. Each test reproduces one defect as it
//! was found (issue 23, on 774e086) and holds the behaviour that replaced it; the last ones
//! kill fre at random points of a shard, a merge and a resumed sweep, and rerun it.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{fre_command, names, products, ran, repo_path, scratch, snapshot, Ran};

/// A folder with the shipped `scenarios/` copied in, as the issue's reproductions ran.
fn work(name: &str) -> PathBuf {
    let dir = scratch("user-data", name);
    let to = dir.join("scenarios");
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(repo_path("scenarios")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
    dir
}

fn fre(dir: &Path, args: &[&str]) -> Ran {
    ran(fre_command(dir).args(args).arg("--quiet"))
}

fn fre_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Ran {
    ran(fre_command(dir)
        .args(args)
        .arg("--quiet")
        .envs(env.iter().copied()))
}

/// `fre run` takes no --quiet.
fn fre_run(dir: &Path, args: &[&str]) -> Ran {
    ran(fre_command(dir).arg("run").args(args))
}

/// Shard `i` (`I/N`) of `grid` into `out`.
fn shard(dir: &Path, grid: &str, i: &str, out: &str) -> Ran {
    fre(dir, &["sweep", grid, "--shard", i, "--out", out])
}

/// The JSON file at `path`.
fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

/// A staging folder name of a process of this machine that no longer runs (process ids above
/// the kernel's largest, 2^22, never run).
fn dead_staging(name: &str) -> String {
    let tag = fre::store::debris::owner_tag();
    let host = tag.split_once('-').unwrap().0;
    format!(".{name}.partial-{host}-4194305")
}

// ---- 1. A symlinked --out ----------------------------------------------------------------

#[test]
fn a_symlinked_out_is_followed_and_judged_as_its_target_never_emptied() {
    let dir = work("symlink");
    fre(&dir, &["sweep", "scenarios/gains.json", "--out", "real"]).ok();
    let before = std::fs::read(dir.join("real/records.csv")).unwrap();
    assert_eq!(
        names(&dir.join("real")).len(),
        9,
        "8 products (explorer.html among them) and .fre-files"
    );
    std::os::unix::fs::symlink("real", dir.join("link")).unwrap();
    fre(&dir, &["sweep", "scenarios/gains.json", "--out", "link"]).ok();
    // The link is still a link to the same folder, which holds the new (identical) results.
    assert!(std::fs::symlink_metadata(dir.join("link"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(names(&dir.join("real")).len(), 9);
    assert_eq!(std::fs::read(dir.join("real/records.csv")).unwrap(), before);
    assert_eq!(
        names(&dir),
        ["link", "real", "scenarios"],
        "no journal, no debris"
    );
    // fre run through a link to an empty folder.
    std::fs::create_dir(dir.join("empty")).unwrap();
    std::os::unix::fs::symlink("empty", dir.join("link2")).unwrap();
    fre_run(&dir, &["--set", "t_end=0.5", "--out", "link2"]).ok();
    assert!(dir.join("empty/summary.json").is_file());
    // A user's file in the linked folder stays, as in any folder fre wrote.
    write(&dir.join("real/notes.txt"), "mine");
    fre(&dir, &["sweep", "scenarios/gains.json", "--out", "link"]).ok();
    assert_eq!(
        std::fs::read_to_string(dir.join("real/notes.txt")).unwrap(),
        "mine"
    );
    // A link to a file, or to nothing: refused, the link and the file as they were.
    write(&dir.join("file"), "x");
    std::os::unix::fs::symlink("file", dir.join("to-file")).unwrap();
    std::os::unix::fs::symlink("nowhere", dir.join("dangling")).unwrap();
    let before = snapshot(&dir);
    for out in ["to-file", "dangling"] {
        let r = fre(&dir, &["sweep", "scenarios/gains.json", "--out", out]).refused(&[out]);
        assert!(r.stdout.is_empty(), "refused before any work");
        fre_run(&dir, &["--set", "t_end=0.5", "--out", out]).refused(&[out]);
    }
    assert_eq!(snapshot(&dir), before);
}

// ---- 2. .fre-files naming files outside the folder ----------------------------------------

#[test]
fn a_manifest_naming_anything_but_its_own_plain_files_makes_the_folder_foreign() {
    let dir = work("manifest");
    write(&dir.join("victim.txt"), "precious");
    std::fs::create_dir(dir.join("o")).unwrap();
    write(&dir.join("o/notes.txt"), "x");
    let victim = dir.join("victim.txt").display().to_string();
    std::fs::create_dir(dir.join("o/sub")).unwrap();
    std::os::unix::fs::symlink("../victim.txt", dir.join("o/alias")).unwrap();
    for entry in [
        "../victim.txt",
        victim.as_str(),
        "sub",
        "sub/../../victim.txt",
        "alias",
        ".",
    ] {
        write(&dir.join("o/.fre-files"), &format!("{entry}\n"));
        let before = snapshot(&dir);
        let r = fre(&dir, &["sweep", "scenarios/gains.json", "--out", "o"])
            .refused(&["o is not a folder fre may write"]);
        assert!(r.stdout.is_empty(), "{entry}: refused before any work");
        assert_eq!(snapshot(&dir), before, "{entry}: nothing changed");
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("victim.txt")).unwrap(),
        "precious"
    );
}

// ---- 3. A merge of shards in two precisions ------------------------------------------------

#[test]
fn a_merge_of_shards_of_two_precisions_is_refused_naming_the_precision() {
    let dir = work("merge-precision");
    let shard = |i: &str, extra: &[&str]| {
        let mut args = vec!["sweep", "scenarios/regime_map.json", "--backend", "cpu"];
        args.extend_from_slice(&["--shard", i, "--out", "sh"]);
        args.extend_from_slice(extra);
        fre(&dir, &args).ok();
    };
    // The odd shard first, in the middle and last: each is named whichever comes first.
    for odd in ["0/3", "1/3", "2/3"] {
        let _ = std::fs::remove_dir_all(dir.join("sh"));
        for i in ["0/3", "1/3", "2/3"] {
            shard(
                i,
                if i == odd {
                    &["--precision", "f32"]
                } else {
                    &[]
                },
            );
        }
        let before = snapshot(&dir.join("sh"));
        let r = fre(&dir, &["merge", "sh", "--backend", "cpu"]).refused(&["another study"]);
        assert!(
            r.stderr.contains("precision: \"f64\" vs \"f32\"")
                || r.stderr.contains("precision: \"f32\" vs \"f64\""),
            "{odd}: {}",
            r.stderr
        );
        assert_eq!(snapshot(&dir.join("sh")), before, "nothing written");
    }
}

// ---- 4. and 5. Resuming: precision, edited and copied chunks, two sweeps in one --out -----

/// The sweep the resume tests interrupt: 20 long instances in chunks of two.
fn long_sweep(dir: &Path, out: &str, extra: &[&str]) -> Command {
    let mut c = fre_command(dir);
    c.args([
        "sweep",
        "tests/scenarios/shard_grid.json",
        "--backend",
        "cpu",
    ])
    .args(["--quiet", "--set", "t_end=1500", "--out", out])
    .args(extra)
    .env("FRE_SWEEP_CHUNK", "2")
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    c
}

fn chunk_files(journal: &Path) -> usize {
    std::fs::read_dir(journal).map_or(0, |d| {
        d.flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with("chunk-") && n.ends_with(".jsonl")
            })
            .count()
    })
}

/// Waits until `journal` holds `chunks` chunk files (at most a minute).
fn wait_for_chunks(journal: &Path, chunks: usize) {
    let t0 = Instant::now();
    while chunk_files(journal) < chunks {
        assert!(t0.elapsed() < Duration::from_secs(60), "no chunk journaled");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn kill(child: &mut Child, signal: i32) {
    // SAFETY: kill(2) on our own child's pid, with a valid signal number.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
    let _ = child.wait();
}

/// Runs the long sweep into `out` and interrupts it with `signal` once `chunks` are journaled.
fn interrupted(dir: &Path, out: &str, extra: &[&str], chunks: usize, signal: i32) {
    let mut child = long_sweep(dir, out, extra).spawn().unwrap();
    wait_for_chunks(&dir.join(format!("{out}.journal")), chunks);
    kill(&mut child, signal);
}

fn finish(c: &mut Command) -> Ran {
    ran(c)
}

/// The records of the uninterrupted long sweep, computed once per test binary.
fn uninterrupted() -> &'static [u8] {
    static WANT: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    WANT.get_or_init(|| {
        let dir = scratch("user-data", "uninterrupted");
        finish(&mut long_sweep(
            &repo_path(""),
            dir.join("whole").to_str().unwrap(),
            &[],
        ))
        .ok();
        std::fs::read(dir.join("whole/records.csv")).unwrap()
    })
}

#[test]
fn a_resume_in_another_precision_is_refused_naming_the_precision() {
    let dir = scratch("user-data", "resume-precision");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    interrupted(&repo_path(""), out, &[], 1, libc::SIGINT);
    let r = finish(&mut long_sweep(
        &repo_path(""),
        out,
        &["--resume", "--precision", "f32"],
    ));
    r.refused(&["journal of another sweep", "precision: \"f64\" vs \"f32\""]);
    assert!(!dir.join("out").exists());
    // The journal is still there, and the resume in its own precision completes it.
    let r = finish(&mut long_sweep(&repo_path(""), out, &["--resume"])).ok();
    assert!(r.stderr.contains("journaled"), "{}", r.stderr);
    assert_eq!(
        std::fs::read(dir.join("out/records.csv")).unwrap(),
        uninterrupted()
    );
}

#[test]
fn an_edited_or_copied_journal_chunk_is_computed_again_never_taken() {
    let dir = scratch("user-data", "chunks");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    interrupted(&repo_path(""), out, &[], 4, libc::SIGKILL);
    let journal = dir.join("out.journal");
    let chunk = |k: usize| journal.join(format!("chunk-{k:07}.jsonl"));
    // An edited number in chunk 0, and chunk 1 copied over chunk 3.
    let text = std::fs::read_to_string(chunk(0)).unwrap();
    let first = text.lines().next().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(first).unwrap();
    v["e_th"] = serde_json::json!(123456.5);
    write(&chunk(0), &text.replacen(first, &v.to_string(), 1));
    std::fs::copy(chunk(1), chunk(3)).unwrap();
    let r = finish(&mut long_sweep(&repo_path(""), out, &["--resume"])).ok();
    assert!(
        r.stderr.contains("journal chunk 0") && r.stderr.contains("fails its checksum"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("journal chunk 3") && r.stderr.contains("sealed as chunk 1"),
        "{}",
        r.stderr
    );
    assert_eq!(
        std::fs::read(dir.join("out/records.csv")).unwrap(),
        uninterrupted()
    );
}

#[test]
fn two_sweeps_into_one_out_are_never_mixed() {
    let dir = scratch("user-data", "two-sweeps");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let repo = repo_path("");
    // Sweep A runs; B, with another --set, into the same --out, is refused while A runs.
    let mut a = long_sweep(&repo, out, &[]).spawn().unwrap();
    wait_for_chunks(&dir.join("out.journal"), 1);
    let r = finish(&mut long_sweep(&repo, out, &["--set", "kp=0.9"]));
    r.refused(&["being written by another fre process"]);
    kill(&mut a, libc::SIGKILL);
    // Resuming B finds A's journal and names what differs.
    finish(&mut long_sweep(
        &repo,
        out,
        &["--set", "kp=0.9", "--resume"],
    ))
    .refused(&["journal of another sweep", "params.kp: 0.8 vs 0.9"]);
    // B started over, killed; A's chunk copied into B's journal (as a sweep on another
    // machine sharing the folder would have left it): B's resume computes it again.
    let mut b = long_sweep(&repo, out, &["--set", "kp=0.9"])
        .spawn()
        .unwrap();
    wait_for_chunks(&dir.join("out.journal"), 2);
    kill(&mut b, libc::SIGKILL);
    let a_chunk = scratch("user-data", "two-sweeps-a");
    let a_out = a_chunk.join("a");
    let a_out = a_out.to_str().unwrap();
    interrupted(&repo, a_out, &[], 1, libc::SIGKILL);
    std::fs::copy(
        a_chunk.join("a.journal/chunk-0000000.jsonl"),
        dir.join("out.journal/chunk-0000000.jsonl"),
    )
    .unwrap();
    let r = finish(&mut long_sweep(
        &repo,
        out,
        &["--set", "kp=0.9", "--resume"],
    ))
    .ok();
    assert!(
        r.stderr.contains("belongs to another study"),
        "{}",
        r.stderr
    );
    let whole = scratch("user-data", "two-sweeps-whole");
    finish(&mut long_sweep(
        &repo,
        whole.join("b").to_str().unwrap(),
        &["--set", "kp=0.9"],
    ))
    .ok();
    assert_eq!(
        std::fs::read(dir.join("out/records.csv")).unwrap(),
        std::fs::read(whole.join("b/records.csv")).unwrap()
    );
}

// ---- 6. A huge shard count ----------------------------------------------------------------

#[test]
fn a_shard_count_beyond_the_grid_is_refused_and_a_merge_needs_no_memory_per_shard() {
    let dir = work("huge-count");
    let r = shard(&dir, "scenarios/regime_map.json", "5/1000000000", "big");
    r.refused(&[
        "1000000000 shards of a grid of 2040 instances",
        "at most 2040",
    ]);
    assert!(!dir.join("big").exists(), "nothing written");
    // A manifest edited to claim 2^64 − 1 shards, its files named to match: the merge
    // refuses it at once, under a 4 GB address-space limit.
    shard(&dir, "scenarios/regime_map.json", "5/2000", "big").ok();
    let huge = u64::MAX;
    let (m_old, p_old) = (
        "part-00005-of-02000.manifest.json",
        "part-00005-of-02000.jsonl",
    );
    let (m_new, p_new) = (
        format!("part-00005-of-{huge:05}.manifest.json"),
        format!("part-00005-of-{huge:05}.jsonl"),
    );
    let mut m = json(&dir.join("big").join(m_old));
    m["shard"]["count"] = serde_json::json!(huge);
    m["part"] = serde_json::json!(p_new);
    std::fs::rename(dir.join("big").join(p_old), dir.join("big").join(&p_new)).unwrap();
    std::fs::remove_file(dir.join("big").join(m_old)).unwrap();
    write(&dir.join("big").join(&m_new), &m.to_string());
    let t0 = Instant::now();
    let r = ran(Command::new("sh").current_dir(&dir).args([
        "-c",
        &format!(
            "ulimit -v 4000000; exec {} merge big --quiet --backend cpu",
            env!("CARGO_BIN_EXE_fre")
        ),
    ]));
    r.refused(&["may not exceed the instances"]);
    assert!(t0.elapsed() < Duration::from_secs(20));
    // Shards 5 and 1990 of 2000 present: the missing ones as ranges.
    let _ = std::fs::remove_dir_all(dir.join("big"));
    for s in ["5/2000", "1990/2000"] {
        shard(&dir, "scenarios/regime_map.json", s, "big").ok();
    }
    fre(&dir, &["merge", "big", "--backend", "cpu"]).refused(&[
        "1998 of 2000 shards are missing",
        "--array=0-4,6-1989,1991-1999",
    ]);
}

// ---- 7. and 8. Bounded work: tolerances and plots ----------------------------------------

/// Runs `c` and fails the test if it has not ended after `limit`.
fn within(limit: Duration, c: &mut Command) -> Ran {
    let mut child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    Ran {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

#[test]
fn a_zero_negative_or_tiny_boundary_tolerance_is_refused_or_floored_never_hangs() {
    let dir = work("tolerance");
    for (tol, refused) in [
        ("0", true),
        ("-1", true),
        ("1e-300", false),
        ("1e-20", false),
    ] {
        write(
            &dir.join("tol.json"),
            &format!(
                r#"{{"name": "tol", "extends": "scenarios/baseline.json", "base": {{"t_end": 1}},
                "sweep": {{"axes": [{{"param": "tau0", "values": [0.5, 30]}}],
                "boundary_tolerance": {{"tau0": {tol}}}}}}}"#
            ),
        );
        let r = within(
            Duration::from_secs(30),
            fre_command(&dir).args(["sweep", "tol.json", "--quiet", "--out", "tol"]),
        );
        if refused {
            r.refused(&["boundary_tolerance.tau0", "must be a finite number > 0"]);
            continue;
        }
        r.ok();
        // The bracket is refined to the floor: 1e-9 of the axis's span.
        let b = json(&dir.join("tol/boundaries.json"));
        let floor = 29.5 * fre::explore::sweep::TOLERANCE_FLOOR;
        assert_eq!(b["tolerance_tau0"], floor, "{tol}");
        let p = &b["stall"]["points"][0];
        let width = p["refined_hi"].as_f64().unwrap() - p["refined_lo"].as_f64().unwrap();
        assert!(width <= floor && width > floor / 2.0, "{tol}: {width}");
    }
}

#[test]
fn a_plot_over_an_axis_it_cannot_draw_is_left_out_saying_so() {
    let dir = work("plot");
    write(
        &dir.join("plot.json"),
        r#"{"name": "plot", "extends": "scenarios/baseline.json", "base": {"t_end": 1},
        "sweep": {"axes": [{"param": "kp", "values": [0.8, 1e308]},
                           {"param": "kd", "values": [0.1, 0.2]}]}}"#,
    );
    let r = within(
        Duration::from_secs(30),
        fre_command(&dir).args(["sweep", "plot.json", "--quiet", "--out", "plot"]),
    )
    .ok();
    assert!(
        r.stderr.contains("regimes.png and regimes.svg not drawn")
            && r.stderr.contains("spans more than a 64-bit float holds"),
        "{}",
        r.stderr
    );
    let s = json(&dir.join("plot/summary.json"));
    assert!(s["warnings"][0].as_str().unwrap().contains("regimes.png"));
    assert!(!dir.join("plot/regimes.png").exists());
    // The records and every other product are there.
    assert!(dir.join("plot/records.csv").is_file() && dir.join("plot/pareto.png").is_file());
    let files: Vec<&str> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(!files.contains(&"regimes.png"), "{files:?}");
}

// ---- 9. --out . ---------------------------------------------------------------------------

#[test]
fn out_dot_writes_into_the_current_folder_and_leaves_nothing_else() {
    let dir = work("dot");
    let here = dir.join("here");
    std::fs::create_dir(&here).unwrap();
    for _ in 0..2 {
        fre(&here, &["sweep", "../scenarios/gains.json", "--out", "."]).ok();
        let n = names(&here);
        assert!(n.contains(&"records.csv".to_string()), "{n:?}");
        assert!(
            n.iter()
                .all(|f| !f.contains("journal") && !f.contains("partial")),
            "{n:?}"
        );
        assert_eq!(names(&dir), ["here", "scenarios"], "no debris beside it");
    }
    // And a folder named through `..`.
    fre(
        &here,
        &["sweep", "../scenarios/gains.json", "--out", "../here"],
    )
    .ok();
    assert_eq!(names(&dir), ["here", "scenarios"]);
}

// ---- 10. The study identity ---------------------------------------------------------------

#[test]
fn a_merge_after_the_scenario_s_tolerance_or_name_changed_is_refused_naming_it() {
    let dir = work("identity");
    for (field, edit) in [
        (
            "boundary_tolerance.tau0",
            ("\"tau0\": 0.01", "\"tau0\": 0.5"),
        ),
        (
            "name",
            ("\"name\": \"regime_map\"", "\"name\": \"regime_map2\""),
        ),
    ] {
        let _ = std::fs::remove_dir_all(dir.join("sh"));
        let original = std::fs::read_to_string(repo_path("scenarios/regime_map.json")).unwrap();
        write(&dir.join("scenarios/regime_map.json"), &original);
        for i in ["0/2", "1/2"] {
            shard(&dir, "scenarios/regime_map.json", i, "sh").ok();
        }
        assert!(original.contains(edit.0), "{field}");
        write(
            &dir.join("scenarios/regime_map.json"),
            &original.replace(edit.0, edit.1),
        );
        fre(&dir, &["merge", "sh", "--backend", "cpu"]).refused(&["another study", field]);
        assert!(!dir.join("sh/merged").exists());
    }
}

// ---- 11. Smaller defects ------------------------------------------------------------------

#[test]
fn a_killed_merge_s_and_shard_s_debris_is_fre_s_and_removed_by_the_next_run() {
    let dir = work("debris");
    let grid = "scenarios/regime_map.json";
    shard(&dir, grid, "0/2", "sh").ok();
    // a. A merge killed with kill -9 left its staging folder; b. so did a shard.
    for debris in [dead_staging("merged"), dead_staging("shard-00001-of-00002")] {
        std::fs::create_dir(dir.join("sh").join(&debris)).unwrap();
        write(&dir.join("sh").join(&debris).join("part"), "half");
    }
    shard(&dir, grid, "1/2", "sh").ok();
    let left: Vec<String> = names(&dir.join("sh"))
        .into_iter()
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "debris left: {left:?}");
    // A live process's staging folder, and one of another machine, are left alone.
    let live = fre::store::debris::staging_name("merged");
    let other = ".merged.partial-0bad0bad-1";
    for d in [&live, other] {
        std::fs::create_dir(dir.join("sh").join(d)).unwrap();
    }
    shard(&dir, grid, "1/2", "sh").ok();
    assert!(dir.join("sh").join(&live).is_dir() && dir.join("sh").join(other).is_dir());
    std::fs::remove_dir(dir.join("sh").join(&live)).unwrap();
    fre(&dir, &["merge", "sh", "--backend", "cpu"]).ok();
    // A killed whole sweep's staging folder beside its --out goes with the next run.
    std::fs::create_dir(dir.join(dead_staging("out"))).unwrap();
    fre(&dir, &["sweep", "scenarios/gains.json", "--out", "out"]).ok();
    assert!(!dir.join(dead_staging("out")).exists());
}

#[test]
fn a_manifest_must_name_its_own_shard_s_part() {
    let dir = work("part-field");
    for i in ["0/2", "1/2"] {
        shard(&dir, "scenarios/regime_map.json", i, "sh").ok();
    }
    let m1 = dir.join("sh/part-00001-of-00002.manifest.json");
    let m0 = json(&dir.join("sh/part-00000-of-00002.manifest.json"));
    let mut m = json(&m1);
    m["part"] = m0["part"].clone();
    m["checksum"] = m0["checksum"].clone();
    write(&m1, &m.to_string());
    fre(&dir, &["merge", "sh", "--backend", "cpu"]).refused(&[
        "names its part `part-00000-of-00002.jsonl`",
        "part-00001-of-00002.jsonl",
    ]);
}

#[test]
fn a_shard_count_without_an_index_or_against_the_engine_s_and_a_shard_resume_are_refused() {
    let dir = work("counts");
    let grid = "scenarios/gains.json";
    let sweep = |extra: &[&str], env: &[(&str, &str)]| {
        let mut args = vec!["sweep", grid, "--out", "o"];
        args.extend_from_slice(extra);
        fre_env(&dir, &args, env)
    };
    sweep(&["--shard-count", "3"], &[]).refused(&["--shard-count 3", "--shard I/3"]);
    sweep(&[], &[("FRE_SHARD_COUNT", "3")]).refused(&["FRE_SHARD_COUNT=3 is set but not"]);
    sweep(&[], &[("SLURM_ARRAY_TASK_COUNT", "3")])
        .refused(&["SLURM_ARRAY_TASK_COUNT=3 is set but not SLURM_ARRAY_TASK_ID"]);
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ];
    sweep(&["--shard-count", "5"], &slurm).refused(&["disagrees", "SLURM_ARRAY_TASK_COUNT=3"]);
    // e. Slurm's variables with --resume: refused, as --shard with --resume is.
    sweep(&["--resume"], &slurm).refused(&["--resume", "a shard is rerun whole"]);
    fre(
        &dir,
        &["sweep", grid, "--out", "o", "--shard", "1/3", "--resume"],
    )
    .refused(&["--resume"]);
    assert!(!dir.join("o").exists(), "no shard ran");
}

#[test]
fn a_journal_that_is_a_symlink_is_refused_before_any_work() {
    let dir = work("journal-link");
    std::fs::create_dir(dir.join("elsewhere")).unwrap();
    write(&dir.join("elsewhere/keep.txt"), "mine");
    std::os::unix::fs::symlink("elsewhere", dir.join("out.journal")).unwrap();
    let before = snapshot(&dir);
    let r = fre(&dir, &["sweep", "scenarios/gains.json", "--out", "out"])
        .refused(&["out.journal is a symlink"]);
    assert!(r.stdout.is_empty());
    assert_eq!(snapshot(&dir), before);
}

#[test]
fn an_out_name_as_long_as_the_file_system_allows_works() {
    let dir = work("long-name");
    let long = "n".repeat(250);
    fre(&dir, &["sweep", "scenarios/gains.json", "--out", &long]).ok();
    assert!(dir.join(&long).join("records.csv").is_file());
    let long2 = format!("{}m", "n".repeat(254));
    fre_run(&dir, &["--set", "t_end=0.5", "--out", &long2]).ok();
    // And its journal, interrupted and resumed.
    let out = dir.join(&long2).display().to_string();
    let _ = std::fs::remove_dir_all(&out);
    let mut child = long_sweep(&repo_path(""), &out, &[]).spawn().unwrap();
    let t0 = Instant::now();
    let journal = loop {
        let found = names(&dir).into_iter().find(|n| n.ends_with(".journal"));
        if let Some(j) = found {
            break dir.join(j);
        }
        assert!(t0.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(5));
    };
    wait_for_chunks(&journal, 1);
    kill(&mut child, libc::SIGKILL);
    finish(&mut long_sweep(&repo_path(""), &out, &["--resume"])).ok();
    assert_eq!(
        std::fs::read(dir.join(&long2).join("records.csv")).unwrap(),
        uninterrupted()
    );
    assert_eq!(names(&dir), [long.as_str(), long2.as_str(), "scenarios"]);
}

/// A full disk, on a small tmpfs mounted for the test (root only; elsewhere it says it is
/// skipped, and fails under CI, where the tests run as root).
#[test]
fn a_full_disk_names_the_path_and_leaves_no_temporary_file() {
    let dir = work("full-disk");
    let mnt = dir.join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
        .arg(&mnt)
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        common::skip_unless_ci("cannot mount a tmpfs", "the tests run as root in CI");
        return;
    }
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = Command::new("umount").arg(self.0).status();
        }
    }
    let _unmount = Unmount(&mnt);
    // A folder of 200 kB of the user's, then the sweep, whose records do not fit.
    write(&mnt.join("mine.bin"), &"x".repeat(200_000));
    let out = mnt.join("out");
    let r = ran(fre_command(&repo_path(""))
        .args(["sweep", "scenarios/regime_map.json", "--quiet", "--out"])
        .arg(&out)
        .env("FRE_SWEEP_CHUNK", "400"));
    r.refused(&["No space left on device", mnt.to_str().unwrap()]);
    let left: Vec<PathBuf> = snapshot(&mnt)
        .into_keys()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.ends_with(".tmp") || n.contains(".partial-")
        })
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    assert_eq!(std::fs::read(mnt.join("mine.bin")).unwrap().len(), 200_000);
}

#[test]
fn duplicate_keys_non_finite_slices_and_a_set_on_a_swept_axis_are_refused() {
    let dir = work("inputs");
    write(
        &dir.join("dup.json"),
        r#"{"name": "dup", "extends": "scenarios/baseline.json", "base": {"kp": 0.8, "kp": 0.9}}"#,
    );
    fre_run(&dir, &["dup.json", "--out", "o"]).refused(&["`kp` appears twice"]);
    for slice in ["kp=NaN", "kp=inf", "kp=-inf"] {
        fre(
            &dir,
            &[
                "sweep",
                "scenarios/gains.json",
                "--slice",
                slice,
                "--out",
                "o",
            ],
        )
        .refused(&["--slice", "not a finite number"]);
    }
    fre(
        &dir,
        &[
            "sweep",
            "scenarios/gains.json",
            "--set",
            "kp=5",
            "--out",
            "o",
        ],
    )
    .refused(&["--set kp=5", "`kp` is a sweep axis"]);
    assert!(!dir.join("o").exists());
}

// ---- kill -9 at random points, then the same command again ---------------------------------

/// xorshift64*: reproducible draws.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) % n
    }
}

/// Starts `c`, kills it with SIGKILL after a random delay below `max_ms` (or lets it finish
/// if it is quicker), and returns whether it was killed.
fn kill_at_random(c: &mut Command, rng: &mut Rng, max_ms: u64) -> bool {
    let mut child = c
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(rng.below(max_ms)));
    let finished = child.try_wait().unwrap().is_some();
    if !finished {
        kill(&mut child, libc::SIGKILL);
    }
    !finished
}

#[test]
fn killed_at_random_points_a_shard_a_merge_and_a_resume_end_as_the_uninterrupted_run() {
    let dir = work("kill9");
    let grid = "tests/scenarios/shard_grid.json";
    let repo = repo_path("");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let base = |extra: &[&str]| {
        let mut c = fre_command(&repo);
        c.args([
            "sweep",
            grid,
            "--backend",
            "cpu",
            "--quiet",
            "--set",
            "t_end=300",
        ])
        .args(extra);
        c
    };
    let whole = dir.join("whole");
    ran(base(&["--out", whole.to_str().unwrap()]).env("FRE_SWEEP_CHUNK", "2")).ok();
    let want = products(&whole);
    let mut killed = 0;
    for trial in 0..4 {
        let sh = dir.join(format!("sh{trial}"));
        let sh_s = sh.to_str().unwrap().to_string();
        // Shards, each killed at a random point, then run again.
        for i in ["0/2", "1/2"] {
            let mut c = base(&["--shard", i, "--out", &sh_s]);
            killed += kill_at_random(&mut c, &mut rng, 400) as usize;
            ran(&mut base(&["--shard", i, "--out", &sh_s])).ok();
        }
        // The merge, killed at a random point, then run again.
        let merge = |c: &mut Command| {
            c.args(["merge", &sh_s, "--backend", "cpu", "--quiet"]);
        };
        let mut c = fre_command(&repo);
        merge(&mut c);
        killed += kill_at_random(&mut c, &mut rng, 150) as usize;
        let mut c = fre_command(&repo);
        merge(&mut c);
        ran(&mut c).ok();
        assert_eq!(
            products(&sh.join("merged")),
            want,
            "trial {trial}: the merge"
        );
        assert!(
            names(&sh).iter().all(|n| !n.starts_with('.')),
            "trial {trial}: debris {:?}",
            names(&sh)
        );
        // A sweep killed, resumed and killed again, then resumed to the end.
        let out = dir.join(format!("out{trial}"));
        let out_s = out.to_str().unwrap();
        let mut c = base(&["--out", out_s]);
        c.env("FRE_SWEEP_CHUNK", "2");
        killed += kill_at_random(&mut c, &mut rng, 400) as usize;
        if dir
            .join(format!("out{trial}.journal/journal.json"))
            .exists()
        {
            let mut c = base(&["--out", out_s, "--resume"]);
            c.env("FRE_SWEEP_CHUNK", "2");
            killed += kill_at_random(&mut c, &mut rng, 300) as usize;
        }
        let resume: &[&str] = if dir
            .join(format!("out{trial}.journal/journal.json"))
            .exists()
        {
            &["--resume"]
        } else {
            &[]
        };
        ran(base(&["--out", out_s])
            .args(resume)
            .env("FRE_SWEEP_CHUNK", "2"))
        .ok();
        assert_eq!(products(&out), want, "trial {trial}: the resumed sweep");
    }
    assert!(
        killed >= 6,
        "only {killed} runs were killed before they ended"
    );
    let debris: Vec<String> = names(&dir)
        .into_iter()
        .filter(|n| n.starts_with('.') || n.ends_with(".journal"))
        .collect();
    assert!(debris.is_empty(), "{debris:?}");
}
