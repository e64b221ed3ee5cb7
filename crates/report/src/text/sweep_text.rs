//! The short report of one study, as `fre sweep` prints it.

use std::fmt::Write;

use fre_explore::axis::Role;
use fre_explore::boundaries::BoundaryPoint;
use fre_explore::instances::Instances;
use fre_explore::study::Study;
use fre_explore::sweep::Sweep;
use fre_model::Regime;

use crate::text::decision_text::{DecisionWords, SweepFacts};

/// The short report `fre sweep` prints: the run, the regime counts, the feasible knee (and the
/// unfiltered one where it differs), the robust design over the conditions, and the boundaries
/// at the slice.
pub fn sweep_summary(
    name: &str,
    backend: &str,
    sweep: &Sweep,
    study: &Study,
    slice: &[usize],
) -> String {
    let mut text = String::new();
    let out = &study.outcome;
    _ = writeln!(
        text,
        "{name}: {} instances on {backend} in {:.1} s (t = {} s; {:.1} % settled)",
        sweep.len(),
        out.seconds,
        sweep.base.t_end,
        100.0 * study.settled_share
    );
    if let (Some(spec), Some(h)) = (&sweep.horizon, &out.horizon) {
        let stops: Vec<String> = h.stops.iter().map(|(k, v)| format!("{v} {k}")).collect();
        _ = writeln!(
            text,
            "  per-instance horizon: until {}, {}–{} s; {:.3e} instance-steps, {:.0} % of all at {} s; stops: {}",
            spec.until,
            spec.min_s,
            spec.max_s,
            h.cost.instance_steps as f64,
            100.0 * h.cost.instance_steps as f64 / h.fixed_at_max_instance_steps.max(1) as f64,
            spec.max_s,
            stops.join(", ")
        );
    }
    for r in Regime::ALL {
        if let Some(c) = study.counts.get(&r) {
            _ = writeln!(text, "  {:<17} {c}", r.name());
        }
    }
    let feasible = sweep.feasible_names().join(", ");
    // With condition axes the front over every cell mixes conditions; the robust knee below is
    // the design answer.
    let mixed = if sweep.conditions.is_empty() {
        ""
    } else {
        ", over every cell, conditions mixed"
    };
    let effort = sweep.effort();
    let (symbol, unit) = (effort.symbol(), effort.unit());
    match study.knee {
        Some(k) => _ = writeln!(
            text,
            "  knee of the feasible front ({feasible}{mixed}): {} ({symbol} {:.1} {unit}, ε_ω {:.3} rad/s), front of {}",
            sweep.describe(k.index),
            k.effort,
            k.eps_omega,
            out.front.len()
        ),
        None => _ = writeln!(text, "  {}", study.no_knee_reason(sweep).unwrap_or_default()),
    }
    if let Some(v) = &study.knee_verdict {
        match &v.reason {
            None => {
                _ = writeln!(
                text,
                "  the knee is distinct: it stands {:.3} from the front's chord (normalised units)",
                v.distance
            )
            }
            Some(why) => {
                _ = writeln!(
                    text,
                    "  {why}: choose from the front of {} (pareto.csv)",
                    out.front.len()
                )
            }
        }
    }
    if let Some(k) = study.knee_unfiltered {
        if Some(k.index) != study.knee.map(|k| k.index) {
            _ = writeln!(
                text,
                "  (the front of every run, infeasible included, would put the knee at {}: {})",
                sweep.describe(k.index),
                out.regimes[k.index]
            );
        }
    }
    if let Some(r) = &study.robust {
        let design = sweep.design_axes();
        _ = writeln!(
            text,
            "  envelope: {} of {} conditions have a feasible design; {} of {} designs are feasible somewhere",
            r.envelope,
            r.conditions,
            r.scores.len(),
            r.designs
        );
        match r.knee_score() {
            Some(s) => _ = writeln!(
            text,
                "  robust knee: {} (feasible at {} of {} envelope conditions, {:.0} %; worst ε_ω {:.3} rad/s, mean {symbol} {:.1} {unit}; best share {:.0} %)",
                sweep.describe_axes(sweep.cell_index(s.design, 0), &design),
                s.feasible_conditions,
                r.envelope,
                100.0 * s.share,
                s.worst_eps_omega,
                s.mean_effort,
                100.0 * r.best_share
            ),
            None => _ = writeln!(text, "  robust knee: none (no design is feasible anywhere)"),
        }
        if let Some(why) = r.knee_verdict.as_ref().and_then(|v| v.reason.as_ref()) {
            _ = writeln!(
                text,
                "  (robust knee: {why}; the decision below answers with a set instead)"
            );
        }
        if let Some(c) = r.knee_cost {
            _ = writeln!(
            text,
                "  against each condition's own knee, where it is feasible ({} conditions, the same design at {}): {:+.1} {unit} {symbol} and {:+.3} rad/s ε_ω on average, at most {:+.3} rad/s",
                c.conditions, c.same_design, c.mean_extra_effort, c.mean_extra_eps_omega, c.max_extra_eps_omega
            );
        }
    }
    if let Some(d) = &study.decision {
        // The decision's one rendering (`decision_text`), indented under the sweep's lines.
        let words = DecisionWords {
            decision: d,
            sweep: SweepFacts {
                scenario: name,
                instances: sweep.len() as u64,
                backend,
                seconds: out.seconds,
            },
        };
        for line in words.terminal().lines() {
            _ = writeln!(text, "  {line}");
        }
    }
    // Many columns: show the one at the slice; boundaries.csv has them all.
    let pick = |points: Vec<&BoundaryPoint>, across: Option<usize>| -> Vec<BoundaryPoint> {
        if points.len() <= 3 {
            return points.into_iter().cloned().collect();
        }
        let target = across.map_or(0.0, |a| sweep.axes[a].values[slice[a]]);
        let d = |p: &BoundaryPoint| (p.across.unwrap_or(0.0) - target).abs();
        points
            .into_iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .into_iter()
            .cloned()
            .collect()
    };
    let b = &study.boundaries;
    let ts = sweep.axis_of(Role::Source.param());
    let tau = sweep.axis_of(Role::Load.param());
    for (label, boundary, across, unit, analytic) in [
        ("stall boundary tau0*", &b.stall, ts, "N m", "analytic (40)"),
        (
            "underspeed onset tau0",
            &b.underspeed,
            ts,
            "N m",
            "steady-state 9.1",
        ),
        (
            "collapse boundary t_source*",
            &b.collapse,
            tau,
            "°C",
            "analytic",
        ),
    ] {
        for p in pick(boundary.first_crossings().collect(), across) {
            let at = match (p.across, across) {
                (Some(v), Some(a)) => format!(" at {} = {v}", sweep.axes[a].param),
                _ => String::new(),
            };
            let extra = if p.crossings > 1 {
                format!(" (crosses {} times in this column)", p.crossings)
            } else {
                String::new()
            };
            _ = writeln!(
                text,
                "  {label}{at} = {:.3} {unit} ({analytic}: {:.3}){extra}",
                p.refined, p.analytic
            );
        }
    }
    let points: usize = b.each().iter().map(|(_, x)| x.points.len()).sum();
    if points > 3 {
        _ = writeln!(
            text,
            "  ({points} boundary crossings in boundaries.csv; {} bisection runs in {} batches)",
            b.refinement_runs, b.refinement_batches
        );
    }
    text
}
