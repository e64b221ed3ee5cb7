//! An interrupted sweep resumes from its journal: after SIGINT, SIGTERM or `kill -9` (once at
//! least one chunk is journaled), `fre sweep … --resume` computes only the missing chunks and
//! ends with records equal to an uninterrupted run's; a journal of another grid is refused.

use crate::common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::repo_path;

const GRID: &str = "tests/scenarios/shard_grid.json";
/// Long runs in chunks of two instances: ten chunks that take long enough to interrupt.
const ARGS: &[&str] = &["--backend", "cpu", "--quiet", "--set", "t_end=1500"];

fn command(out: &Path, extra: &[&str]) -> Command {
    let mut c = common::fre_command(&repo_path(""));
    c.args(["sweep", GRID])
        .args(ARGS)
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("FRE_SWEEP_CHUNK", "2")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn journaled(journal: &Path) -> usize {
    std::fs::read_dir(journal).map_or(0, |d| {
        d.filter(|e| {
            let n = e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .into_owned();
            n.starts_with("chunk-") && n.ends_with(".jsonl")
        })
        .count()
    })
}

/// Starts the sweep, waits until `chunks` chunks are journaled, sends `signal`, and returns
/// what the process said.
fn interrupt(out: &Path, signal: &str, chunks: usize) -> Output {
    let journal = out.with_file_name(format!(
        "{}.journal",
        out.file_name().unwrap().to_string_lossy()
    ));
    let child = command(out, &[]).spawn().unwrap();
    let t0 = Instant::now();
    while journaled(&journal) < chunks {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no chunk journaled"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    child.wait_with_output().unwrap()
}

fn run(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn an_interrupted_sweep_resumes_to_the_uninterrupted_records() {
    let work = common::scratch("resume", "signals");
    let whole = work.join("whole");
    run(&mut command(&whole, &[]));
    let want = std::fs::read(whole.join("records.csv")).unwrap();
    assert!(
        !work.join("whole.journal").exists(),
        "a finished sweep removes its journal"
    );
    // Interrupted after 1, 2 and 3 journaled chunks, so that the count the resume reports is
    // checked against more than one value.
    for (signal, code, after) in [
        ("-INT", Some(130), 1),
        ("-TERM", Some(130), 2),
        ("-KILL", None, 3),
    ] {
        let out = work.join(format!("cut{signal}"));
        let o = interrupt(&out, signal, after);
        assert_eq!(
            o.status.code(),
            code,
            "{signal}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let journal = work.join(format!("cut{signal}.journal"));
        let done = journaled(&journal);
        assert!(
            (1..10).contains(&done),
            "{signal}: {done} of 10 chunks journaled"
        );
        if code.is_some() {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("--resume"),
                "{signal}: the note says how to resume: {err}"
            );
        }
        // No output folder and no hidden staging folder is left; the journal is.
        assert!(!out.exists(), "{signal}");
        let hidden: Vec<String> = std::fs::read_dir(&work)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(
            hidden.is_empty() || code.is_none(),
            "{signal}: hidden debris {hidden:?}"
        );
        let o = run(&mut command(&out, &["--resume"]));
        let err = String::from_utf8_lossy(&o.stderr);
        // A killed run's staging folder is removed by the next run into the same folder.
        let hidden = std::fs::read_dir(&work)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with('.')
            })
            .count();
        assert_eq!(hidden, 0, "{signal}: hidden debris after the resume");
        assert!(
            err.contains(&format!("{done} chunks of 2 journaled")),
            "{err}"
        );
        assert!(
            std::fs::read(out.join("records.csv")).unwrap() == want,
            "{signal}: the resumed records differ from the uninterrupted run's"
        );
        assert!(
            !journal.exists(),
            "{signal}: the journal is removed once the sweep is done"
        );
    }
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn resume_refuses_a_journal_of_another_grid_or_none() {
    let work = common::scratch("resume", "refuse");
    let out = work.join("out");
    let o = command(&out, &["--resume"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no journal"));
    interrupt(&out, "-INT", 1);
    let o = command(&out, &["--resume", "--set", "kp=0.9"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the journal of another sweep"), "{err}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&work);
}

/// A journal folder holding a file the journal does not write is refused, with or without
/// --resume, and the file is left as it was: fre never deletes a file it did not write.
#[test]
fn a_journal_folder_with_a_foreign_file_is_refused_and_left_alone() {
    let work = common::scratch("resume", "foreign");
    let out = work.join("out");
    let journal = work.join("out.journal");
    std::fs::create_dir_all(&journal).unwrap();
    std::fs::write(journal.join("journal.json"), "{}").unwrap();
    // Named like a chunk file in part, so that only the whole rule tells it apart.
    std::fs::write(journal.join("mine.jsonl"), "mine").unwrap();
    for extra in [&[][..], &["--resume"][..]] {
        let o = command(&out, extra).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("mine.jsonl"), "{extra:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(journal.join("mine.jsonl")).unwrap(),
            "mine"
        );
        assert!(!out.exists());
    }
    let _ = std::fs::remove_dir_all(&work);
}

/// `--resume` takes the journaled chunks' records rather than computing them again: a value
/// edited in the second journaled chunk, the chunk sealed again with the edit's checksum (as
/// fre would have sealed those records), reaches the resumed records (and nothing else moves).
/// Without the new seal the chunk is computed again (`tests/command_line/user_data.rs`).
#[test]
fn resume_reads_the_journaled_chunks_instead_of_recomputing_them() {
    let work = common::scratch("resume", "reads");
    let out = work.join("out");
    let o = interrupt(&out, "-INT", 2);
    assert_eq!(o.status.code(), Some(130));
    let chunk = work.join("out.journal/chunk-0000001.jsonl");
    let text = std::fs::read_to_string(&chunk).unwrap();
    let mut first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    first["e_th"] = serde_json::json!(123456.5);
    let lines: Vec<&str> = text.lines().collect();
    let (records, seal) = lines[1..].split_at(lines.len() - 2);
    let body = format!("{first}\n{}\n", records.join("\n"));
    let mut seal: serde_json::Value = serde_json::from_str(seal[0]).unwrap();
    let fnv = fre::explore::fingerprint::fnv1a_update(
        fre::explore::fingerprint::FNV_OFFSET,
        body.as_bytes(),
    );
    seal["fre_journal_chunk"]["checksum"] = serde_json::json!(format!("{fnv:016x}"));
    std::fs::write(&chunk, format!("{body}{seal}\n")).unwrap();
    let o = run(&mut command(&out, &["--resume"]));
    let err = String::from_utf8_lossy(&o.stderr);
    let done: usize = err
        .split("journaled")
        .next()
        .and_then(|s| s.split(": ").last())
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("the resume says how many chunks it found: {err}"));
    assert!(done >= 2, "{err}");
    let csv = std::fs::read_to_string(out.join("records.csv")).unwrap();
    // Row of grid index 2: the first record of chunk 1 (chunks of two).
    let row = csv.lines().find(|l| l.starts_with("2,")).unwrap();
    assert!(
        row.contains(",123456.5,"),
        "the journaled value is used: {row}"
    );
    let _ = std::fs::remove_dir_all(&work);
}
