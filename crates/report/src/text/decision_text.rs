//! The decision in words: one typed rendering of a [`Decision`], which `fre sweep` prints and
//! the README's headline shows (`readme_results` reads the decision back from `summary.json`
//! into the same type, so a field renamed or missing is an error there, never a `?`).
//!
//! The words follow the scenario's own question: its design axes ("a design (kp, kd)"), its
//! objective's scores and weights, its tolerances. Each sentence is written once here; the
//! terminal and the README differ only in how many of the near-equivalent designs the table
//! lists ([`DecisionWords::markdown`], [`DecisionWords::terminal`]).

use std::fmt::Write as _;

use fre_explore::decision::margins::Margin;
use fre_explore::decision::scores::ScoreName;
use fre_explore::decision::{Actuator, Check, Decision, DesignEntry, DtCheck};
use fre_model::number::shown;
use fre_model::Params;

/// What the words say of the sweep beside its decision.
#[derive(Clone, Copy, Debug)]
pub struct SweepFacts<'a> {
    /// The scenario's name (`design_space`).
    pub scenario: &'a str,
    /// The grid's cells, the backend they ran on, and the sweep's own wall time, s.
    pub instances: u64,
    pub backend: &'a str,
    pub seconds: f64,
}

/// The decision `decision` of the sweep `sweep`, in words.
pub struct DecisionWords<'a> {
    pub decision: &'a Decision,
    pub sweep: SweepFacts<'a>,
}

/// Near-equivalent designs the terminal's table lists (decision.csv has them all).
const TERMINAL_ROWS: usize = 6;

impl DecisionWords<'_> {
    /// The README's headline: every paragraph, the table of every near-equivalent design.
    pub fn markdown(&self) -> String {
        self.paragraphs(usize::MAX)
    }

    /// `fre sweep`'s decision: the same paragraphs, the table cut to its first rows, and each
    /// structure's answer on a line.
    pub fn terminal(&self) -> String {
        let mut out = self.paragraphs(TERMINAL_ROWS);
        for line in self.structure_lines() {
            let _ = writeln!(out, "{line}");
        }
        out
    }

    fn paragraphs(&self, rows: usize) -> String {
        let d = self.decision;
        let mut out = String::new();
        let _ = writeln!(out, "{}\n", self.question());
        if let Some(why) = &d.no_answer {
            let _ = writeln!(out, "**No answer**: {why}.\n");
            return out;
        }
        let _ = writeln!(out, "{}\n", self.answer());
        out.push_str(&self.table(rows));
        out.push('\n');
        if let Some(a) = &d.actuator {
            let _ = writeln!(
                out,
                "**What it asks of the actuator**: {}.\n",
                actuator_text(a)
            );
        }
        let notes: Vec<&str> = d
            .edges
            .iter()
            .chain(&d.plateaus)
            .map(String::as_str)
            .collect();
        if !notes.is_empty() {
            let _ = writeln!(out, "Edges and plateaus: {}.\n", notes.join("; "));
        }
        if let Some(r) = &d.search {
            let _ = writeln!(
                out,
                "Searched off the grid ({} rounds, {} candidates, each at every envelope condition): from {} to {}, share {:.1} → {:.1} %, score {:.4} → {:.4}; {}.\n",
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
        let margins = smallest_margins(d, d.recommended[0].design);
        if !margins.is_empty() {
            let _ = writeln!(
                out,
                "**Its smallest margins** (`margins.csv`; how far past the envelope's edge it holds, negative where it fails inside): {}.\n",
                margins.join(", ")
            );
        }
        let _ = writeln!(out, "**Confidence**: {}.\n", self.confidence().join("; "));
        let _ = writeln!(out, "{}", self.cost());
        out
    }

    /// "a design (kp, kd)": what the decision chooses, by its design axes.
    fn design_kind(&self) -> String {
        let axes: Vec<&str> = self
            .decision
            .recommended
            .first()
            .map(|e| e.values.0.iter().map(|(n, _)| n.as_str()).collect())
            .unwrap_or_default();
        if axes.is_empty() {
            "a design".into()
        } else {
            format!("a design ({})", axes.join(", "))
        }
    }

    /// The question, and how long the cells ran to answer it.
    fn question(&self) -> String {
        let d = self.decision;
        let h = &d.confidence.horizon;
        let o = &d.objective;
        format!(
            "**The question** (`{}.json`'s `decision`): {} meets the requirements at a condition when its run is {}; pick the design that meets them at the largest share of the operating envelope, then the least {} over the whole envelope (a failed condition counts as the worst), near-equivalent within {} in share and {} in score (`crates/explore/src/decision/scores.rs` has the formulas). Of the grid's {} cells, {} had not settled by {} s (their walls still warming, `model::settled`); {} The envelope is {} of the {} conditions.",
            self.sweep.scenario,
            self.design_kind(),
            d.requirements,
            objective_text(d),
            shown(o.share_tolerance),
            shown(o.score_tolerance),
            thousands(self.sweep.instances),
            thousands(h.unsettled_at_sweep_horizon as u64),
            shown(h.sweep_horizon_s),
            if h.max_s > h.sweep_horizon_s {
                format!(
                    "each ran again with its horizon doubled until it settled{}, the longest to {} s ({} still unsettled at the {} s maximum).",
                    match h.structure_cells {
                        0 => String::new(),
                        n => format!(
                            " (and the structures' own designs, {} cells more, ran the same way)",
                            thousands(n as u64)
                        ),
                    },
                    shown(h.longest_s),
                    h.unsettled_at_max,
                    shown(h.max_s)
                )
            } else {
                "the decision read them there (its `horizon.max_s` is the sweep's horizon).".into()
            },
            d.envelope,
            d.conditions
        )
    }

    /// The recommendation and how many designs are near it.
    fn answer(&self) -> String {
        let d = self.decision;
        format!(
            "**The answer: {}**{}, with {} near-equivalent designs:",
            d.recommended
                .iter()
                .map(|e| e.values.describe())
                .collect::<Vec<_>>()
                .join(" and "),
            if d.recommended.len() > 1 {
                " (recommended together: their scores tie or differ by less than their combined numerical uncertainty)"
            } else {
                ""
            },
            d.near_equivalent.len().saturating_sub(d.recommended.len())
        )
    }

    /// The near-equivalent designs (the recommended first), `rows` of them at most, each with
    /// its share, every score the decision knows and its uncertainty.
    fn table(&self, rows: usize) -> String {
        let d = self.decision;
        let labels: Vec<&str> = ScoreName::ALL.iter().map(|n| n.label()).collect();
        let mut out = format!(
            "| design | meets at | {} | score | ± (dt/2) |\n|---|---|{}---|---|\n",
            labels.join(" | "),
            "---|".repeat(labels.len())
        );
        for e in d.near_equivalent.iter().take(rows) {
            let _ = writeln!(out, "{}", self.row(e));
        }
        if d.near_equivalent.len() > rows {
            let _ = writeln!(
                out,
                "| … {} more (decision.csv) | | {}| |",
                d.near_equivalent.len() - rows,
                "| ".repeat(labels.len())
            );
        }
        out
    }

    fn row(&self, e: &DesignEntry) -> String {
        let d = self.decision;
        // A CVaR in rad/s at two decimals, a regret at three.
        let scores: Vec<String> = ScoreName::ALL
            .iter()
            .map(|n| match n {
                ScoreName::CvarEpsOmega => format!("{:.2}", n.of(&e.scores)),
                _ => format!("{:.3}", n.of(&e.scores)),
            })
            .collect();
        format!(
            "| {} | {} of {} ({:.1} %; {:.1} % of the range) | {} | {:.4} | {} |",
            e.values.describe(),
            e.scores.meets,
            d.envelope,
            100.0 * e.scores.share,
            percent_of_range(e.scores.meets, d),
            scores.join(" | "),
            e.scores.score,
            e.scores
                .uncertainty
                .map_or("–".to_string(), |u| format!("{u:.4}"))
        )
    }

    /// Each check of the answer, a clause each.
    fn confidence(&self) -> Vec<String> {
        let c = &self.decision.confidence;
        let mut out = vec![match c.horizon.same_at_double_max {
            Some(true) => "doubling the horizon's maximum leaves the answer as it is".to_string(),
            Some(false) => "doubling the horizon's maximum CHANGES the answer".to_string(),
            None => "the horizon was not extended".to_string(),
        }];
        if let Some(x) = &c.dt_check {
            out.push(dt_check_text(x));
        }
        out.extend(c.numerics.iter().map(check_text));
        if let Some(m) = &c.model {
            out.push(format!(
                "under {} draws of the open parameters jittered by ±{} % it stays the best in {:.0} % of them",
                m.draws,
                shown(100.0 * m.jitter),
                100.0 * m.recommendation_share
            ));
        }
        out
    }

    /// What the sweep and each stage of the decision cost.
    fn cost(&self) -> String {
        let stages: Vec<String> = self
            .decision
            .cost
            .stages()
            .iter()
            .map(|(_, words, c)| {
                format!(
                    "{words} {} runs, {:.1} s",
                    thousands(c.runs as u64),
                    c.seconds
                )
            })
            .collect();
        format!(
            "**What it cost** ({}): the sweep {} runs, {:.1} s; {}.",
            self.sweep.backend,
            thousands(self.sweep.instances),
            self.sweep.seconds,
            stages.join("; ")
        )
    }

    /// Each structure's answer on a line (the terminal's; the README gives the structures a
    /// section of their own).
    fn structure_lines(&self) -> Vec<String> {
        let d = self.decision;
        let mut out = Vec::new();
        for st in &d.structures {
            match st.recommended.first() {
                None => out.push(format!(
                    "structure {}: {}",
                    st.name,
                    st.no_answer.as_deref().unwrap_or("no answer")
                )),
                Some(e) => out.push(format!(
                    "structure {} ({} designs, covering {} of {} envelope conditions, {:.1} %): {}, meets at {} ({:.1} %), score {:.4}{} ({} near-equivalent)",
                    st.name,
                    st.designs,
                    st.covered,
                    d.envelope,
                    100.0 * st.covered_share,
                    e.values.describe(),
                    e.scores.meets,
                    100.0 * e.scores.share,
                    e.scores.score,
                    st.actuator
                        .as_ref()
                        .map_or(String::new(), |a| format!("; {}", actuator_text(a))),
                    st.near_equivalent.len().saturating_sub(st.recommended.len())
                )),
            }
            if st.same_at_half == Some(false) {
                out.push("  its recommended set CHANGES at dt/2 (the governor's rate held)".into());
            }
            out.extend(st.edges.iter().map(|x| format!("  {x}")));
            for b in &st.by_value {
                if let Some(e) = &b.best {
                    out.push(format!(
                        "  at {} = {}: {} meets at {:.1} %, f_EM {:.3}",
                        d.by.as_deref().unwrap_or("?"),
                        shown(b.value),
                        e.values.describe(),
                        100.0 * e.scores.share,
                        b.f_em
                    ));
                }
            }
        }
        if !d.best_structures.is_empty() {
            out.push(format!(
                "the best structure: {}{}",
                d.best_structures.join(", "),
                if d.best_structures.len() > 1 {
                    " (closer than their numerical uncertainty: not ordered)"
                } else {
                    ""
                }
            ));
        }
        out
    }
}

/// The objective's scores in words: "the weighted mean of the regret in … (weight 0.500) and
/// the …", or the one score.
fn objective_text(d: &Decision) -> String {
    let parts: Vec<String> = d
        .objective
        .weights
        .iter()
        .map(|(s, w)| format!("{} (weight {w:.3})", s.meaning()))
        .collect();
    match parts.len() {
        1 => parts[0].clone(),
        _ => format!("weighted mean of the {}", parts.join(" and the ")),
    }
}

/// What a design asks of its actuator, in words.
pub fn actuator_text(a: &Actuator) -> String {
    format!(
        "its EM command sits at the cap on a median {:.0} % (at most {:.0} %) of the final quarter's steps at the conditions where it meets the requirements; it carries f_EM = {:.3} of the work, at a mean control power of {:.0} W",
        100.0 * a.em_saturated_median,
        100.0 * a.em_saturated_max,
        a.f_em,
        a.mean_p_ctrl
    )
}

/// The smallest margins of design `design`, each in words with its unit.
pub fn smallest_margins(d: &Decision, design: usize) -> Vec<String> {
    d.margins
        .iter()
        .flat_map(|m| &m.smallest)
        .filter(|m| m.design == design)
        .map(margin_text)
        .collect()
}

/// One margin in words: "stall ≥ +1.60 N m (at t_source = 660)".
fn margin_text(m: &Margin) -> String {
    format!(
        "{} {}{:+.2} {} (at {})",
        m.requirement.name(),
        if m.at_least { "≥ " } else { "" },
        m.margin,
        Params::unit_of(m.along.param()),
        m.at
    )
}

/// The numerics check in one clause: what it held, how large the uncertainty is, and whether
/// the recommended set moved.
pub fn dt_check_text(x: &DtCheck) -> String {
    let names = |v: &[fre_explore::decision::AxisValues]| {
        v.iter()
            .map(|a| a.describe())
            .collect::<Vec<_>>()
            .join("; ")
    };
    format!(
        "at dt/2 with the governor's sample period held at {} s (every design at every envelope condition, the reference recomputed) the scores move by a median {:.4} and at most {:.4}, the recommendation's by {:.4}, and the recommended set {}",
        shown(x.t_s_s),
        x.median_uncertainty,
        x.max_uncertainty,
        x.recommended_uncertainty,
        if x.same_set {
            "is the same".to_string()
        } else {
            format!(
                "CHANGES from {} to {}",
                names(&x.recommended_at_dt),
                names(&x.recommended_at_half)
            )
        }
    )
}

/// One variant of the runs the checked set was judged under, in one clause.
fn check_text(c: &Check) -> String {
    format!(
        "at {} the recommendation {} ({} of the {} checked designs stay in the set; the best of them there: {})",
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
}

/// `meets` conditions as a percentage of the decision's whole range of conditions.
pub fn percent_of_range(meets: usize, d: &Decision) -> f64 {
    100.0 * meets as f64 / d.conditions.max(1) as f64
}

/// 117810 → "117 810".
pub fn thousands(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, ch) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(ch);
    }
    out
}

/// "m conditions, a % of the envelope (E) and b % of the stated range (C)".
fn shares(m: usize, d: &Decision) -> String {
    let pct = |n: usize| 100.0 * m as f64 / n.max(1) as f64;
    format!(
        "{m} conditions, {:.1} % of the envelope ({}) and {:.1} % of the stated operating range ({})",
        pct(d.envelope),
        d.envelope,
        pct(d.conditions),
        d.conditions
    )
}

/// " (and kp = 0.9, kd = 0.325, not ordered against it: closer than their numerical
/// uncertainty)" for a recommended set of more than one design; "" for one.
fn unordered_designs(recommended: &[DesignEntry]) -> String {
    let others: Vec<String> = recommended
        .iter()
        .skip(1)
        .map(|e| e.values.describe())
        .collect();
    if others.is_empty() {
        String::new()
    } else {
        format!(
            " (and {}, not ordered against it: closer than their numerical uncertainty)",
            others.join("; ")
        )
    }
}

/// `text` with its first letter upper-case.
fn capitalised(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// The structure answer that leads the README, from a decision with `structures`: the best
/// structure and its design, its share of the envelope and of the stated range, its demand on
/// the actuator and whether its set holds at dt/2; then the grid's own answer against it; then
/// each structure's edges and [`structures_table`].
pub fn structures_markdown(d: &Decision, scenario: &str) -> String {
    let mut out = String::new();
    let best = d
        .best_structures
        .first()
        .and_then(|b| d.structures.iter().find(|x| &x.name == b));
    let Some((best, rec)) = best.and_then(|b| b.recommended.first().map(|r| (b, r))) else {
        let _ = writeln!(
            out,
            "No structure of `{scenario}.json`'s decision meets the requirements anywhere: {}.",
            d.no_answer
                .as_deref()
                .unwrap_or("none names a design that does")
        );
        return out;
    };
    let unordered = if d.best_structures.len() > 1 {
        format!(
            " (with {}: closer than their numerical uncertainty, so not ordered)",
            d.best_structures[1..].join(", ")
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "**The best structure: {}{unordered}, at {}{}.** On `{scenario}.json`'s {} conditions and its actuator (requirements: {}), it meets the requirements at {}.{} {}.\n\n![Where each structure holds the requirements over the operating range: its recommended design, another of its designs, none of them](results/{scenario}/structures.png)\n",
        best.name,
        rec.values.describe(),
        unordered_designs(&best.recommended),
        d.conditions,
        d.requirements,
        shares(rec.scores.meets, d),
        best.actuator
            .as_ref()
            .map_or(String::new(), |a| format!(" {}.", capitalised(&actuator_text(a)))),
        match best.same_at_half {
            Some(true) => "Its recommended set is the same at dt/2 with the governor's rate held",
            Some(false) => "Its recommended set CHANGES at dt/2 with the governor's rate held",
            None => "No dt check was run",
        },
    );
    if let Some(p) = d.recommended.first() {
        let ratio = rec.scores.meets as f64 / p.scores.meets.max(1) as f64;
        let axes: Vec<&str> = p.values.0.iter().map(|(n, _)| n.as_str()).collect();
        let _ = writeln!(
            out,
            "**The grid's own answer** (the scenario's base structure, over the grid's {} designs of {}), {}{}: it meets the same requirements at {}. The best structure holds {ratio:.1}× as many conditions. The decision below asks the grid's question against the same envelope.\n",
            d.grid_designs,
            axes.join(" × "),
            p.values.describe(),
            unordered_designs(&d.recommended),
            shares(p.scores.meets, d)
        );
    }
    let edges: Vec<String> = d
        .structures
        .iter()
        .filter(|st| !st.edges.is_empty())
        .map(|st| format!("{}: {}", st.name, st.edges.join(", ")))
        .collect();
    if !edges.is_empty() {
        let _ = writeln!(
            out,
            "On the ends of each structure's value lists (where a finer or wider grid could move the answer; an end that defines a structure, as kd = 0 for PI, is listed too): {}.\n",
            edges.join("; ")
        );
    }
    out.push_str(&structures_table(d, scenario));
    out
}

/// The structures of a decision side by side: what each covers, its recommendation and what
/// that costs, and with `by` its best share at each value of that axis.
pub fn structures_table(d: &Decision, scenario: &str) -> String {
    let mut out = String::new();
    if d.structures.is_empty() {
        return "The scenario's decision names no structures.\n".into();
    }
    let _ = writeln!(
        out,
        "Over the {} conditions of `{scenario}.json`, {} of them in the envelope (some design meets the requirements there, its cells run until settled), each structure answered on its own against the same envelope and the same per-condition best (regrets comparable across structures):\n",
        d.conditions, d.envelope
    );
    out.push_str("| structure | designs | conditions some design of it holds | recommended | meets at (of the envelope; of the range) | score | f_EM | mean P_ctrl | at the cap, at most | smallest margin |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for st in &d.structures {
        let Some(e) = st.recommended.first() else {
            let _ = writeln!(
                out,
                "| {} | {} | 0 | none | – | – | – | – | – | – |",
                st.name, st.designs
            );
            continue;
        };
        let a = st.actuator.as_ref();
        let nan = f64::NAN;
        let smallest = d
            .margins
            .iter()
            .flat_map(|m| &m.smallest)
            .filter(|m| m.design == e.design)
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
            .map_or("–".into(), margin_text);
        let _ = writeln!(
            out,
            "| {} | {} | {} ({:.0} %) | {} | {} ({:.1} %; {:.1} % of the range) | {:.3} | {:.3} | {:.0} W | {:.0} % | {smallest} |",
            st.name,
            st.designs,
            st.covered,
            100.0 * st.covered_share,
            e.values.describe(),
            e.scores.meets,
            100.0 * e.scores.share,
            percent_of_range(e.scores.meets, d),
            e.scores.score,
            a.map_or(nan, |a| a.f_em),
            a.map_or(nan, |a| a.mean_p_ctrl),
            100.0 * a.map_or(nan, |a| a.em_saturated_max),
        );
    }
    let Some(axis) = d.by.as_deref() else {
        return out;
    };
    let values: Vec<f64> = d.structures[0].by_value.iter().map(|b| b.value).collect();
    let _ = write!(out, "\nThe best design of each structure at each {axis} (its share of the envelope, and its f_EM: the price of the authority it gives):\n\n| structure |");
    for v in &values {
        let _ = write!(out, " {axis} = {} |", shown(*v));
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(values.len()));
    out.push('\n');
    for st in &d.structures {
        let _ = write!(out, "| {} |", st.name);
        for b in &st.by_value {
            match &b.best {
                Some(e) => {
                    let _ = write!(
                        out,
                        " {:.0} % (f_EM {:.2}) |",
                        100.0 * e.scores.share,
                        b.f_em
                    );
                }
                None => out.push_str(" – |"),
            }
        }
        out.push('\n');
    }
    out.push('\n');
    let needs: Vec<String> = d
        .structures
        .iter()
        .map(|st| {
            let share =
                |b: &fre_explore::decision::ByValue| b.best.as_ref().map(|e| e.scores.share);
            match st
                .by_value
                .iter()
                .find(|b| share(b).is_some_and(|s| s >= 1.0))
            {
                Some(b) => format!(
                    "{} holds the whole envelope from {axis} = {} on",
                    st.name,
                    shown(b.value)
                ),
                None => match st
                    .by_value
                    .iter()
                    .filter(|b| b.best.is_some())
                    .max_by(|a, b| {
                        share(a)
                            .unwrap_or(f64::NAN)
                            .total_cmp(&share(b).unwrap_or(f64::NAN))
                    }) {
                    Some(b) => format!(
                        "{} does not with any value swept (at best {:.0} %, at {axis} = {})",
                        st.name,
                        100.0 * share(b).unwrap_or(f64::NAN),
                        shown(b.value)
                    ),
                    None => format!("{} meets the requirements nowhere", st.name),
                },
            }
        })
        .collect();
    let _ = writeln!(
        out,
        "What each needs of {axis} to hold the envelope: {}.",
        needs.join("; ")
    );
    out
}
