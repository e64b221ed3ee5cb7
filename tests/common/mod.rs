//! Helpers shared by the integration tests: scenarios, frozen-temperature variants, and the
//! backends every model test runs on (see [`for_each_backend!`]).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub mod continued;
pub mod options;

use fre::cpu::run_ensemble;
use fre::gpu::GpuBackend;
use fre::model::columns::{Column, Sensitivity};
use fre::model::record::COLUMNS;
use fre::model::{Params, Precision, Scenario, SummaryRecord};

/// A test that needs `what`, which this machine lacks: says it is skipped, or fails under `CI`,
/// where `.ci/run` provides everything (`how` says what provides `what`).
pub fn skip_unless_ci(what: &str, how: &str) {
    assert!(
        std::env::var_os("CI").is_none(),
        "CI is set but {what}: {how}"
    );
    eprintln!("skipped: {what} ({how})");
}

pub fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

pub fn scenario(rel: &str) -> Scenario {
    fre::explore::load_scenario(&repo_path(rel), &[]).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

pub fn baseline() -> Params {
    scenario("scenarios/baseline.json").params
}

/// The baseline with temperatures frozen and uniform: heat capacities so large that no step
/// can change a temperature by one ulp, core and walls at the same start temperature.
pub fn frozen(mut p: Params) -> Params {
    p.c_wall = 1e30;
    p.c_core = 1e30;
    p.t_core0 = Some(p.t_wall_initial());
    p
}

/// The GPU backend shared by every test of one test binary: building the pipeline costs
/// seconds on a software adapter. `None` when this machine has no adapter.
pub fn gpu() -> Option<&'static GpuBackend> {
    static GPU: OnceLock<Option<GpuBackend>> = OnceLock::new();
    GPU.get_or_init(|| match GpuBackend::new(&Default::default()) {
        Ok(g) => {
            eprintln!("GPU tests run on {}", g.adapter_name());
            Some(g)
        }
        Err(e) => {
            // In CI the GPU tests must run (on lavapipe): a missing adapter is a failure there.
            skip_unless_ci(
                &format!("no GPU adapter is available: {e}"),
                ".ci/run installs lavapipe",
            );
            None
        }
    })
    .as_ref()
}

/// A backend the model tests run on, with the tolerances its precision allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    CpuF64,
    CpuF32,
    /// The WGSL kernel (f32).
    Gpu,
}

impl Backend {
    /// Whether this backend can run here (the GPU needs an adapter; see [`gpu`]).
    pub fn available(self) -> bool {
        self != Backend::Gpu || gpu().is_some()
    }

    pub fn run(self, params: &[Params]) -> Vec<SummaryRecord> {
        match self {
            Backend::CpuF64 => run_ensemble(params, Precision::F64),
            Backend::CpuF32 => run_ensemble(params, Precision::F32),
            Backend::Gpu => gpu().expect("GPU adapter").run(params).expect("GPU run"),
        }
    }

    pub fn run_one(self, p: &Params) -> SummaryRecord {
        self.run(std::slice::from_ref(p)).remove(0)
    }

    /// Relative tolerance for the work–energy and heat balances (issue: ≤ 1e-9 in f64,
    /// ≤ 1e-4 in f32).
    pub fn balance_tol(self) -> f64 {
        match self {
            Backend::CpuF64 => 1e-9,
            Backend::CpuF32 | Backend::Gpu => 1e-4,
        }
    }
}

/// Defines `mod $name` with one `#[test]` per backend, each calling `$body(backend)`. The GPU
/// test returns early (and says so) on a machine without an adapter, unless `CI` is set.
#[macro_export]
macro_rules! for_each_backend {
    ($name:ident, $body:expr) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;
            #[test]
            fn cpu_f64() {
                ($body)($crate::common::Backend::CpuF64)
            }
            #[test]
            fn cpu_f32() {
                ($body)($crate::common::Backend::CpuF32)
            }
            #[test]
            fn gpu() {
                if $crate::common::Backend::Gpu.available() {
                    ($body)($crate::common::Backend::Gpu)
                }
            }
        }
    };
}

pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Holds record `a` to record `b` (the same scenario on another backend or precision) on every
/// column of the record's table, by the column's sensitivity: `Exact` columns equal, `Smooth`
/// ones within 1e-3 relative, `Rippling` ones within the larger of 3× `spread(column)` (the
/// model's own rounding spread, measured by the caller) and `floor` relative. `note` sees each
/// column's relative difference. Panics naming the column, the values and the allowance.
pub fn assert_columns_agree(
    label: &str,
    a: &SummaryRecord,
    b: &SummaryRecord,
    spread: impl Fn(&Column<SummaryRecord>) -> f64,
    floor: f64,
    mut note: impl FnMut(&'static str, f64),
) {
    for c in COLUMNS {
        let (x, y) = ((c.value)(a), (c.value)(b));
        note(c.name, rel_diff(x, y));
        let allowed = match c.sensitivity {
            Sensitivity::Exact => 0.0,
            Sensitivity::Smooth => 1e-3 * x.abs().max(y.abs()),
            Sensitivity::Rippling => (3.0 * spread(c)).max(floor * y.abs()),
        };
        assert!(
            (x - y).abs() <= allowed,
            "{label}: {} ({:?}): {x} vs {y}, allowed {allowed:.3e}",
            c.name,
            c.sensitivity
        );
    }
}

/// The rounding spread of column `c` around `centre`: the largest distance of a nudged run's
/// value (see the callers' nudges) from the unnudged one.
pub fn spread_of(
    c: &Column<SummaryRecord>,
    centre: &SummaryRecord,
    nudged: &[SummaryRecord],
) -> f64 {
    let y = (c.value)(centre);
    nudged
        .iter()
        .map(|r| ((c.value)(r) - y).abs())
        .fold(0.0, f64::max)
}

/// `x` moved by `ulps` units in the last place of f32.
pub fn nudge(x: f64, ulps: i32) -> f64 {
    f32::from_bits(((x as f32).to_bits() as i64 + ulps as i64) as u32) as f64
}

/// The `NUDGES` perturbations that measure the model's own rounding spread. omega0 nudged by a few ulps
/// perturbs the initial state once; but this model is dissipative, so such a perturbation
/// decays, while the two backends differ at every step (their exp and division round
/// differently). a_vane nudged by a few ulps perturbs every thermal-torque evaluation by the
/// same relative amount, which is the per-step perturbation the backends really apply. The
/// spread is the larger of the two.
pub fn nudged(p: &Params) -> Vec<Params> {
    let mut out = Vec::new();
    for k in [1, -1, 2, -2, 3, -3, 4, -4, 6, -6, 8, -8] {
        out.push(Params {
            omega0: nudge(p.omega0, k),
            ..p.clone()
        });
        out.push(Params {
            a_vane: nudge(p.a_vane, k),
            ..p.clone()
        });
    }
    out
}

pub const NUDGES: usize = 24;

/// The provenance object every result file of fre carries (`summary.json`, `bench.json`,
/// `best.json`, the reproduction's `provenance.json`): fre's version and commit, the
/// `overrides`, the SIMD path, a 64-bit grid hash, and start and finish times. Returns the
/// recorded parameters.
pub fn check_provenance(p: &serde_json::Value, overrides: &[&str]) -> Params {
    assert_eq!(p["fre_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(p["overrides"], serde_json::json!(overrides));
    let hash = p["grid_hash"].as_str().unwrap_or_default();
    assert!(
        hash.len() == 16 && hash.bytes().all(|b| b.is_ascii_hexdigit()),
        "grid_hash {hash:?}"
    );
    assert_eq!(p["cpu_simd"], fre::cpu::SimdPath::current().name());
    // Started, then finished, both RFC 3339 UTC (equal-length text orders as time does).
    let (started, finished) = (
        p["started_utc"].as_str().unwrap(),
        p["finished_utc"].as_str().unwrap(),
    );
    for t in [started, finished] {
        assert!(
            t.len() == 20 && t.ends_with('Z') && t.as_bytes()[10] == b'T',
            "{t}"
        );
    }
    assert!(started <= finished, "{started} after {finished}");
    // Built in a git checkout, the commit is the checkout's.
    let head = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    if let (Some(head), Some(built)) = (head, p["git_commit"].as_str()) {
        assert_eq!(built, head);
    }
    serde_json::from_value(p["params"].clone()).unwrap()
}

/// A new, empty folder for one test: `<tmp>/fre-<suite>-<pid>-<name>`, emptied first.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fre-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether two records are the same bits in every column (NaN included) and status.
pub fn same_bits(a: &fre::model::SummaryRecord, b: &fre::model::SummaryRecord) -> bool {
    a.status == b.status
        && fre::model::record::COLUMNS
            .iter()
            .all(|c| (c.value)(a).to_bits() == (c.value)(b).to_bits())
}

/// The `fre` binary as a command in `dir`, with no batch system's shard variable inherited
/// from the machine running the tests.
pub fn fre_command(dir: &Path) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_fre"));
    c.current_dir(dir);
    for (_, index, count) in fre::explore::shard::SHARD_ENV {
        c.env_remove(index).env_remove(count);
    }
    for v in [
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_STEP",
        "FRE_SWEEP_CHUNK",
    ] {
        c.env_remove(v);
    }
    c
}

/// What a finished `fre` said: its exit code and both streams.
pub struct Ran {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Ran {
    /// Panics with fre's stderr unless it exited with 0.
    pub fn ok(self) -> Ran {
        assert_eq!(self.code, Some(0), "fre failed: {}", self.stderr);
        self
    }

    /// Panics unless fre exited with 1 and its stderr holds every one of `needles`.
    pub fn refused(self, needles: &[&str]) -> Ran {
        assert_eq!(
            self.code,
            Some(1),
            "expected a refusal (exit 1); stderr: {}",
            self.stderr
        );
        for n in needles {
            assert!(
                self.stderr.contains(n),
                "stderr lacks {n:?}: {}",
                self.stderr
            );
        }
        self
    }
}

/// The README and the guides under `docs/` (path, text), in the order `fre readme` reads them.
pub fn documents() -> Vec<(PathBuf, String)> {
    fre::report::text::readme::documents(&repo_path(""))
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect()
}

/// Runs `c` to the end.
pub fn ran(c: &mut std::process::Command) -> Ran {
    let o = c.output().expect("fre runs");
    Ran {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// As [`ran`], but `c` is killed and the test fails after `secs` s: for a run that waits on
/// other processes (a refined map's shard), which must never hang the suite.
pub fn ran_within(c: &mut std::process::Command, secs: u64) -> Ran {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fre runs");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "fre ran past {secs} s and was killed; stderr: {}",
                err.join().unwrap()
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    Ran {
        code: status.code(),
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// Every file under `dir` (symlinks as their target's text, not followed into folders) with
/// its bytes: a snapshot two states of a folder are compared by.
pub fn snapshot(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            let meta = std::fs::symlink_metadata(&path).unwrap();
            if meta.file_type().is_symlink() {
                let to = std::fs::read_link(&path).unwrap();
                out.insert(path, format!("-> {}", to.display()).into_bytes());
            } else if meta.is_dir() {
                out.insert(path.clone(), b"<dir>".to_vec());
                stack.push(path);
            } else {
                out.insert(path.clone(), std::fs::read(&path).unwrap_or_default());
            }
        }
    }
    out
}

/// Every product of a sweep folder by name; `summary.json` without its timings (the merged
/// summary's run time is the shards' compute time).
pub fn products(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            let o = v.as_object_mut().unwrap();
            for k in ["seconds", "instances_per_second"] {
                assert!(o.remove(k).is_some(), "summary.json has {k}");
            }
            let p = o["provenance"].as_object_mut().unwrap();
            p.remove("started_utc");
            p.remove("finished_utc");
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        out.insert(name, bytes);
    }
    out
}

/// The names in `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The results folder `dir` holds exactly the files its `summary.json` lists in `files` (and
/// the folder's own list of what fre wrote, `store::output_dir::MANIFEST`), and each is a
/// product of the registry (`report::products::registry::Product`): the registry test, called on the
/// folder of every command that writes products.
pub fn assert_products_listed(dir: &Path) {
    assert_products_listed_beside(dir, &[], &[]);
}

/// [`assert_products_listed`], with `others` beside the products (files another tool put in
/// the folder), and the listed files of `absent` allowed to be missing (those a repository
/// leaves out).
pub fn assert_products_listed_beside(dir: &Path, others: &[&str], absent: &[String]) {
    use fre::report::products::registry::Product;
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let listed: std::collections::BTreeSet<String> = summary["files"]
        .as_array()
        .unwrap_or_else(|| panic!("{}: summary.json has no files", dir.display()))
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    let present: std::collections::BTreeSet<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.file_name().into_string().unwrap())
        .filter(|n| n != fre::store::output_dir::MANIFEST && !others.contains(&n.as_str()))
        .collect();
    let listed: std::collections::BTreeSet<String> = listed
        .into_iter()
        .filter(|f| present.contains(f) || !absent.contains(f))
        .collect();
    assert_eq!(listed, present, "{}: summary.json's files", dir.display());
    for f in &present {
        let p = Product::of_file(f)
            .unwrap_or_else(|| panic!("{}: {f} is no product of the registry", dir.display()));
        // A figure is both its files, always (unless the repository leaves one out).
        for g in p.files() {
            assert!(
                present.contains(&g) || absent.contains(&g),
                "{}: {f} without {g}",
                dir.display()
            );
        }
    }
}
