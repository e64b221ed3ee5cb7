//! The short report of one study, as `fre sweep` prints it.

use std::fmt::Write;

use crate::explore::boundaries::BoundaryPoint;
use crate::explore::study::Study;
use crate::explore::sweep::Sweep;
use crate::model::Regime;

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
    match study.knee {
        Some(k) => _ = writeln!(
            text,
            "  knee of the feasible front ({feasible}{mixed}): {} (E_ctrl {:.1} J, ε_ω {:.3} rad/s), front of {}",
            sweep.describe(k.index),
            k.e_ctrl,
            k.eps_omega,
            out.front.len()
        ),
        None => _ = writeln!(text, "  {}", study.no_knee_reason(sweep).unwrap_or_default()),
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
                "  robust knee: {} (feasible at {} of {} envelope conditions, {:.0} %; worst ε_ω {:.3} rad/s, mean E_ctrl {:.1} J; best share {:.0} %)",
                sweep.describe_axes(sweep.cell_index(s.design, 0), &design),
                s.feasible_conditions,
                r.envelope,
                100.0 * s.share,
                s.worst_eps_omega,
                s.mean_e_ctrl,
                100.0 * r.best_share
            ),
            None => _ = writeln!(text, "  robust knee: none (no design is feasible anywhere)"),
        }
        if let Some(c) = r.knee_cost {
            _ = writeln!(
            text,
                "  against each condition's own knee, where it is feasible ({} conditions, the same design at {}): {:+.1} J E_ctrl and {:+.3} rad/s ε_ω on average, at most {:+.3} rad/s",
                c.conditions, c.same_design, c.mean_extra_e_ctrl, c.mean_extra_eps_omega, c.max_extra_eps_omega
            );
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
    let ts = sweep.axis_of("t_source");
    let tau = sweep.axis_of("tau0");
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
            "  ({points} boundary crossings in boundaries.csv; {} refinement runs in {} batches)",
            b.refinement_runs, b.refinement_batches
        );
    }
    text
}
