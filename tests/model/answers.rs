//! The answers a designer acts on: feasible fronts and knees, the robust design across
//! operating conditions, settled regimes, boundaries on their own predicates, and the metrics
//! that mean what they say (issue: "Answers a designer can trust").

use crate::common;

use common::{baseline, repo_path, scenario};
use fre::analysis::pareto::{knee, pareto_front, Effort, FrontPoint};
use fre::analysis::robust::dominates;
use fre::backend::Backend as Engine;
use fre::cpu::{run_ensemble, simulate_traced};
use fre::explore::study::run_study;
use fre::explore::sweep::Sweep;
use fre::model::{analytic, predicates, Params, Precision, Regime, RegimeThresholds};

const F64: Engine = Engine::Cpu(Precision::F64);

/// The shipped sweep scenarios (every scenarios/*.json with a `sweep` section).
fn shipped_sweeps() -> Vec<(String, fre::model::Scenario)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(repo_path("scenarios")).unwrap() {
        let path = entry.unwrap().path();
        let rel = format!("scenarios/{}", path.file_name().unwrap().to_string_lossy());
        if path.extension().is_some_and(|e| e == "json") {
            if let Ok(sc) = fre::explore::load_scenario(&path, &[]) {
                if sc.sweep.is_some() {
                    out.push((rel, sc));
                }
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn every_committed_front_point_and_knee_is_feasible() {
    let sweeps = shipped_sweeps();
    assert!(sweeps.len() >= 5, "{} shipped sweeps", sweeps.len());
    for (rel, sc) in &sweeps {
        let sweep = Sweep::from_scenario(sc).unwrap();
        let dir = repo_path("results").join(&sc.name);
        let csv = std::fs::read_to_string(dir.join("pareto.csv"))
            .unwrap_or_else(|e| panic!("{rel}: committed pareto.csv: {e}"));
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (regime_col, knee_col) = (col("regime"), col("knee"));
        let mut knees = 0;
        for line in lines {
            let cells: Vec<&str> = line.split(',').collect();
            let regime = Regime::from_name(cells[regime_col]).unwrap();
            assert!(
                sweep.is_feasible(regime),
                "{rel}: front point {line} is {regime}"
            );
            knees += (cells[knee_col] == "1") as usize;
        }
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        match summary["knee"].as_object() {
            Some(k) => {
                assert_eq!(knees, 1, "{rel}: one knee row");
                let regime = Regime::from_name(k["regime"].as_str().unwrap()).unwrap();
                assert!(sweep.is_feasible(regime), "{rel}: knee is {regime}");
            }
            None => {
                assert_eq!(knees, 0, "{rel}");
                assert!(summary["no_knee"].as_str().unwrap().contains("no knee"));
            }
        }
    }
}

#[test]
fn the_fresh_knees_of_the_paper_grids_are_feasible() {
    for rel in ["scenarios/gains.json", "scenarios/load_sweep.json"] {
        let sc = scenario(rel);
        let sweep = Sweep::from_scenario(&sc).unwrap();
        let slice = vec![0; sweep.axes.len()];
        let study = run_study(&sweep, &sc.regimes, &F64, &slice, |_| Ok(())).unwrap();
        for p in &study.outcome.front {
            assert!(sweep.is_feasible(study.outcome.regimes[p.index]), "{rel}");
        }
        if let Some(k) = study.knee {
            let r = study.outcome.regimes[k.index];
            assert!(
                sweep.is_feasible(r),
                "{rel}: knee {}",
                sweep.describe(k.index)
            );
        } else {
            assert_eq!(study.feasible_runs, 0, "{rel}: feasible runs but no knee");
        }
    }
}

#[test]
fn a_sweep_with_no_feasible_run_writes_no_knee_and_says_why() {
    let work = common::scratch("answers", "no-feasible");
    let out = work.join("out");
    let output = common::fre_command(&work)
        .args([
            "sweep",
            repo_path("tests/scenarios/tiny_gains.json")
                .to_str()
                .unwrap(),
        ])
        .args([
            "--feasible",
            "invalid",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("no knee: none of the 4 runs is feasible (feasible regimes: invalid)"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["knee"].is_null());
    assert!(summary["no_knee"]
        .as_str()
        .unwrap()
        .contains("none of the 4 runs"));
    let pareto = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    assert_eq!(pareto.lines().count(), 1, "header only: {pareto}");
    // The unfiltered front still exists, for comparison.
    assert!(summary["knee_unfiltered"].is_object());
    for f in ["pareto.png", "pareto.svg", "regimes.png", "regimes.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

/// The small design × condition sweep of the robust tests.
fn robust_sweep() -> (fre::model::Scenario, Sweep) {
    let sc = scenario("tests/scenarios/robust_small.json");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    (sc, sweep)
}

#[test]
fn the_robust_front_equals_a_brute_force_recomputation_from_the_records() {
    let (sc, sweep) = robust_sweep();
    let slice = vec![0; sweep.axes.len()];
    let study = run_study(&sweep, &sc.regimes, &F64, &slice, |_| Ok(())).unwrap();
    let robust = study.robust.as_ref().expect("conditions are swept");
    // The records again, on their own: every grid point through the ensemble.
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let records = run_ensemble(&params, Precision::F64);
    let feasible: Vec<bool> = records
        .iter()
        .zip(&params)
        .map(|(r, p)| sweep.is_feasible(predicates(r, p, &sc.regimes).regime()))
        .collect();
    let t_source = sweep.axis_of("t_source").unwrap();
    let tau0 = sweep.axis_of("tau0").unwrap();
    let condition_key = |i: usize| {
        let v = sweep.values(i);
        (v[t_source].to_bits(), v[tau0].to_bits())
    };
    let design_key = |i: usize| {
        let v = sweep.values(i);
        (
            v[sweep.axis_of("kp").unwrap()].to_bits(),
            v[sweep.axis_of("kd").unwrap()].to_bits(),
        )
    };
    let mut envelope = std::collections::BTreeSet::new();
    for i in (0..sweep.len()).filter(|&i| feasible[i]) {
        envelope.insert(condition_key(i));
    }
    assert!(!envelope.is_empty(), "some condition has a feasible design");
    assert!(feasible.iter().any(|f| !f), "some cell is infeasible");
    assert_eq!(robust.envelope, envelope.len());
    // Brute-force scores per design.
    let mut designs: std::collections::BTreeMap<(u64, u64), (usize, f64, f64)> = Default::default();
    for i in (0..sweep.len()).filter(|&i| feasible[i]) {
        let e = designs
            .entry(design_key(i))
            .or_insert((0, f64::NEG_INFINITY, 0.0));
        e.0 += 1;
        e.1 = e.1.max(records[i].eps_omega);
        e.2 += records[i].e_em;
    }
    assert_eq!(robust.scores.len(), designs.len());
    for s in &robust.scores {
        let i = sweep.cell_index(s.design, 0);
        let (n, worst, sum) = designs[&design_key(i)];
        assert_eq!(s.feasible_conditions, n);
        assert_eq!(s.share, n as f64 / envelope.len() as f64);
        assert_eq!(s.worst_eps_omega, worst);
        assert!((s.mean_effort - sum / n as f64).abs() <= 1e-12 * sum.abs());
    }
    // The front: exactly the scores no other score dominates.
    let mut front: Vec<usize> = robust
        .front
        .iter()
        .map(|&k| robust.scores[k].design)
        .collect();
    front.sort_unstable();
    let mut brute: Vec<usize> = robust
        .scores
        .iter()
        .filter(|a| !robust.scores.iter().any(|b| dominates(b, a)))
        .map(|a| a.design)
        .collect();
    brute.sort_unstable();
    assert_eq!(front, brute);
    // The robust knee lies within the share tolerance of the best share, on the front.
    let k = robust.knee_score().expect("a robust knee");
    assert!(k.share >= robust.best_share - robust.share_tolerance);
    assert!(front.contains(&k.design) || robust.scores.iter().any(|o| o.share > k.share));
    // Its cost against each condition's own knee, from the records: over the conditions with
    // a knee where the robust knee is feasible.
    let cost = robust.knee_cost.expect("a knee has a cost");
    let (mut n, mut same, mut de, mut deps, mut worst) = (0, 0, 0.0, 0.0, f64::NEG_INFINITY);
    for c in &robust.per_condition {
        let i = sweep.cell_index(k.design, c.condition);
        let Some(best) = c.knee else { continue };
        if !feasible[i] {
            continue;
        }
        n += 1;
        same += (best.index == i) as usize;
        de += records[i].e_em - records[best.index].e_em;
        let e = records[i].eps_omega - records[best.index].eps_omega;
        deps += e;
        worst = worst.max(e);
    }
    assert!(
        n > 1 && same < n,
        "a knee that differs somewhere: {n} conditions, {same} same"
    );
    assert_eq!(cost.conditions, n);
    assert_eq!(cost.same_design, same);
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
    assert!(near(cost.mean_extra_effort, de / n as f64), "{cost:?}");
    assert!(near(cost.mean_extra_eps_omega, deps / n as f64), "{cost:?}");
    assert!(near(cost.max_extra_eps_omega, worst), "{cost:?}");
}

#[test]
fn each_per_condition_knee_is_the_knee_of_that_conditions_own_sweep() {
    let (sc, sweep) = robust_sweep();
    let slice = vec![0; sweep.axes.len()];
    let study = run_study(&sweep, &sc.regimes, &F64, &slice, |_| Ok(())).unwrap();
    let robust = study.robust.as_ref().unwrap();
    let design = sweep.design_axes();
    let mut compared = 0;
    for c in &robust.per_condition {
        // The condition's own sweep: the design axes alone, the conditions set in the base.
        let mut base = sweep.base.clone();
        let values = sweep.values(sweep.cell_index(0, c.condition));
        for &k in &sweep.conditions {
            base.set_numeric(&sweep.axes[k].param, values[k]).unwrap();
        }
        let own = Sweep {
            feasible: sweep.feasible.clone(),
            ..Sweep::new(
                base,
                design.iter().map(|&k| sweep.axes[k].clone()).collect(),
            )
        };
        let own_study = run_study(
            &own,
            &sc.regimes,
            &F64,
            &vec![0; own.axes.len()],
            |_| Ok(()),
        )
        .unwrap();
        match (c.knee, own_study.knee) {
            (Some(a), Some(b)) => {
                let va: Vec<f64> = design.iter().map(|&k| sweep.values(a.index)[k]).collect();
                assert_eq!(va, own.values(b.index), "condition {}", c.condition);
                assert_eq!((a.effort, a.eps_omega), (b.effort, b.eps_omega));
                compared += 1;
            }
            (None, None) => {}
            (a, b) => panic!("condition {}: {a:?} vs its own sweep's {b:?}", c.condition),
        }
    }
    assert!(compared >= 1, "at least one condition has a knee");
}

#[test]
fn a_run_still_creeping_at_the_horizon_is_transient_and_settles_when_run_longer() {
    let th = RegimeThresholds::default();
    // The baseline seen after 3 s is still spinning up.
    let short = Params {
        t_end: 3.0,
        ..baseline()
    };
    let long = Params {
        t_end: 30.0,
        ..baseline()
    };
    let records = run_ensemble(&[short.clone(), long.clone()], Precision::F64);
    let (ps, pl) = (
        predicates(&records[0], &short, &th),
        predicates(&records[1], &long, &th),
    );
    println!(
        "3 s: slope {:.3} rad/s², {:?}; 30 s: slope {:.4} rad/s², {:?}",
        records[0].omega_slope, ps, records[1].omega_slope, pl
    );
    assert!(ps.transient, "{ps:?}");
    assert_eq!(ps.regime(), Regime::Transient);
    assert!(!pl.transient, "{pl:?}");
    assert_eq!(pl.regime(), Regime::Steady);
}

#[test]
fn boundaries_lie_between_cells_whose_own_predicate_differs() {
    let sc = scenario("tests/scenarios/boundary_map.json");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let slice = vec![0; sweep.axes.len()];
    let study = run_study(&sweep, &sc.regimes, &F64, &slice, |_| Ok(())).unwrap();
    let ts = sweep.axis_of("t_source").unwrap();
    let tau = sweep.axis_of("tau0").unwrap();
    let preds = &study.outcome.predicates;
    let b = &study.boundaries;
    type Holds = fn(&fre::model::Predicates) -> bool;
    let cases: [(
        &str,
        &fre::explore::boundaries::Boundary,
        usize,
        usize,
        Holds,
    ); 3] = [
        ("stall", &b.stall, tau, ts, |p| p.stalled),
        ("underspeed", &b.underspeed, tau, ts, |p| p.below_band),
        ("collapse", &b.collapse, ts, tau, |p| p.collapsed),
    ];
    for (name, boundary, along, across, holds) in cases {
        assert!(!boundary.points.is_empty(), "{name}: crossings in the map");
        for col in 0..sweep.axes[across].values.len() {
            let x = sweep.axes[across].values[col];
            let flags: Vec<bool> = (0..sweep.axes[along].values.len())
                .map(|j| {
                    let mut idx = vec![0; 2];
                    idx[along] = j;
                    idx[across] = col;
                    holds(&preds[sweep.index_of(&idx)])
                })
                .collect();
            let changes = flags.windows(2).filter(|w| w[0] != w[1]).count();
            let points: Vec<_> = boundary
                .points
                .iter()
                .filter(|p| p.across == Some(x))
                .collect();
            // Every crossing of the column is reported, not only the first.
            assert_eq!(points.len(), changes, "{name} at {x}: {flags:?}");
            for (k, p) in points.iter().enumerate() {
                assert_eq!(p.crossing, k);
                assert_eq!(p.crossings, changes);
                let j = sweep.axes[along]
                    .values
                    .iter()
                    .position(|&v| v == p.grid_lo)
                    .unwrap();
                assert_eq!(sweep.axes[along].values[j + 1], p.grid_hi);
                assert_ne!(
                    flags[j],
                    flags[j + 1],
                    "{name} at {x}: cells {j}, {}",
                    j + 1
                );
                assert_eq!(p.entering, flags[j + 1]);
                assert!(p.grid_lo <= p.refined_lo && p.refined_hi <= p.grid_hi);
                assert_eq!(p.refined, 0.5 * (p.refined_lo + p.refined_hi));
                // The refined ends have the predicate of their sides.
                let side = |v: f64| {
                    let mut values = sweep.values(sweep.index_of(&{
                        let mut idx = vec![0; 2];
                        idx[across] = col;
                        idx
                    }));
                    values[along] = v;
                    let p = sweep.with_values(&values);
                    holds(&predicates(
                        &run_ensemble(std::slice::from_ref(&p), Precision::F64)[0],
                        &p,
                        &sc.regimes,
                    ))
                };
                assert_eq!(side(p.refined_lo), flags[j], "{name} at {x}");
                assert_eq!(side(p.refined_hi), flags[j + 1], "{name} at {x}");
            }
        }
        // The analytic counterpart, one per column, from the paper's closed form at the column.
        type Closed = fn(&Params) -> f64;
        let closed: Closed = match name {
            "stall" => analytic::stall_load,
            "underspeed" => analytic::steady_state_load,
            _ => analytic::collapse_source_temperature,
        };
        assert_eq!(boundary.analytic.len(), sweep.axes[across].values.len());
        for a in &boundary.analytic {
            let mut values = sweep.values(0);
            values[across] = a.across.unwrap();
            let want = closed(&sweep.with_values(&values));
            assert!(
                (a.value - want).abs() <= 1e-9 * want.abs(),
                "{name}: {a:?} vs {want}"
            );
        }
        for p in &boundary.points {
            let mut values = sweep.values(0);
            values[across] = p.across.unwrap();
            assert_eq!(p.analytic, closed(&sweep.with_values(&values)), "{name}");
        }
        // First crossings: one per column that crosses; extra crossings flagged where a column
        // crosses more than once.
        let first: Vec<_> = boundary.first_crossings().collect();
        assert!(first.iter().all(|p| p.crossing == 0));
        let columns: std::collections::BTreeSet<u64> = boundary
            .points
            .iter()
            .map(|p| p.across.unwrap().to_bits())
            .collect();
        assert_eq!(first.len(), columns.len(), "{name}");
        assert_eq!(
            boundary.has_extra_crossings(),
            boundary.points.iter().any(|p| p.crossings > 1),
            "{name}"
        );
    }
    // The products' view: names in file order, tolerances and the refinement's cost.
    let names: Vec<&str> = b.each().iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        ["stall_tau0", "underspeed_tau0", "collapse_t_source"]
    );
    for ((_, got), want) in b.each().iter().zip([&b.stall, &b.underspeed, &b.collapse]) {
        assert!(std::ptr::eq(*got, want));
    }
    assert!(!b.is_empty());
    assert!(fre::explore::boundaries::Boundaries::default().is_empty());
    assert_eq!(b.tolerance_tau0, sweep.tolerance("tau0"));
    assert_eq!(b.tolerance_t_source, sweep.tolerance("t_source"));
    // Each batch bisects every open bracket once: at least one run per batch, at most all.
    let brackets: usize = [&b.stall, &b.underspeed, &b.collapse]
        .iter()
        .map(|x| x.points.len())
        .sum();
    assert!(b.refinement_batches > 0, "{b:?}");
    assert!(b.refinement_runs >= b.refinement_batches, "{b:?}");
    assert!(
        b.refinement_runs <= b.refinement_batches * brackets,
        "{b:?}"
    );
}

#[test]
fn the_final_walls_are_the_end_state_and_the_trace_ends_at_t_end() {
    let p = Params {
        t_end: 2.0,
        ..baseline()
    };
    let reference = run_ensemble(std::slice::from_ref(&p), Precision::F64).remove(0);
    for every in [1, 7, 1000, 1999, 5000] {
        let trace = simulate_traced(&p, Precision::F64, every);
        let last = trace.samples.last().unwrap();
        assert!(
            (last.t - p.t_end).abs() < 1e-9,
            "every {every}: last row at {}",
            last.t
        );
        let lo = last.t_wall.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = last
            .t_wall
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            (lo, hi),
            (reference.t_wall_final_min, reference.t_wall_final_max)
        );
        assert_eq!(last.omega, reference.omega_final);
        assert_eq!(last.t_core, reference.t_core_final);
        assert_eq!(
            trace.record, reference,
            "every {every}: the record does not depend on it"
        );
    }
    // Through the binary: summary.json's final walls are the record's, for a coarse trace.
    let work = common::scratch("answers", "final-walls");
    let out = work.join("out");
    let status = common::fre_command(&work)
        .args([
            "run",
            "--backend",
            "cpu",
            "--set",
            "t_end=2",
            "--trace-every",
            "1000",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["metrics"]["t_wall_final_min"].as_f64().unwrap(),
        reference.t_wall_final_min
    );
    assert_eq!(
        summary["metrics"]["t_wall_final_max"].as_f64().unwrap(),
        reference.t_wall_final_max
    );
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let last_t: f64 = trace
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last_t - 2.0).abs() < 1e-9, "{last_t}");
}

#[test]
fn the_settled_efficiency_stays_within_0_and_1_where_eq_37_does_not() {
    let sc = scenario("scenarios/load_sweep.json");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let records = run_ensemble(&params, Precision::F64);
    for (r, p) in records.iter().zip(&params) {
        let eta = r.eta_settled();
        // The denominator is E_load + E_fr by (34), exactly so away from ω-clamp steps.
        if r.omega_clamp_steps == 0 && r.e_input_fq - (r.ke_end - r.ke_fq_start) > 0.0 {
            assert!(
                (0.0..=1.0 + 1e-9).contains(&eta),
                "tau0 = {}: {eta}",
                p.tau0
            );
        }
    }
}

#[test]
fn the_late_speed_deviation_is_the_max_over_the_trace_from_5t_8() {
    let p = baseline();
    let trace = simulate_traced(&p, Precision::F64, 1);
    let from = fre::model::coefficients::window_start(p.n_steps(), 5, 8) as f64 * p.dt;
    let by_trace = trace
        .samples
        .iter()
        .filter(|s| s.t >= from - 1e-12)
        .map(|s| (s.omega - p.omega_target).abs())
        .fold(0.0, f64::max);
    assert_eq!(trace.record.late_speed_dev_max, by_trace);
}

#[test]
fn a_collapsed_and_stalled_run_is_classified_by_the_documented_priority() {
    let p = baseline();
    let th = RegimeThresholds::default();
    let mut r = run_ensemble(std::slice::from_ref(&p), Precision::F64).remove(0);
    // Stalled (largest ω below the stall fraction) and collapsed (walls at t_min) at once.
    r.omega_max = 0.0;
    r.omega_min = 0.0;
    r.omega_mean = 0.0;
    r.t_wall_mean = p.t_min;
    let pr = predicates(&r, &p, &th);
    assert!(pr.stalled && pr.collapsed, "{pr:?}");
    assert_eq!(pr.regime(), Regime::ThermalCollapse);
    // Each predicate alone names its own regime; together the earlier one wins.
    let order = [
        Regime::ThermalCollapse,
        Regime::Stall,
        Regime::Transient,
        Regime::Oscillatory,
        Regime::Overspeed,
        Regime::Underspeed,
    ];
    let set = |k: usize, on: bool, q: &mut fre::model::Predicates| match k {
        0 => q.collapsed = on,
        1 => q.stalled = on,
        2 => q.transient = on,
        3 => q.oscillating = on,
        4 => q.above_band = on,
        _ => q.below_band = on,
    };
    for a in 0..order.len() {
        for b in a..order.len() {
            let mut q = fre::model::Predicates::default();
            set(a, true, &mut q);
            set(b, true, &mut q);
            assert_eq!(q.regime(), order[a], "{q:?}");
        }
    }
    let invalid = fre::model::Predicates {
        non_finite: true,
        collapsed: true,
        ..Default::default()
    };
    assert_eq!(invalid.regime(), Regime::Invalid);
    assert_eq!(fre::model::Predicates::default().regime(), Regime::Steady);
}

#[test]
fn the_feasible_knee_of_a_grid_is_the_knee_of_its_feasible_records() {
    let sc = scenario("scenarios/gains.json");
    let sweep = Sweep::from_scenario(&sc).unwrap();
    let study = run_study(&sweep, &sc.regimes, &F64, &[0, 0], |_| Ok(())).unwrap();
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let records = run_ensemble(&params, Precision::F64);
    let feasible: Vec<FrontPoint> = FrontPoint::of_records(&records, 0, Effort::Energy)
        .into_iter()
        .filter(|q| {
            sweep.is_feasible(predicates(&records[q.index], &params[q.index], &sc.regimes).regime())
        })
        .collect();
    assert_eq!(study.knee, knee(&pareto_front(&feasible)));
    assert_eq!(study.feasible_runs, feasible.len());
}
