//! A real Slurm job array: `sbatch --array=0-3 --wait` runs four shards of a sweep (a grid, and
//! a refined map), each reading its shard from Slurm's variables, and `fre merge` builds
//! products equal to the unsharded sweep's. Needs a Slurm cluster (`.ci/run` starts a one-node one with
//! `scripts/slurm/test-cluster.sh start`); without one it says it is skipped, except under `CI`,
//! where that fails.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::repo_path;

const GRID: &str = "tests/scenarios/shard_grid.json";

fn cluster_up() -> bool {
    Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).contains("idle"))
}

fn fre(args: &[&str]) -> std::process::Output {
    let o = common::fre_command(&repo_path(""))
        .args(args)
        .output()
        .expect("fre runs");
    assert!(
        o.status.success(),
        "fre {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}/{name}: {e}", dir.display()))
}

/// Submits `scenario` as a 4-task job array (`sbatch --wait`), each task one shard reading
/// its shard from Slurm's variables, merges the shards and runs the scenario whole: the merged
/// `files` must equal the whole run's, byte for byte.
fn array_equals_whole(name: &str, scenario: &str, files: &[&str]) {
    if !cluster_up() {
        common::skip_unless_ci(
            "no Slurm cluster answers (sinfo)",
            ".ci/run starts one: scripts/slurm/test-cluster.sh start",
        );
        return;
    }
    let scratch = std::env::temp_dir().join(format!("fre-slurm-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(scratch.join("logs")).unwrap();
    let shards = scratch.join("shards");
    let command = format!(
        "{} sweep {scenario} --backend cpu --quiet --out {}",
        env!("CARGO_BIN_EXE_fre"),
        shards.display()
    );
    let o = Command::new("sbatch")
        .current_dir(repo_path(""))
        .args(["--parsable", "--wait", "--array=0-3"])
        .arg(format!("--job-name=fre-{name}"))
        .arg(format!("--output={}/logs/%a.out", scratch.display()))
        .arg(format!("--wrap={command}"))
        .output()
        .expect("sbatch runs");
    let logs: String = (0..4)
        .map(|i| std::fs::read_to_string(scratch.join(format!("logs/{i}.out"))).unwrap_or_default())
        .collect();
    assert!(
        o.status.success(),
        "sbatch: {}\n{logs}",
        String::from_utf8_lossy(&o.stderr)
    );
    for i in 0..4 {
        assert!(
            logs.contains(&format!("shard {i} of 4")),
            "task {i}: {logs}"
        );
    }
    let merged = scratch.join("merged");
    fre(&[
        "merge",
        &shards.display().to_string(),
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        &merged.display().to_string(),
    ]);
    let whole = scratch.join("whole");
    fre(&[
        "sweep",
        scenario,
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        &whole.display().to_string(),
    ]);
    for name in files {
        assert!(
            read(&merged, name) == read(&whole, name),
            "{name}: the merged shards differ from the unsharded sweep"
        );
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

#[test]
fn a_slurm_job_array_runs_the_shards_and_merge_rebuilds_the_sweep() {
    array_equals_whole(
        "grid",
        GRID,
        &["records.csv", "pareto.csv", "boundaries.csv"],
    );
}

/// A refined map's array: the tasks share each round's points in their folder
/// (`store::refine_shard_files`), however many of them Slurm runs at once.
#[test]
fn a_slurm_job_array_refines_a_map_and_merge_rebuilds_it() {
    array_equals_whole(
        "refined",
        "tests/scenarios/shard_refined.json",
        &["records.csv", "map.csv", "map_boundaries.csv"],
    );
}
