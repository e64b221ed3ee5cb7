//! The Python peers of `benches/peers/` (NumPy vectorised, Numba with prange), written from
//! MODEL.md to time fre against, agree with fre's f64 records under the model tests' rule
//! (`common::assert_columns_agree`): exact columns equal, smooth ones within 1e-3 relative,
//! rippling ones within the larger of 3× the model's own rounding spread and 1e-3 relative.
//!
//! Needs python3 with numpy and numba: skipped, and says so, where they are missing, except
//! under `CI`, where `.ci/run` installs them and a missing one fails the test.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::{nudged, spread_of};
use fre::bench::{bench_grid, GridFile};
use fre::cpu::run_ensemble;
use fre::model::columns::Sensitivity;
use fre::model::record::COLUMNS;
use fre::model::{Params, Precision, Scenario, SummaryRecord};

/// Instances in the test grid: every gain pair differs.
const INSTANCES: usize = 48;

fn python_has(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The peer's records: a header of column names, one row per instance.
fn run_peer(peer: &str, grid: &Path, dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = dir.join(format!("{peer}.csv"));
    let run = Command::new("python3")
        .arg(common::repo_path("benches/peers/run.py"))
        .args([peer, grid.to_str().unwrap(), out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{peer}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Holds `peer`'s records to fre's on the bench grid (kp × kd) around `base`.
fn agree(peer: &str, base: Params) {
    let module = if peer == "numba" { "numba" } else { "numpy" };
    if !python_has(module) {
        common::skip_unless_ci(
            &format!("python3 cannot import {module}"),
            ".ci/run installs it",
        );
        return;
    }
    let dir = std::env::temp_dir().join(format!(
        "fre-peers-{peer}-{}-{}",
        std::process::id(),
        base.theta_pw_deg
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let grid_file = dir.join("grid.json");
    std::fs::write(
        &grid_file,
        serde_json::to_string(&GridFile::of(&base, INSTANCES)).unwrap(),
    )
    .unwrap();
    let (header, rows) = run_peer(peer, &grid_file, &dir);
    std::fs::remove_dir_all(&dir).unwrap();

    let grid = bench_grid(&base, INSTANCES);
    let records = run_ensemble(&grid, Precision::F64);
    assert_eq!(rows.len(), records.len());
    let nudges: Vec<_> = grid.iter().flat_map(nudged).collect();
    let spread_runs = run_ensemble(&nudges, Precision::F64);
    let per = spread_runs.len() / grid.len();
    let mut compared = 0;
    let mut worst = (0.0f64, "");
    for (i, (row, r)) in rows.iter().zip(&records).enumerate() {
        let around: &[SummaryRecord] = &spread_runs[i * per..(i + 1) * per];
        for (name, &x) in header.iter().zip(row) {
            let c = COLUMNS
                .iter()
                .find(|c| c.name == name)
                .unwrap_or_else(|| panic!("{peer} wrote {name}, not a record column"));
            let y = (c.value)(r);
            let allowed = match c.sensitivity {
                Sensitivity::Exact => 0.0,
                Sensitivity::Smooth => 1e-3 * x.abs().max(y.abs()),
                Sensitivity::Rippling => (3.0 * spread_of(c, r, around)).max(1e-3 * y.abs()),
            };
            assert!(
                (x - y).abs() <= allowed,
                "{peer}, instance {i} (kp {}, kd {}): {name}: {x} against fre's {y}, allowed {allowed:.3e}",
                grid[i].kp,
                grid[i].kd
            );
            let rel = (x - y).abs() / y.abs().max(f64::MIN_POSITIVE);
            if rel > worst.0 {
                worst = (rel, c.name);
            }
            compared += 1;
        }
    }
    assert!(
        header.len() >= 40,
        "{peer} wrote only {} columns",
        header.len()
    );
    eprintln!(
        "{peer}: {compared} values agree; largest relative difference {:.2e} ({})",
        worst.0, worst.1
    );
}

fn baseline() -> Params {
    Scenario::builtin_baseline(&[]).unwrap().params
}

/// The baseline with arcs of 90° over six chambers 60° apart: two chambers are in their arc at
/// once for half of each turn, so fre takes its per-chamber path (pulse, pressure and injected
/// heat per chamber) instead of the one-chamber path, which the baseline's arcs never leave.
fn overlapping_arcs() -> Params {
    let mut p = baseline();
    p.theta_pw_deg = 90.0;
    assert!(p.theta_pw() > std::f64::consts::TAU / p.n_chambers as f64);
    p
}

#[test]
fn the_numba_peer_agrees_with_fre() {
    agree("numba", baseline());
}

#[test]
fn the_numpy_peer_agrees_with_fre() {
    agree("numpy", baseline());
}

#[test]
fn the_numba_peer_agrees_with_fre_where_arcs_overlap() {
    agree("numba", overlapping_arcs());
}
