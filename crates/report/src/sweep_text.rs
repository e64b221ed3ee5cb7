//! The short report of one study, as `fre sweep` prints it.

use std::fmt::Write;

use fre_explore::axis::Role;
use fre_explore::boundaries::BoundaryPoint;
use fre_explore::decision::scores::ScoreName;
use fre_explore::decision::{Decision, DesignEntry};
use fre_explore::instances::Instances;
use fre_explore::study::Study;
use fre_explore::sweep::Sweep;
use fre_model::Regime;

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
        text.push_str(&decision_text(d));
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
            "  ({points} boundary crossings in boundaries.csv; {} refinement runs in {} batches)",
            b.refinement_runs, b.refinement_batches
        );
    }
    text
}

/// The decision's lines of the report: the question, the answer with its near-equivalents,
/// edges and plateaus, the smallest margins, the confidence and what it cost.
pub fn decision_text(d: &Decision) -> String {
    let mut text = String::new();
    _ = writeln!(
        text,
        "  decision: meet the requirements ({}) at the most envelope conditions, then the least \
         {} (tolerances: share {}, score {})",
        d.requirements,
        d.objective
            .weights
            .iter()
            .map(|(s, w)| format!("{w}×{}", s.name()))
            .collect::<Vec<_>>()
            .join(" + "),
        d.objective.share_tolerance,
        d.objective.score_tolerance
    );
    if let Some(why) = &d.no_answer {
        _ = writeln!(text, "  {why}");
        return text;
    }
    let show = |e: &DesignEntry| {
        let scores: Vec<String> = ScoreName::ALL
            .iter()
            .map(|n| format!("{} {:.3}", n.label(), n.of(&e.scores)))
            .collect();
        format!(
            "{}: meets at {} of {} envelope conditions ({:.1} %), {}, score {:.4}{}",
            e.values.describe(),
            e.scores.meets,
            d.envelope,
            100.0 * e.scores.share,
            scores.join(", "),
            e.scores.score,
            e.scores
                .uncertainty
                .map_or(String::new(), |u| format!(" ± {u:.4}"))
        )
    };
    for e in &d.recommended {
        _ = writeln!(text, "  recommended: {}", show(e));
    }
    if d.recommended.len() > 1 {
        _ = writeln!(
            text,
            "  ({} designs recommended together: their scores tie, or differ by less than their \
             combined numerical uncertainty, so they are not ordered)",
            d.recommended.len()
        );
    }
    if let Some(a) = &d.actuator {
        _ = writeln!(
            text,
            "  actuator: the command at its cap on a median {:.0} % (at most {:.0} %) of the final quarter's steps where it meets the requirements; f_EM {:.3}, mean P_ctrl {:.0} W",
            100.0 * a.em_saturated_median,
            100.0 * a.em_saturated_max,
            a.f_em,
            a.mean_p_ctrl
        );
    }
    let others: Vec<&DesignEntry> = d
        .near_equivalent
        .iter()
        .filter(|e| !d.recommended.iter().any(|r| r.design == e.design))
        .collect();
    _ = writeln!(
        text,
        "  near-equivalent: {} more design{} (decision.csv)",
        others.len(),
        if others.len() == 1 { "" } else { "s" }
    );
    for e in others.iter().take(5) {
        _ = writeln!(text, "    {}", show(e));
    }
    for x in d.edges.iter().chain(&d.plateaus) {
        _ = writeln!(text, "  {x}");
    }
    for st in &d.structures {
        match st.recommended.first() {
            None => _ = writeln!(text, "  structure {}: {}", st.name, st.no_answer.as_deref().unwrap_or("no answer")),
            Some(e) => _ = writeln!(
                text,
                "  structure {} ({} designs, covering {} of {} envelope conditions, {:.1} %): {}, f_EM {:.3}, mean P_ctrl {:.1} W ({} near-equivalent)",
                st.name,
                st.designs,
                st.covered,
                d.envelope,
                100.0 * st.covered_share,
                show(e),
                st.actuator.as_ref().map_or(f64::NAN, |a| a.f_em),
                st.actuator.as_ref().map_or(f64::NAN, |a| a.mean_p_ctrl),
                st.near_equivalent.len().saturating_sub(st.recommended.len())
            ),
        }
        if st.same_at_half == Some(false) {
            _ = writeln!(
                text,
                "    its recommended set CHANGES at dt/2 (the governor's rate held)"
            );
        }
        for x in &st.edges {
            _ = writeln!(text, "    {x}");
        }
        for b in &st.by_value {
            if let Some(e) = &b.best {
                _ = writeln!(
                    text,
                    "    at {}: {} meets at {:.1} %, f_EM {:.3}",
                    b.value,
                    e.values.describe(),
                    100.0 * e.scores.share,
                    b.f_em
                );
            }
        }
    }
    if !d.best_structures.is_empty() {
        _ = writeln!(
            text,
            "  the best structure: {}{}",
            d.best_structures.join(", "),
            if d.best_structures.len() > 1 {
                " (closer than their numerical uncertainty: not ordered)"
            } else {
                ""
            }
        );
    }
    if let Some(r) = &d.refinement {
        _ = writeln!(
            text,
            "  refined ({} rounds, {} candidates): {} → {}, share {:.1} → {:.1} %, score {:.4} → {:.4}; {}",
            r.rounds,
            r.candidates,
            r.from.describe(),
            r.to.describe(),
            100.0 * r.from_scores.share,
            100.0 * r.to_scores.share,
            r.from_scores.score,
            r.to_scores.score,
            r.stopped
        );
    }
    if let Some(m) = &d.margins {
        let rec = d.recommended[0].design;
        let parts: Vec<String> = m
            .smallest
            .iter()
            .filter(|x| x.design == rec)
            .map(|x| {
                let unit = fre_model::Params::unit_of(x.along);
                format!(
                    "{} {}{:+.2} {unit} at {}",
                    x.requirement.name(),
                    if x.at_least { "≥ " } else { "" },
                    x.margin,
                    x.at
                )
            })
            .collect();
        if !parts.is_empty() {
            _ = writeln!(
                text,
                "  smallest margins of the recommendation: {}",
                parts.join("; ")
            );
        }
    }
    let c = &d.confidence;
    let h = &c.horizon;
    _ = writeln!(
        text,
        "  confidence: horizon: {} cells not settled at {} s ran longer, up to {} s (the longest \
         {} s; {} still unsettled at the maximum){}",
        h.unsettled_at_sweep_horizon,
        h.sweep_horizon_s,
        h.max_s,
        h.longest_s,
        h.unsettled_at_max,
        match h.same_at_double_max {
            Some(true) => "; doubling the maximum leaves the answer as it is",
            Some(false) => "; doubling the maximum CHANGES the answer",
            None => "",
        }
    );
    let stays = |c: &fre_explore::decision::Check| {
        format!(
            "{}: the recommendation {}, {} of {} checked designs stay in the set (the best of \
             them there: {})",
            c.variant,
            if c.recommendation_stays {
                "stays"
            } else {
                "does not stay"
            },
            c.stays.iter().filter(|&&s| s).count(),
            c.stays.len(),
            c.best.as_ref().map_or("none".into(), |b| b.describe())
        )
    };
    if let Some(x) = &c.dt_check {
        _ = writeln!(text, "    {}", dt_check_text(x));
    }
    for n in &c.numerics {
        _ = writeln!(text, "    {}", stays(n));
    }
    if let Some(m) = &c.model {
        _ = writeln!(
            text,
            "    model ({} draws, open parameters ±{} %): the recommendation stays the best in {:.0} % of them",
            m.draws,
            100.0 * m.jitter,
            100.0 * m.recommendation_share
        );
    }
    let k = &d.cost;
    let stages: Vec<String> = k
        .stages()
        .iter()
        .map(|(_, words, c)| format!("{words} {} runs ({:.1} s)", c.runs, c.seconds))
        .collect();
    _ = writeln!(text, "  decision cost: {}", stages.join(", "));
    text
}

/// The numerics check in one line: what it held, how large the uncertainty is, and whether the
/// recommended set moved.
pub fn dt_check_text(x: &fre_explore::decision::DtCheck) -> String {
    let names = |v: &[fre_explore::decision::AxisValues]| {
        v.iter()
            .map(|a| a.describe())
            .collect::<Vec<_>>()
            .join("; ")
    };
    format!(
        "dt/2 with the governor's sample period held at {} s (every design, every envelope \
         condition, the reference recomputed): score uncertainty median {:.4}, largest {:.4}, \
         the recommendation's {:.4}; the recommended set {} ({}{})",
        fre_model::number::shown(x.t_s_s),
        x.median_uncertainty,
        x.max_uncertainty,
        x.recommended_uncertainty,
        if x.same_set {
            "is the same at dt/2"
        } else {
            "CHANGES at dt/2"
        },
        names(&x.recommended_at_dt),
        if x.same_set {
            String::new()
        } else {
            format!(" → {}", names(&x.recommended_at_half))
        }
    )
}
