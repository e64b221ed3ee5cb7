//! The design decision through the real binary: every score of `decision.csv` recomputed here,
//! by this file's own code, from the cells of `decision_cells.csv`; the recommendation and its
//! near-equivalents; margins against a bisection on a dense one-axis sweep of the same design;
//! the horizon (runs that have not settled are counted so, run longer, and doubling the maximum
//! leaves the answer as it is); the refinement past the grid's edge; and bad input.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{fre_command, ran, repo_path, scratch, Ran};

fn sweep(dir: &Path, scenario: &Path, extra: &[&str]) -> Ran {
    ran(fre_command(dir)
        .args(["sweep"])
        .arg(scenario)
        .args(["--backend", "cpu", "--quiet", "--out", "out"])
        .args(extra))
}

/// A CSV file as rows of named fields.
fn csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = split(lines.next().unwrap());
    lines
        .map(|l| header.iter().cloned().zip(split(l)).collect())
        .collect()
}

/// Splits a CSV line on commas outside quotes.
fn split(line: &str) -> Vec<String> {
    let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    out.push(field);
    out
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?} is not a number", row[key]))
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The decision's scores as this test computes them from the cells (the formulas of
/// `analysis::scores`'s docs, written again here): share, regret in P_ctrl and ε_ω, CVaR_0.9
/// of ε_ω, score (equal weights on the two regrets), per design in index order (the order
/// designs first appear in the cells: the grid's in grid order, then the structures' own).
fn recompute(
    cells: &[BTreeMap<String, String>],
    design_axes: &[&str],
    condition_axes: &[&str],
) -> Vec<[f64; 5]> {
    // Designs and conditions in mixed radix of their axes' sorted distinct values.
    let levels = |axis: &str| {
        let mut v: Vec<f64> = cells.iter().map(|r| num(r, axis)).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let index = |r: &BTreeMap<String, String>, axes: &[&str]| {
        axes.iter().fold(0, |acc, a| {
            let l = levels(a);
            acc * l.len() + l.iter().position(|&x| x == num(r, a)).unwrap()
        })
    };
    let count = |axes: &[&str]| axes.iter().map(|a| levels(a).len()).product::<usize>();
    let mut designs: Vec<Vec<u64>> = Vec::new();
    let design_of = |r: &BTreeMap<String, String>| -> Vec<u64> {
        design_axes.iter().map(|a| num(r, a).to_bits()).collect()
    };
    for r in cells {
        if !designs.contains(&design_of(r)) {
            designs.push(design_of(r));
        }
    }
    let (nd, nc) = (designs.len(), count(condition_axes));
    let mut grid = vec![vec![(false, f64::NAN, f64::NAN); nc]; nd];
    for r in cells {
        let d = designs.iter().position(|x| *x == design_of(r)).unwrap();
        grid[d][index(r, condition_axes)] = (
            r["meets"] == "1",
            num(r, "p_ctrl_W"),
            num(r, "eps_omega_rad_s"),
        );
    }
    let envelope: Vec<usize> = (0..nc).filter(|&c| (0..nd).any(|d| grid[d][c].0)).collect();
    let range = |c: usize, f: &dyn Fn(&(bool, f64, f64)) -> f64| {
        let v: Vec<f64> = (0..nd)
            .filter(|&d| grid[d][c].0)
            .map(|d| f(&grid[d][c]))
            .collect();
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let pen = envelope
        .iter()
        .map(|&c| range(c, &|x| x.2).1)
        .fold(0.0, f64::max);
    let norm = |x: f64, (lo, hi): (f64, f64)| if hi > lo { (x - lo) / (hi - lo) } else { 0.0 };
    (0..nd)
        .map(|d| {
            let n = envelope.len() as f64;
            let (mut meets, mut re, mut rw, mut eps) = (0.0, 0.0, 0.0, Vec::new());
            for &c in &envelope {
                let (m, e, w) = grid[d][c];
                if m {
                    meets += 1.0;
                    re += norm(e, range(c, &|x| x.1));
                    rw += norm(w, range(c, &|x| x.2));
                    eps.push(w);
                } else {
                    re += 1.0;
                    rw += 1.0;
                    eps.push(if w.is_nan() { pen } else { w.max(pen) });
                }
            }
            eps.sort_by(|a, b| b.total_cmp(a));
            let worst = ((0.1 * n).ceil() as usize).max(1);
            let cvar = eps.iter().take(worst).sum::<f64>() / worst as f64;
            [meets / n, re / n, rw / n, cvar, 0.5 * (re / n + rw / n)]
        })
        .collect()
}

/// Each row of `decision.csv` carries the scores recomputed here (`want`, in design order),
/// within 1e-12.
fn assert_scores_are(decision: &[BTreeMap<String, String>], want: &[[f64; 5]]) {
    for (row, w) in decision.iter().zip(want) {
        let got = [
            num(row, "share"),
            num(row, "regret_p_ctrl"),
            num(row, "regret_eps_omega"),
            num(row, "cvar_eps_omega_rad_s"),
            num(row, "score"),
        ];
        for (g, w) in got.iter().zip(w) {
            assert!(
                (g - w).abs() <= 1e-12,
                "design {}: {got:?} vs {w:?}",
                row["design"]
            );
        }
    }
}

#[test]
fn every_score_recomputed_from_the_cells_matches_decision_csv_and_names_the_answer() {
    let dir = scratch("decision", "scores");
    let scenario = repo_path("tests/scenarios/decision_small.json");
    sweep(&dir, &scenario, &[]).ok();
    let out = dir.join("out");
    let cells = csv(&out.join("decision_cells.csv"));
    // The decision read the sweep's own records here (horizon.max_s = t_end): its cells are
    // records.csv's.
    let records = csv(&out.join("records.csv"));
    assert_eq!(cells.len(), records.len());
    for (c, r) in cells.iter().zip(&records) {
        assert_eq!(num(c, "e_ctrl_J"), num(r, "e_em_J"));
        assert_eq!(num(c, "p_ctrl_W"), num(r, "p_em_w2_W"));
        assert_eq!(num(c, "eps_omega_rad_s"), num(r, "eps_omega_rad_s"));
        assert_eq!(c["meets"] == "1", r["regime"] == "steady");
    }
    let want = recompute(&cells, &["kp", "kd"], &["t_source", "tau0"]);
    let decision = csv(&out.join("decision.csv"));
    assert_eq!(decision.len(), want.len());
    assert_scores_are(&decision, &want);
    // The answer, from the scores: the least score among the designs within 0.1 of the best
    // share; the near-equivalents within 0.05 of it.
    let best_share = want.iter().map(|w| w[0]).fold(0.0, f64::max);
    let competing: Vec<usize> = (0..want.len())
        .filter(|&d| want[d][0] > 0.0 && want[d][0] >= best_share - 0.1)
        .collect();
    let best = competing
        .iter()
        .map(|&d| want[d][4])
        .fold(f64::INFINITY, f64::min);
    let role = |d: usize| decision[d]["answer"].as_str();
    for (d, w) in want.iter().enumerate() {
        let expected = if competing.contains(&d) && w[4] == best {
            "recommended"
        } else if competing.contains(&d) && w[4] <= best + 0.05 {
            "near_equivalent"
        } else {
            ""
        };
        assert_eq!(role(d), expected, "design {d}: {w:?}");
    }
    let s = json(&out.join("summary.json"));
    let rec = &s["decision"]["recommended"][0];
    let d = (0..want.len()).find(|&d| role(d) == "recommended").unwrap();
    assert_eq!(rec["design"], d);
    assert_eq!(rec["values"]["kp"], num(&decision[d], "kp"));
}

#[test]
fn margins_equal_a_bisection_on_a_dense_sweep_of_the_same_design() {
    let dir = scratch("decision", "margins");
    let scenario = repo_path("tests/scenarios/decision_small.json");
    sweep(&dir, &scenario, &[]).ok();
    let s = json(&dir.join("out/summary.json"));
    let rec = &s["decision"]["recommended"][0]["values"];
    let (kp, kd) = (rec["kp"].as_f64().unwrap(), rec["kd"].as_f64().unwrap());
    let margins = csv(&dir.join("out/margins.csv"));
    let tol = s["decision"]["margins"]["tolerance"]["tau0"]
        .as_f64()
        .unwrap();
    // Every underspeed onset of the recommendation that was bisected, against the boundary a
    // dense one-axis sweep of the same design at that source finds on `below_band`.
    let mut checked = 0;
    for m in margins.iter().filter(|m| {
        m["requirement"] == "underspeed"
            && num(m, "kp") == kp
            && num(m, "kd") == kd
            && !m["onset"].is_empty()
            && m["onset_lo"] != m["onset_hi"]
    }) {
        let t_source: f64 = m["at"].trim_start_matches("t_source = ").parse().unwrap();
        let dense = dir.join(format!("dense-{t_source}.json"));
        std::fs::write(
            &dense,
            format!(
                r#"{{"name": "dense", "extends": {:?}, "base": {{"t_core0": null, "t_end": 16.0,
                "kp": {kp}, "kd": {kd}, "t_source": {t_source}}},
                "sweep": {{"axes": [{{"param": "tau0", "linear": {{"from": 0.5, "to": 6.0, "step": 0.05}}}}],
                "boundary_tolerance": {{"tau0": {tol}}}}}}}"#,
                repo_path("scenarios/baseline.json")
            ),
        )
        .unwrap();
        let d = dir.join(format!("d{t_source}"));
        std::fs::create_dir_all(&d).unwrap();
        sweep(&d, &dense, &[]).ok();
        let b = json(&d.join("out/boundaries.json"));
        let onset = num(m, "onset");
        let first = b["underspeed"]["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["entering"] == true)
            .unwrap_or_else(|| panic!("the dense sweep at {t_source} °C finds no onset"));
        let dense_onset = first["refined"].as_f64().unwrap();
        assert!(
            (onset - dense_onset).abs() <= tol,
            "t_source {t_source}: margin onset {onset}, dense sweep {dense_onset}, tolerance {tol}"
        );
        checked += 1;
    }
    assert!(
        checked >= 1,
        "no bisected underspeed onset to check: {margins:?}"
    );
}

/// A scenario like `decision_small`, 8 s (not settled), the decision running cells to `max_s`.
fn horizon_scenario(dir: &Path, max_s: f64) -> std::path::PathBuf {
    let path = dir.join(format!("h{max_s}.json"));
    std::fs::write(
        &path,
        format!(
            r#"{{"name": "horizon", "extends": {:?}, "base": {{"t_core0": null, "t_end": 8.0}},
            "sweep": {{"axes": [{{"param": "kp", "values": [0.4, 0.8, 1.2]}},
                              {{"param": "kd", "values": [0.0, 0.2]}},
                              {{"param": "t_source", "values": [450, 550]}},
                              {{"param": "tau0", "values": [1.0, 2.5]}}],
            "conditions": ["t_source", "tau0"],
            "decision": {{"horizon": {{"max_s": {max_s}}}, "margins": false,
                         "confidence": {{"numerics": false}}}}}}}}"#,
            repo_path("scenarios/baseline.json")
        ),
    )
    .unwrap();
    path
}

#[test]
fn unsettled_runs_are_counted_so_run_longer_and_doubling_the_maximum_keeps_the_answer() {
    let dir = scratch("decision", "horizon");
    let mut answers = Vec::new();
    for max_s in [64.0, 128.0] {
        let d = dir.join(format!("m{max_s}"));
        std::fs::create_dir_all(&d).unwrap();
        sweep(&d, &horizon_scenario(&dir, max_s), &[]).ok();
        let s = json(&d.join("out/summary.json"));
        // The settled test, recomputed from records.csv: not transient, and the walls' drift
        // over the final window within 0.1 K/s.
        let records = csv(&d.join("out/records.csv"));
        let unsettled = records
            .iter()
            .filter(|r| {
                let drift = (num(r, "t_wall_final_mean_C") - num(r, "t_wall_mean_C")) / (8.0 / 8.0);
                r["transient"] == "1" || drift.abs() > 0.1
            })
            .count();
        assert!(unsettled > 0, "the 8 s grid has unsettled cells");
        let share = s["settled_share"].as_f64().unwrap();
        assert!(
            (share - (1.0 - unsettled as f64 / records.len() as f64)).abs() < 1e-12,
            "settled_share {share} counts the {unsettled} unsettled runs"
        );
        let h = &s["decision"]["confidence"]["horizon"];
        assert_eq!(h["unsettled_at_sweep_horizon"], unsettled);
        assert_eq!(h["unsettled_at_max"], 0, "{h}");
        assert_eq!(h["same_at_double_max"], true);
        // Each extended cell is a direct run of its own horizon: check one.
        let cells = csv(&d.join("out/decision_cells.csv"));
        let longest = cells
            .iter()
            .max_by(|a, b| num(a, "t_end_s").total_cmp(&num(b, "t_end_s")))
            .unwrap();
        assert!(num(longest, "t_end_s") > 8.0);
        let one = ran(fre_command(&d)
            .args(["run", "--backend", "cpu", "--out", "one"])
            .arg(horizon_scenario(&dir, max_s))
            .args(["--set", &format!("t_end={}", longest["t_end_s"])])
            .args(["--set", &format!("kp={}", longest["kp"])])
            .args(["--set", &format!("kd={}", longest["kd"])])
            .args(["--set", &format!("t_source={}", longest["t_source"])])
            .args(["--set", &format!("tau0={}", longest["tau0"])]))
        .ok();
        let _ = one;
        let r = json(&d.join("one/summary.json"));
        assert_eq!(
            r["record"]["eps_omega"].as_f64().unwrap(),
            num(longest, "eps_omega_rad_s")
        );
        // And every extended cell is judged at its own horizon: its `meets` is the steady
        // regime of the direct run at its `t_end_s` (the classifier's windows are fractions of
        // the horizon), through one `fre eval` of all of them.
        let extended: Vec<&BTreeMap<String, String>> =
            cells.iter().filter(|c| num(c, "t_end_s") > 8.0).collect();
        let mut points = String::from("kp,kd,t_source,tau0,t_end\n");
        for c in &extended {
            points.push_str(&format!(
                "{},{},{},{},{}\n",
                c["kp"], c["kd"], c["t_source"], c["tau0"], c["t_end_s"]
            ));
        }
        std::fs::write(d.join("extended.csv"), points).unwrap();
        ran(fre_command(&d)
            .args(["eval", "extended.csv", "--scenario"])
            .arg(horizon_scenario(&dir, max_s))
            .args(["--backend", "cpu", "--quiet", "--out", "eval"]))
        .ok();
        let direct = csv(&d.join("eval/records.csv"));
        assert_eq!(direct.len(), extended.len());
        for (c, r) in extended.iter().zip(&direct) {
            assert_eq!(c["meets"] == "1", r["regime"] == "steady", "{c:?} vs {r:?}");
        }
        // The grid's run continued its unsettled cells from 8 s (no step run twice): the
        // horizon stage's instance-steps are exactly each extended cell's steps past 8 s.
        let dt = s["provenance"]["params"]["dt"].as_f64().unwrap();
        let past: f64 = extended
            .iter()
            .map(|c| ((num(c, "t_end_s") - 8.0) / dt).round())
            .sum();
        let stage = &s["decision"]["cost"]["horizon"];
        assert_eq!(stage["instance_steps"].as_f64().unwrap(), past, "{stage}");
        if max_s == 64.0 {
            // Two shards merged give the decision no state to continue from: it runs those
            // cells again from the start, to the same cells and the same answer, at the cost of
            // the 8 s each again.
            for i in 0..2 {
                ran(fre_command(&d)
                    .args(["sweep"])
                    .arg(horizon_scenario(&dir, max_s))
                    .args(["--backend", "cpu", "--quiet", "--out", "shards"])
                    .args(["--shard", &format!("{i}/2")]))
                .ok();
            }
            ran(fre_command(&d).args([
                "merge",
                "shards",
                "--backend",
                "cpu",
                "--quiet",
                "--out",
                "merged",
            ]))
            .ok();
            for file in ["decision.csv", "decision_cells.csv"] {
                assert_eq!(
                    std::fs::read_to_string(d.join("merged").join(file)).unwrap(),
                    std::fs::read_to_string(d.join("out").join(file)).unwrap(),
                    "{file}"
                );
            }
            common::assert_products_listed(&d.join("out"));
            common::assert_products_listed(&d.join("merged"));
            let merged = json(&d.join("merged/summary.json"));
            let rerun = &merged["decision"]["cost"]["horizon"];
            assert_eq!(
                rerun["instance_steps"].as_f64().unwrap(),
                past + unsettled as f64 * (8.0 / dt).round(),
                "{rerun}"
            );
        }
        answers.push((
            s["decision"]["recommended"].clone(),
            s["decision"]["near_equivalent"]
                .as_array()
                .unwrap()
                .iter()
                .map(|e| e["design"].clone())
                .collect::<Vec<_>>(),
        ));
    }
    assert_eq!(
        answers[0], answers[1],
        "doubling the maximum changed the answer"
    );
}

#[test]
fn bad_decisions_are_named_and_an_empty_envelope_says_why() {
    let dir = scratch("decision", "bad");
    let write = |name: &str, decision: &str| {
        let path = dir.join(name);
        std::fs::write(
            &path,
            format!(
                r#"{{"name": "bad", "extends": {:?}, "base": {{"t_end": 1.0}},
                "sweep": {{"axes": [{{"param": "kp", "values": [0.4, 0.8]}},
                                  {{"param": "tau0", "values": [1.0, 2.0]}}],
                "conditions": ["tau0"], "decision": {decision}}}}}"#,
                repo_path("scenarios/baseline.json")
            ),
        )
        .unwrap();
        path
    };
    for (decision, needles) in [
        (
            r#"{"requirements": {"max": {"no_such_field": 1}}}"#,
            &[
                "decision.requirements.max.no_such_field",
                "not a record field",
            ][..],
        ),
        (
            r#"{"requirements": {"regimes": ["steadyish"]}}"#,
            &[
                "decision.requirements.regimes",
                "`steadyish` is not a regime",
            ][..],
        ),
        (
            r#"{"minimise": {"regret_of_everything": 1}}"#,
            &["decision.minimise.regret_of_everything", "not a score"][..],
        ),
        (
            r#"{"tolerance": {"share": 2}}"#,
            &["decision.tolerance.share"][..],
        ),
        (r#"{"surprise": 1}"#, &["decision", "surprise"][..]),
        // The energy regret is retired: it ranks how long a cell took to settle.
        (
            r#"{"minimise": {"regret_e_ctrl": 1}}"#,
            &[
                "decision.minimise.regret_e_ctrl",
                "regret_p_ctrl",
                "horizon",
            ][..],
        ),
    ] {
        sweep(&dir, &write("bad.json", decision), &[]).refused(needles);
        assert!(!dir.join("out").exists());
    }
    // Nobody can meet ε_ω ≤ 1e-9: no envelope, no recommendation, exit 0, the reason written.
    let r = sweep(
        &dir,
        &write(
            "empty.json",
            r#"{"requirements": {"max": {"eps_omega": 1e-9}}, "horizon": {"max_s": 1}}"#,
        ),
        &[],
    )
    .ok();
    assert!(
        r.stdout.contains("no design meets the requirements"),
        "{}",
        r.stdout
    );
    let s = json(&dir.join("out/summary.json"));
    assert!(s["decision"]["no_answer"]
        .as_str()
        .unwrap()
        .contains("no design meets the requirements"));
    assert_eq!(s["decision"]["recommended"], serde_json::json!([]));
    assert_eq!(s["decision"]["envelope"], 0);
}

#[test]
fn a_best_design_past_the_grid_s_edge_is_flagged_and_refined_to_an_interior_optimum() {
    let dir = scratch("decision", "edge");
    let scenario = repo_path("tests/scenarios/decision_edge.json");
    let r = sweep(&dir, &scenario, &[]).ok();
    assert!(
        r.stdout
            .contains("the recommendation at kp = 0.5, the last value of its axis"),
        "{}",
        r.stdout
    );
    let flagged = json(&dir.join("out/summary.json"))["decision"].clone();
    assert_eq!(flagged["recommended"][0]["values"]["kp"], 0.5);
    assert!(
        flagged["refinement"].is_null(),
        "no refinement unless asked"
    );
    let r = sweep(&dir, &scenario, &["--search"]).ok();
    let s = json(&dir.join("out/summary.json"));
    let refined = &s["decision"]["refinement"];
    assert_eq!(refined["from"]["kp"], 0.5);
    let to = refined["to"]["kp"].as_f64().unwrap();
    assert!(
        to > 0.5,
        "the search went past the top of the axis: {refined}\n{}",
        r.stdout
    );
    assert_eq!(refined["interior"], true, "{refined}");
    // No worse than the flagged design: the share no smaller, the score no larger.
    let (a, b) = (&refined["from_scores"], &refined["to_scores"]);
    assert!(b["share"].as_f64() >= a["share"].as_f64());
    assert!(b["score"].as_f64().unwrap() <= a["score"].as_f64().unwrap());
    assert_eq!(a["score"], flagged["recommended"][0]["score"]);
    // The refined design is off the grid: it has no grid index (null, not usize::MAX), the
    // design it started from has its own.
    assert!(b["design"].is_null(), "{b}");
    assert_eq!(a["design"], flagged["recommended"][0]["design"]);
}

/// A small decision of `axes` (JSON) over tau0 with `decision` (JSON), written to `dir`.
fn small_decision(
    dir: &Path,
    name: &str,
    axes: &str,
    decision: &str,
    extra: &str,
) -> std::path::PathBuf {
    let path = dir.join(format!("{name}.json"));
    std::fs::write(
        &path,
        format!(
            r#"{{"name": "{name}", "extends": {:?}, "base": {{"t_core0": null, "t_end": 4.0}},
            "sweep": {{"axes": {axes}, "conditions": ["tau0"], "decision": {decision}{extra}}}}}"#,
            repo_path("scenarios/baseline.json")
        ),
    )
    .unwrap();
    path
}

const SMALL_AXES: &str = r#"[{"param": "kp", "values": [0.4, 0.8, 1.2]},
    {"param": "kd", "values": [0.0, 0.2]},
    {"param": "tau0", "values": [1.0, 2.0, 3.0]}]"#;

/// Issue 35 item 7: weights 1e308 on two scores once gave NaN scores and a panic, and
/// different answers from 1:1; 5e-324 the same. The weights are normalised: any positive
/// scaling gives the same decision.csv bit for bit.
#[test]
fn weights_at_any_scale_give_the_same_answer_without_a_panic() {
    let mut outputs = Vec::new();
    for (name, w) in [
        ("one", "1"),
        ("huge", "1e308"),
        ("tiny", "5e-324"),
        ("three", "3"),
    ] {
        let dir = scratch("decision", &format!("weights_{name}"));
        let decision = format!(
            r#"{{"requirements": {{"regimes": ["steady", "underspeed", "transient"]}},
                "minimise": {{"regret_p_ctrl": {w}, "regret_eps_omega": {w}}},
                "horizon": {{"max_s": 4.0}}, "margins": false,
                "confidence": {{"numerics": false}}}}"#
        );
        let scenario = small_decision(&dir, name, SMALL_AXES, &decision, "");
        sweep(&dir, &scenario, &[]).ok();
        let text = std::fs::read_to_string(dir.join("out/decision.csv")).unwrap();
        assert!(!text.contains("NaN"), "{name}: {text}");
        assert!(text.contains("recommended"), "{name}: {text}");
        outputs.push((name, text));
    }
    for (name, text) in &outputs[1..] {
        assert_eq!(text, &outputs[0].1, "weights {name} against 1:1");
    }
}

/// Issue 35 item 7: a decision together with a per-instance horizon labelled cells with the
/// wrong horizon; it is refused, naming both.
#[test]
fn a_decision_with_a_per_instance_horizon_is_refused_naming_both() {
    let dir = scratch("decision", "with_horizon");
    for (decision, horizon) in [
        (
            r#"{"horizon": {"max_s": 8.0}}"#,
            r#"{"until": "settled", "min_s": 4.0, "max_s": 8.0}"#,
        ),
        (r#"{}"#, r#"{"until": "horizon", "max_s": 10.0}"#),
    ] {
        let extra = format!(r#", "horizon": {horizon}"#);
        let scenario = small_decision(&dir, "both", SMALL_AXES, decision, &extra);
        sweep(&dir, &scenario, &[]).refused(&[
            "horizon",
            "sweep.decision",
            "decision.horizon.max_s",
        ]);
        assert!(!dir.join("out").exists());
    }
}

/// Issue 35 item 7: duplicate values on a decision's axes made duplicate designs and
/// double-weighted conditions; they are refused naming the axis and the value, −0 and 0 as
/// one value.
#[test]
fn duplicate_values_on_a_decision_s_axes_are_refused_naming_the_axis_and_value() {
    let dir = scratch("decision", "duplicates");
    for (axes, axis, value) in [
        (
            r#"[{"param": "kp", "values": [0.6, 0.6, 0.9]}, {"param": "tau0", "values": [1.0, 2.0]}]"#,
            "`kp`",
            "0.6",
        ),
        (
            r#"[{"param": "kp", "values": [0.6, 0.9]}, {"param": "tau0", "values": [1.5, 1.5, 2.5]}]"#,
            "`tau0`",
            "1.5",
        ),
        (
            r#"[{"param": "kd", "values": [0.0, -0.0, 0.3]}, {"param": "tau0", "values": [1.0, 2.0]}]"#,
            "`kd`",
            "0",
        ),
    ] {
        let scenario = small_decision(&dir, "dup", axes, "{}", "");
        sweep(&dir, &scenario, &[]).refused(&[axis, value, "more than once"]);
        assert!(!dir.join("out").exists());
    }
}

/// Two designs that are the same machine (the derivative filter of a governor without a
/// derivative changes nothing) score the same: both are named, none is picked by a tie-break.
/// And a nearly straight front reports no distinct knee rather than a knee.
#[test]
fn tied_designs_are_both_named_and_a_flat_front_has_no_distinct_knee() {
    let dir = scratch("decision", "ties");
    let path = dir.join("ties.json");
    std::fs::write(
        &path,
        format!(
            r#"{{"name": "ties", "extends": {:?}, "base": {{"t_core0": null, "t_end": 8.0, "kd": 0.0}},
            "sweep": {{"axes": [{{"param": "kp", "values": [0.8, 1.2]}},
                              {{"param": "kd_filter_tau", "values": [0.0, 0.2]}},
                              {{"param": "t_source", "values": [500, 600]}},
                              {{"param": "tau0", "values": [1.0, 2.0]}}],
            "conditions": ["t_source", "tau0"],
            "decision": {{"horizon": {{"max_s": 8}}, "margins": false,
                         "confidence": {{"numerics": false}}}}}}}}"#,
            repo_path("scenarios/baseline.json")
        ),
    )
    .unwrap();
    let r = sweep(&dir, &path, &[]).ok();
    let s = json(&dir.join("out/summary.json"));
    let rec = s["decision"]["recommended"].as_array().unwrap();
    assert_eq!(rec.len(), 2, "{}", r.stdout);
    assert_eq!(rec[0]["values"]["kp"], rec[1]["values"]["kp"]);
    assert_ne!(
        rec[0]["values"]["kd_filter_tau"],
        rec[1]["values"]["kd_filter_tau"]
    );
    assert_eq!(rec[0]["score"], rec[1]["score"]);
    assert!(
        r.stdout
            .contains("** (recommended together: their scores tie"),
        "{}",
        r.stdout
    );
    // The paper's gain grid: its front is nearly straight.
    let g = scratch("decision", "gains");
    sweep(&g, &repo_path("scenarios/gains.json"), &[]).ok();
    let v = &json(&g.join("out/summary.json"))["knee_verdict"];
    assert_eq!(v["distinct"], false, "{v}");
    assert!(
        v["reason"]
            .as_str()
            .unwrap()
            .starts_with("no distinct knee"),
        "{v}"
    );
    assert!(v["distance"].as_f64().unwrap() < 0.1);
}

/// A structure with gains of its own (PI's `ki` on a Kp × Kd sweep): its designs run at every
/// condition, their cells direct runs, scored against one envelope and reference with the grid's
/// (every score recomputed from decision_cells.csv); the answer stays the grid's, and the best
/// structure is the one whose recommendation scores best.
#[test]
fn a_structure_with_gains_of_its_own_is_run_at_every_condition_and_scored_with_the_grid() {
    let dir = scratch("decision", "structures");
    let mut s = json(&repo_path("tests/scenarios/decision_small.json"));
    s["extends"] = repo_path("scenarios/baseline.json")
        .display()
        .to_string()
        .into();
    s["sweep"]["decision"]["structures"] = serde_json::json!({
        "P-D": { "ki": [0.0] },
        "PI": { "kd": [0.0], "ki": [0.25, 1.0] }
    });
    let scenario = dir.join("structures.json");
    std::fs::write(&scenario, s.to_string()).unwrap();
    sweep(&dir, &scenario, &[]).ok();
    let out = dir.join("out");
    let cells = csv(&out.join("decision_cells.csv"));
    // The grid's 8 designs × 12 conditions, then PI's 4 kp × 2 ki at each condition.
    assert_eq!(cells.len(), 96 + 8 * 12);
    let want = recompute(&cells, &["kp", "kd", "ki"], &["t_source", "tau0"]);
    let decision = csv(&out.join("decision.csv"));
    assert_eq!(decision.len(), 16);
    assert_scores_are(&decision, &want);
    for row in &decision[8..] {
        assert!(["0.25", "1"].contains(&row["ki"].as_str()), "{row:?}");
        assert_eq!(num(row, "kd"), 0.0);
        // The answer is the grid's: a design beyond it is never recommended in decision.csv.
        assert_eq!(row["answer"], "", "{row:?}");
    }
    // The structures' cells are direct runs: one of each ki, at its own horizon, through eval.
    let beyond: Vec<&BTreeMap<String, String>> = cells[96..].iter().step_by(13).collect();
    let mut points = String::from("kp,kd,ki,t_source,tau0\n");
    for c in &beyond {
        assert_eq!(num(c, "t_end_s"), 16.0);
        points.push_str(&format!(
            "{},{},{},{},{}\n",
            c["kp"], c["kd"], c["ki"], c["t_source"], c["tau0"]
        ));
    }
    std::fs::write(dir.join("points.csv"), points).unwrap();
    ran(fre_command(&dir)
        .args(["eval", "points.csv", "--scenario"])
        .arg(&scenario)
        .args(["--backend", "cpu", "--quiet", "--out", "eval"]))
    .ok();
    let records = csv(&dir.join("eval/records.csv"));
    assert_eq!(records.len(), beyond.len());
    for (c, r) in beyond.iter().zip(&records) {
        assert_eq!(num(c, "p_ctrl_W"), num(r, "p_em_w2_W"), "{c:?}");
        assert_eq!(
            num(c, "eps_omega_rad_s"),
            num(r, "eps_omega_rad_s"),
            "{c:?}"
        );
    }
    // Each structure's members and answer; the best structure is the one whose recommendation
    // has the best score among those within the share tolerance of the best share.
    let s = json(&out.join("summary.json"));
    let d = &s["decision"];
    assert_eq!(
        (d["designs"].as_u64(), d["grid_designs"].as_u64()),
        (Some(16), Some(8))
    );
    let st = d["structures"].as_array().unwrap();
    assert_eq!(st[0]["designs"], 8);
    assert_eq!(st[1]["designs"], 8);
    let best_of = |range: std::ops::Range<usize>| {
        let share = range.clone().map(|k| want[k][0]).fold(0.0, f64::max);
        range
            .filter(|&k| want[k][0] > 0.0 && want[k][0] >= share - 0.1)
            .min_by(|&a, &b| want[a][4].total_cmp(&want[b][4]))
    };
    let (pd, pi) = (best_of(0..8), best_of(8..16));
    assert_eq!(
        st[0]["recommended"][0]["design"].as_u64(),
        pd.map(|k| k as u64)
    );
    assert_eq!(
        st[1]["recommended"][0]["design"].as_u64(),
        pi.map(|k| k as u64)
    );
    assert_eq!(d["recommended"][0]["design"].as_u64(), pd.map(|k| k as u64));
    let (pd, pi) = (pd.unwrap(), pi.unwrap());
    let share = want[pd][0].max(want[pi][0]);
    let contenders: Vec<usize> = [pd, pi]
        .into_iter()
        .filter(|&k| want[k][0] >= share - 0.1)
        .collect();
    let best = contenders
        .iter()
        .copied()
        .min_by(|&a, &b| want[a][4].total_cmp(&want[b][4]))
        .unwrap();
    assert_eq!(
        d["best_structures"][0],
        if best == pd { "P-D" } else { "PI" }
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 38: the decision has one rendering, typed (`report::text::decision_text`), which the
/// terminal prints and the README shows from `summary.json` read back into the `Decision`. Fed
/// a decision of three design axes and one score of its own choosing, its words are that
/// question's, not the default's "gain pair" and two regrets; the terminal prints the same
/// paragraphs; and a renamed field of the summary is an error naming it, never a `?`.
#[test]
fn the_decision_s_one_rendering_follows_its_own_objective_and_design_axes() {
    use fre::explore::decision::scores::ScoreName;
    use fre::report::text::readme_results::decision_headline;
    let dir = scratch("decision", "words");
    let axes = r#"[{"param": "kp", "values": [0.4, 0.8]},
        {"param": "kd", "values": [0.0, 0.2]},
        {"param": "ki", "values": [0.0, 0.5]},
        {"param": "tau0", "values": [1.0, 2.0, 3.0]}]"#;
    let objective = r#"{"minimise": {"cvar_eps_omega": 1}, "confidence": {"numerics": false}}"#;
    let scenario = small_decision(&dir, "words", axes, objective, "");
    let ran = sweep(&dir, &scenario, &[]).ok();
    let s = json(&dir.join("out/summary.json"));
    let readme = decision_headline(&s).unwrap();
    let question = format!(
        "`words.json`'s `decision`): a design (kp, kd, ki) meets the requirements at a condition \
         when its run is steady; pick the design that meets them at the largest share of the \
         operating envelope, then the least {} (weight 1.000) over the whole envelope",
        ScoreName::CvarEpsOmega.meaning()
    );
    assert!(readme.contains(&question), "{readme}");
    for default_words in ["gain pair", "regret in", "weighted mean"] {
        assert!(!readme.contains(default_words), "{default_words}: {readme}");
    }
    // The recommendation by its three axes' values, as decision.csv has it.
    let decision = csv(&dir.join("out/decision.csv"));
    let rec = decision
        .iter()
        .find(|d| d["answer"] == "recommended")
        .expect("a recommendation");
    let named = format!(
        "**The answer: kp = {}, kd = {}, ki = {}",
        rec["kp"], rec["kd"], rec["ki"]
    );
    assert!(readme.contains(&named), "{named}: {readme}");
    // The terminal prints the same paragraphs (indented under the sweep's lines).
    for paragraph in readme.split("\n\n").filter(|p| !p.starts_with('|')) {
        let first = paragraph.lines().next().unwrap_or_default();
        assert!(
            ran.stdout.contains(&format!("  {first}")),
            "the terminal lacks {first:?}: {}",
            ran.stdout
        );
    }
    // A field renamed in the summary is an error that names it.
    let mut renamed = s.clone();
    let d = renamed["decision"].as_object_mut().unwrap();
    let envelope = d.remove("envelope").unwrap();
    d.insert("envelope_size".into(), envelope);
    let err = format!("{:#}", decision_headline(&renamed).unwrap_err());
    assert!(err.contains("`envelope`") && err.contains("words"), "{err}");
}
