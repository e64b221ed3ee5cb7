//! Sharded sweeps through the real binary: shards 0..N−1, from `--shard` and from each batch
//! system's variables, merge to exactly the unsharded sweep's records and products; `fre
//! merge` refuses a missing, duplicated, foreign or corrupted shard, each with its own message
//! and without writing anything.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use common::{products, repo_path};
use fre::explore::shard::SHARD_ENV;

const GRID: &str = "tests/scenarios/shard_grid.json";

/// A folder path for one test that does not exist yet (the shards create it).
fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch("shards", name);
    std::fs::remove_dir(&dir).unwrap();
    dir
}

/// Runs fre in the repository with `env` set and every other shard variable removed.
fn fre(args: &[&str], env: &[(&str, &str)]) -> Output {
    common::fre_command(&repo_path(""))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("fre runs")
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "fre failed: {err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn refused(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "expected a refusal");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn sweep_into(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let out = out.display().to_string();
    let mut args = vec!["sweep", GRID, "--backend", "cpu", "--quiet", "--out", &out];
    args.extend_from_slice(extra);
    fre(&args, env)
}

fn merge(dir: &Path) -> Output {
    fre(
        &[
            "merge",
            &dir.display().to_string(),
            "--backend",
            "cpu",
            "--quiet",
        ],
        &[],
    )
}

/// The unsharded sweep's products, with the records in `format`.
fn unsharded(format: &str) -> BTreeMap<String, Vec<u8>> {
    let dir = scratch(&format!("whole-{format}"));
    ok(&sweep_into(&dir, &["--format", format], &[]));
    let p = products(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    p
}

fn assert_same(want: &BTreeMap<String, Vec<u8>>, got: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_eq!(
        want.keys().collect::<Vec<_>>(),
        got.keys().collect::<Vec<_>>(),
        "{what}: the same products"
    );
    for (name, bytes) in want {
        // records.parquet carries its finishing time in its metadata; its rows are compared
        // through records.csv, which is written from the same chunks.
        if name == "records.parquet" {
            continue;
        }
        assert!(
            bytes == &got[name],
            "{what}: {name} differs from the unsharded sweep's"
        );
    }
}

#[test]
fn shards_merge_to_the_unsharded_sweep_bit_for_bit() {
    let whole = unsharded("both");
    assert!(
        whole.contains_key("boundaries.csv"),
        "the grid crosses a boundary"
    );
    for n in [1u64, 3, 7] {
        let dir = scratch(&format!("n{n}"));
        for i in 0..n {
            let text = ok(&sweep_into(&dir, &["--shard", &format!("{i}/{n}")], &[]));
            assert!(text.contains(&format!("shard {i} of {n}")), "{text}");
        }
        let merged = dir.join("merged");
        let out = merged.display().to_string();
        ok(&fre(
            &[
                "merge",
                &dir.display().to_string(),
                "--backend",
                "cpu",
                "--quiet",
                "--format",
                "both",
                "--out",
                &out,
            ],
            &[],
        ));
        assert_same(&whole, &products(&merged), &format!("N = {n}"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn each_batch_systems_variables_give_the_shard() {
    let whole = unsharded("csv");
    // Every batch system of the table, from the table: a row added is run here.
    let vars = |index_var: &'static str, count_var: &'static str, i: &str, n: &str| {
        let mut v: Vec<(&'static str, String)> = vec![(index_var, i.into()), (count_var, n.into())];
        if index_var.starts_with("SLURM_") {
            // A Slurm array's shape: `--array=0-(N-1)`, no step (`Shard::from_env`).
            let last = (n.parse::<u64>().unwrap() - 1).to_string();
            v.extend([
                ("SLURM_ARRAY_TASK_MIN", "0".into()),
                ("SLURM_ARRAY_TASK_MAX", last),
                ("SLURM_ARRAY_TASK_STEP", "1".into()),
            ]);
        }
        v
    };
    assert!(SHARD_ENV.len() >= 4, "the table was read");
    for &(name, index_var, count_var) in SHARD_ENV {
        for n in [1, 3, 7] {
            let dir = scratch(&format!("{}-{n}", index_var.to_lowercase()));
            for i in 0..n {
                let v = vars(index_var, count_var, &i.to_string(), &n.to_string());
                let env: Vec<(&str, &str)> = v.iter().map(|(k, x)| (*k, x.as_str())).collect();
                let text = ok(&sweep_into(&dir, &[], &env));
                assert!(
                    text.contains(&format!("shard {i} of {n}")),
                    "{name}: {text}"
                );
            }
            ok(&merge(&dir));
            assert_same(
                &whole,
                &products(&dir.join("merged")),
                &format!("{name}, N = {n}"),
            );
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
    // A Kubernetes index without a count, and a Slurm array with a step, are refused.
    let dir = scratch("bad-env");
    let e = refused(&sweep_into(&dir, &[], &[("JOB_COMPLETION_INDEX", "1")]));
    assert!(e.contains("--shard-count"), "{e}");
    let e = refused(&sweep_into(
        &dir,
        &[],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ],
    ));
    assert!(e.contains("--array=0-1"), "{e}");
    assert!(!dir.exists(), "nothing written");
}

/// Three complete shards in a fresh folder.
fn three_shards(name: &str) -> PathBuf {
    let dir = scratch(name);
    for i in 0..3 {
        ok(&sweep_into(&dir, &["--shard", &format!("{i}/3")], &[]));
    }
    dir
}

#[test]
fn merge_refuses_an_incomplete_or_inconsistent_shard_set_and_writes_nothing() {
    let manifest = |dir: &Path, i: u64| dir.join(format!("part-{i:05}-of-00003.manifest.json"));

    // A missing shard: named as a ready --array list.
    let dir = three_shards("missing");
    std::fs::remove_file(manifest(&dir, 1)).unwrap();
    let e = refused(&merge(&dir));
    assert!(
        e.contains("1 of 3 shards are missing") && e.contains("--array=1"),
        "{e}"
    );
    assert!(!dir.join("merged").exists());

    // A duplicated shard.
    let dir = three_shards("duplicate");
    std::fs::copy(
        manifest(&dir, 2),
        dir.join("part-00002-of-00003.again.manifest.json"),
    )
    .unwrap();
    let e = refused(&merge(&dir));
    assert!(e.contains("shard 2 appears twice"), "{e}");
    assert!(!dir.join("merged").exists());

    // A shard of another grid (another horizon) in the folder.
    let dir = three_shards("foreign");
    ok(&sweep_into(
        &dir,
        &["--shard", "1/3", "--set", "t_end=3"],
        &[],
    ));
    let e = refused(&merge(&dir));
    assert!(
        e.contains("a shard of another study") && e.contains("params.t_end: 4.0 vs 3.0"),
        "{e}"
    );
    assert!(!dir.join("merged").exists());

    // A corrupted part: one digit changed.
    let dir = three_shards("corrupted");
    let part = dir.join("part-00000-of-00003.jsonl");
    let mut bytes = std::fs::read(&part).unwrap();
    let at = bytes.iter().position(|b| b.is_ascii_digit()).unwrap();
    bytes[at] = if bytes[at] == b'7' { b'8' } else { b'7' };
    std::fs::write(&part, bytes).unwrap();
    let e = refused(&merge(&dir));
    assert!(
        e.contains("corrupted or incomplete") && e.contains("--array=0"),
        "{e}"
    );
    assert!(!dir.join("merged").exists());

    // An intact part (its checksum matches) whose line is not a record of this fre: a part
    // of a version that stored its records otherwise, here a column renamed.
    let dir = three_shards("foreign-layout");
    let part = dir.join("part-00002-of-00003.jsonl");
    let text = std::fs::read_to_string(&part)
        .unwrap()
        .replacen("\"e_em\":", "\"e_em_total\":", 1);
    std::fs::write(&part, &text).unwrap();
    let hash = fre::explore::fingerprint::fnv1a_update(
        fre::explore::fingerprint::FNV_OFFSET,
        text.as_bytes(),
    );
    let mut m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(manifest(&dir, 2)).unwrap()).unwrap();
    m["checksum"] = format!("{hash:016x}").into();
    std::fs::write(manifest(&dir, 2), serde_json::to_vec_pretty(&m).unwrap()).unwrap();
    let e = refused(&merge(&dir));
    assert!(
        e.contains("part-00002-of-00003.jsonl line 1: not a record (no column `e_em`)")
            && e.contains("--array=2"),
        "{e}"
    );
    assert!(!dir.join("merged").exists());

    for name in [
        "missing",
        "duplicate",
        "foreign",
        "corrupted",
        "foreign-layout",
    ] {
        let _ = std::fs::remove_dir_all(scratch(name));
    }
}

#[test]
fn a_shard_refuses_a_folder_with_a_file_it_did_not_write() {
    let dir = scratch("notes");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = refused(&sweep_into(&dir, &["--shard", "0/2"], &[]));
    assert!(e.contains("notes.txt"), "{e}");
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "nothing else written"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A non-finite instance's record (NaN sums, ±∞ extremes) travels through a shard's part
/// exactly: the shards merge to the whole sweep's products, the instance flagged in its row.
#[test]
fn a_non_finite_instance_merges_like_the_whole_sweep() {
    let grid = "tests/scenarios/non_finite_grid.json";
    let run = |out: &Path, extra: &[&str]| {
        let out = out.display().to_string();
        let mut args = vec![
            "sweep",
            grid,
            "--backend",
            "cpu",
            "--precision",
            "f32",
            "--quiet",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        ok(&fre(&args, &[]));
    };
    let whole = scratch("non-finite-whole");
    run(&whole, &[]);
    let want = products(&whole);
    let records = String::from_utf8_lossy(&want["records.csv"]).into_owned();
    let header: Vec<&str> = records.lines().next().unwrap().split(',').collect();
    let flag = header.iter().position(|h| *h == "non_finite").unwrap();
    let flags: Vec<&str> = records
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(flag).unwrap())
        .collect();
    assert_eq!(
        flags,
        ["0", "1", "0"],
        "the middle instance goes non-finite"
    );
    let dir = scratch("non-finite-shards");
    for i in 0..2 {
        run(&dir, &["--shard", &format!("{i}/2")]);
    }
    let d = dir.display().to_string();
    let engine = ["--backend", "cpu", "--precision", "f32", "--quiet"];
    ok(&fre(&[&["merge", d.as_str()][..], &engine].concat(), &[]));
    assert_same(&want, &products(&dir.join("merged")), "non-finite shards");
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&dir);
}
