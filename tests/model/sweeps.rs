//! Sweeps on the model: boundaries refined by bisection, a corner grid of the regime map, and
//! a four-axis grid run on every backend.

use crate::common;

use common::{gpu, scenario, Backend};
use fre::backend::Backend as Engine;
use fre::explore::boundaries::find_boundaries;
use fre::explore::outcome::SweepOutcome;
use fre::explore::run::run_sweep;
use fre::explore::sweep::Sweep;
use fre::model::{predicates, Precision, Regime};

fn engine(b: Backend) -> Engine {
    match b {
        Backend::CpuF64 => Engine::Cpu(Precision::F64),
        Backend::CpuF32 => Engine::Cpu(Precision::F32),
        Backend::Gpu => Engine::Gpu(Box::new(
            fre::gpu::GpuBackend::new(&Default::default()).expect("adapter"),
        )),
    }
}

fn outcome_of(
    sweep: &Sweep,
    thresholds: &fre::model::RegimeThresholds,
    e: &Engine,
) -> SweepOutcome {
    run_sweep(sweep, thresholds, e, |_| Ok(())).unwrap()
}

fn regimes_of(sweep: &Sweep, thresholds: &fre::model::RegimeThresholds, e: &Engine) -> Vec<Regime> {
    outcome_of(sweep, thresholds, e).regimes
}

for_each_backend!(
    the_refined_stall_boundary_lies_between_its_cells_and_splits_the_predicate,
    |b: Backend| {
        let sc = scenario("scenarios/load_sweep.json");
        let sweep = Sweep::from_scenario(&sc).unwrap();
        let e = engine(b);
        let outcome = outcome_of(&sweep, &sc.regimes, &e);
        let bounds = find_boundaries(&sweep, &outcome.predicates, &sc.regimes, &e, &[0]).unwrap();
        assert_eq!(
            bounds.stall.points.len(),
            1,
            "one stall crossing along tau0"
        );
        let p = &bounds.stall.points[0];
        assert!(p.entering, "stalled above the boundary");
        println!(
            "{b:?}: stall between {} and {} N m, refined {:.4} (analytic {:.3})",
            p.grid_lo, p.grid_hi, p.refined, p.analytic
        );
        assert!(p.grid_lo < p.refined && p.refined < p.grid_hi);
        assert!(p.refined_hi - p.refined_lo <= sweep.tolerance("tau0"));
        // A run just on each side has the predicate on its side.
        let sides: Vec<_> = [p.refined_lo, p.refined_hi]
            .iter()
            .map(|&tau0| sweep.with_values(&[tau0]))
            .collect();
        let records = b.run(&sides);
        assert!(!predicates(&records[0], &sides[0], &sc.regimes).stalled);
        assert!(predicates(&records[1], &sides[1], &sc.regimes).stalled);
    }
);

for_each_backend!(
    corners_of_the_regime_map_land_where_they_must,
    |b: Backend| {
        let sc = scenario("tests/scenarios/corner_grid.json");
        let sweep = Sweep::from_scenario(&sc).unwrap();
        let regimes = regimes_of(&sweep, &sc.regimes, &engine(b));
        let at = |ts: usize, tau: usize| regimes[sweep.index_of(&[ts, tau])];
        for ts in 0..3 {
            println!(
                "{b:?}: t_source = {}: {:?}",
                sweep.axes[0].values[ts],
                (0..3).map(|t| at(ts, t).name()).collect::<Vec<_>>()
            );
        }
        // Cold source and heavy load: collapse or stall. Hot and light: steady or overspeed.
        assert!(
            matches!(at(0, 2), Regime::ThermalCollapse | Regime::Stall),
            "{}",
            at(0, 2)
        );
        assert!(
            matches!(at(2, 0), Regime::Steady | Regime::Overspeed),
            "{}",
            at(2, 0)
        );
        // The hot source at a load beyond every stall condition (25 N m) stalls; the cold one collapses.
        assert_eq!(at(2, 2), Regime::Stall);
        assert_eq!(at(0, 0), Regime::ThermalCollapse);
    }
);

/// Whether a regime differing between backends at grid point `i` is a boundary case: the
/// reference grid has the other regime at `i`'s neighbour along some axis.
fn next_to(sweep: &Sweep, reference: &[Regime], i: usize, other: Regime) -> bool {
    let idx = sweep.indices(i);
    (0..idx.len()).any(|k| {
        [-1i64, 1].iter().any(|d| {
            let j = idx[k] as i64 + d;
            if j < 0 || j >= sweep.axes[k].values.len() as i64 {
                return false;
            }
            let mut n = idx.clone();
            n[k] = j as usize;
            reference[sweep.index_of(&n)] == other
        })
    })
}

#[test]
fn four_axis_grid_gives_the_same_regimes_on_every_backend() {
    let sc = scenario("tests/scenarios/four_axis.json");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let reference = regimes_of(&sweep, &sc.regimes, &Engine::Cpu(Precision::F64));
    let mut others = vec![(
        "cpu-f32",
        regimes_of(&sweep, &sc.regimes, &Engine::Cpu(Precision::F32)),
    )];
    if gpu().is_some() {
        others.push((
            "gpu",
            regimes_of(&sweep, &sc.regimes, &engine(Backend::Gpu)),
        ));
    }
    let count = |r: &[Regime], x: Regime| r.iter().filter(|&&y| y == x).count();
    for (name, regimes) in &others {
        for x in Regime::ALL {
            let (a, b) = (count(&reference, x), count(regimes, x));
            println!("{name}: {x}: cpu-f64 {a}, {name} {b}");
            assert!(
                a.abs_diff(b) as f64 <= 0.01 * sweep.len() as f64,
                "{x}: {a} vs {b} of {}",
                sweep.len()
            );
        }
        let differing: Vec<usize> = (0..sweep.len())
            .filter(|&i| regimes[i] != reference[i])
            .collect();
        println!(
            "{name}: {} of {} instances differ in regime",
            differing.len(),
            sweep.len()
        );
        for &i in &differing {
            assert!(
                next_to(&sweep, &reference, i, regimes[i]),
                "{name}: {} is {} here but {} on cpu-f64, and no neighbouring cell is {}",
                sweep.describe(i),
                regimes[i],
                reference[i],
                regimes[i]
            );
        }
    }
}

/// A sweep's `summary.json` without what a rerun may change: timings, when and where it ran
/// (start, finish, commit, SIMD path) and each decision stage's wall time.
fn stable(mut s: serde_json::Value) -> serde_json::Value {
    let o = s.as_object_mut().unwrap();
    o.remove("seconds");
    o.remove("instances_per_second");
    let p = o["provenance"].as_object_mut().unwrap();
    for k in ["started_utc", "finished_utc", "git_commit", "cpu_simd"] {
        p.remove(k);
    }
    if let Some(cost) = o.get_mut("decision").and_then(|d| d.get_mut("cost")) {
        for stage in cost.as_object_mut().unwrap().values_mut() {
            stage.as_object_mut().unwrap().remove("seconds");
        }
    }
    s
}

fn read_json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(
        &std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}

/// Runs `fre sweep scenarios/NAME.json` as `scripts/regenerate-results.sh` does, into a scratch
/// folder, and holds its summary to the committed `results/NAME/summary.json`.
fn matches_committed(name: &str) {
    let dir = common::scratch("sweeps", name);
    common::ran(
        common::fre_command(&common::repo_path(""))
            .args([
                "sweep",
                &format!("scenarios/{name}.json"),
                "--backend",
                "cpu",
                "--quiet",
            ])
            .arg("--out")
            .arg(dir.join("out")),
    )
    .ok();
    let fresh = stable(read_json(&dir.join("out/summary.json")));
    let committed = stable(read_json(&common::repo_path(&format!(
        "results/{name}/summary.json"
    ))));
    assert!(
        fresh == committed,
        "results/{name}/summary.json differs from a fresh run: regenerate it \
         (scripts/regenerate-results.sh)\nfresh: {fresh:#}"
    );
}

/// What the README and docs/ quote from the shipped sweeps (`fre readme`) is what their committed
/// summaries say, and those are what fresh runs give (the design space under CI only: its
/// decision runs for minutes).
#[test]
fn the_readme_quotes_the_committed_sweeps_and_they_match_fresh_runs() {
    let (paths, texts): (Vec<_>, Vec<_>) = common::documents().into_iter().unzip();
    let rendered =
        fre::report::text::readme_results::render(&texts, &common::repo_path("results")).unwrap();
    for ((path, now), want) in paths.iter().zip(&texts).zip(&rendered) {
        assert!(
            now == want,
            "{}: its sections are out of date: run `fre readme`",
            path.display()
        );
    }
    for name in [
        "gains",
        "source_sweep",
        "load_sweep",
        "regime_map",
        "governors",
    ] {
        matches_committed(name);
    }
}

#[test]
fn the_design_space_s_committed_decision_matches_a_fresh_run() {
    if std::env::var_os("CI").is_none() {
        eprintln!("skipped: the design space's fresh run takes minutes; CI runs it");
        return;
    }
    matches_committed("design_space");
}

/// The structure question is asked on the design space's own grid, conditions and actuator:
/// its first structure, the paper's P-D, is the grid's every gain pair (no design of its own),
/// and the others bring their own gains (integral action or a filtered derivative: parameters
/// the grid does not vary), run at the grid's conditions; the governor samples at 1 kHz.
#[test]
fn the_structure_question_is_asked_on_the_design_space_s_own_grid_and_conditions() {
    use fre_explore::decision::designs::Designs;
    let ds = Sweep::from_scenario(&scenario("scenarios/design_space.json")).unwrap();
    let spec = ds.decision.as_ref().unwrap();
    let set = Designs::of(&ds, &spec.structures);
    assert_eq!(set.grid, 17 * 15);
    assert_eq!(set.members[0], (0..set.grid).collect::<Vec<_>>());
    assert!(spec.structures.len() >= 4);
    for (st, members) in spec.structures.iter().zip(&set.members).skip(1) {
        assert!(
            !members.is_empty() && members.iter().all(|&d| d >= set.grid),
            "{}",
            st.name
        );
        for &d in members {
            let v = set.named(&ds, d);
            let (ki, tau) = (v.get("ki").unwrap(), v.get("kd_filter_tau").unwrap());
            assert!(ki > 0.0 || tau > 0.0, "{}: {}", st.name, v.describe());
        }
    }
    assert_eq!(ds.conditions.len(), 2);
    assert_eq!(ds.base.t_s, Some(0.001));
}
