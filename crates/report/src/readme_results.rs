//! The sections of the README and docs/ written from the committed results, so that every
//! number they quote from a shipped sweep is fre's: the table of shipped sweeps (from each
//! `results/<name>/summary.json`), the decision headline (from the design space's) and the
//! benchmark scripts' tables (each `results/<script>/table.md`, copied as it is).
//! `fre readme` rewrites them; a test renders them again and compares.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use fre_explore::axis::Role;
use fre_explore::decision::scores::ScoreName;
use fre_model::Params;
use serde_json::Value;

use super::readme::Section;

/// The table of shipped sweeps.
pub const SWEEPS: Section = Section {
    begin: "<!-- fre sweeps: begin -->",
    end: "<!-- fre sweeps: end -->",
};

/// The decision headline of the design space.
pub const DECISION: Section = Section {
    begin: "<!-- fre decision: begin -->",
    end: "<!-- fre decision: end -->",
};

/// The structure question, answered first (the design space's `decision.structures`).
pub const STRUCTURES: Section = Section {
    begin: "<!-- fre structures: begin -->",
    end: "<!-- fre structures: end -->",
};

/// What the gain grid and the regime map show, in numbers.
pub const MAPS: Section = Section {
    begin: "<!-- fre maps: begin -->",
    end: "<!-- fre maps: end -->",
};

/// The governor structures compared (`scenarios/governors.json`).
pub const GOVERNOR: Section = Section {
    begin: "<!-- fre governor: begin -->",
    end: "<!-- fre governor: end -->",
};

/// The products of a results folder (`products::Product`'s table), in docs/guide.md.
pub const PRODUCTS: Section = Section {
    begin: "<!-- fre products: begin -->",
    end: "<!-- fre products: end -->",
};

/// The registry of products as a Markdown table: each product's files and what it holds.
fn products_table() -> String {
    let mut out = String::from("| file | what it holds |\n|---|---|\n");
    for p in super::products::Product::ALL {
        let files: Vec<String> = p.files().iter().map(|f| format!("`{f}`")).collect();
        let _ = writeln!(out, "| {} | {} |", files.join(", "), p.meaning());
    }
    out
}

/// The benchmark tables the README shows, each its script's `results/<folder>/table.md`
/// (`scripts/<folder>.sh` writes it).
pub const BENCH_TABLES: [(&str, Section); 2] = [
    (
        "horizon-bench",
        Section {
            begin: "<!-- fre table horizon-bench: begin -->",
            end: "<!-- fre table horizon-bench: end -->",
        },
    ),
    (
        "refine-bench",
        Section {
            begin: "<!-- fre table refine-bench: begin -->",
            end: "<!-- fre table refine-bench: end -->",
        },
    ),
];

/// The scenario whose structures the governor section compares.
pub const GOVERNOR_SCENARIO: &str = "governors";

/// The scenario whose decision the README headlines: its structures first, then its gain
/// pair.
pub const HEADLINE_SCENARIO: &str = "design_space";

/// Every sweep's `summary.json` under `results`, by increasing instance count (then name).
pub fn sweep_summaries(results: &Path) -> Result<Vec<Value>> {
    let mut out = Vec::new();
    for e in
        std::fs::read_dir(results).with_context(|| format!("cannot read {}", results.display()))?
    {
        let path = e?.path().join("summary.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let v: Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
        if v.get("regime_counts").is_some() && v.get("instances").is_some() {
            out.push(v);
        }
    }
    out.sort_by(|a, b| {
        a["instances"]
            .as_u64()
            .cmp(&b["instances"].as_u64())
            .then(a["scenario"].as_str().cmp(&b["scenario"].as_str()))
    });
    Ok(out)
}

/// "0.2..1.8 (9)" for an axis of `summary.json`.
fn axis_text(a: &Value) -> String {
    let values: Vec<f64> = a["values"]
        .as_array()
        .map(|v| v.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    match values[..] {
        [] => format!("{} (none)", a["param"].as_str().unwrap_or("?")),
        [x] => format!("{} {x}", a["param"].as_str().unwrap_or("?")),
        _ => format!(
            "{} {}..{} ({})",
            a["param"].as_str().unwrap_or("?"),
            values[0],
            values[values.len() - 1],
            values.len()
        ),
    }
}

/// 117810 → "117 810".
fn thousands(n: u64) -> String {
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

/// The table of shipped sweeps: scenario, grid, horizon, instances, wall time, regimes, and
/// the share settled by the horizon (speed and walls, `model::settled`).
pub fn sweeps_table(summaries: &[Value]) -> String {
    let mut out = String::from(
        "| scenario | grid | horizon | instances | wall time | regimes | settled by the horizon |\n|---|---|---|---|---|---|---|\n",
    );
    for s in summaries {
        let grid: Vec<String> = s["axes"]
            .as_array()
            .map(|a| a.iter().map(axis_text).collect())
            .unwrap_or_default();
        let conditions: Vec<&str> = s["robust"]["conditions"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        let grid = if conditions.is_empty() {
            grid.join(" × ")
        } else {
            format!(
                "{} (conditions: {})",
                grid.join(" × "),
                conditions.join(", ")
            )
        };
        let regimes: Vec<String> = s["regime_counts"]
            .as_object()
            .map(|m| {
                m.iter()
                    .map(|(k, v)| format!("{} {k}", thousands(v.as_u64().unwrap_or(0))))
                    .collect()
            })
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "| `{}.json` | {grid} | {} s | {} | {:.1} s | {} | {:.1} % |",
            s["scenario"].as_str().unwrap_or("?"),
            s["horizon_s"].as_f64().unwrap_or(f64::NAN),
            thousands(s["instances"].as_u64().unwrap_or(0)),
            s["seconds"].as_f64().unwrap_or(f64::NAN),
            regimes.join(", "),
            100.0 * s["settled_share"].as_f64().unwrap_or(f64::NAN)
        );
    }
    out
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// "kp = 0.9, kd = 0.3" of a design's `values` object.
fn design(values: &Value) -> String {
    values
        .as_object()
        .map(|m| {
            m.iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default()
}

/// The recommendation's demand on its actuator in words, from the summary's
/// `decision.actuator` (None where there is no recommendation).
pub fn actuator_text(a: &Value) -> Option<String> {
    if a.is_null() {
        return None;
    }
    Some(format!(
        "its EM command sits at the cap on a median {:.0} % (at most {:.0} %) of the final quarter's steps at the conditions where it meets the requirements; it carries f_EM = {:.3} of the work, at a mean control power of {:.0} W",
        100.0 * f(&a["em_saturated_median"]),
        100.0 * f(&a["em_saturated_max"]),
        f(&a["f_em"]),
        f(&a["mean_p_ctrl"])
    ))
}

/// "weighted mean of the regret in control power … (weight 0.5) and …": the objective's
/// scores in words, from the summary's `objective.weights` (normalised, in order).
fn objective_text(objective: &Value) -> String {
    let parts: Vec<String> = objective["weights"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|w| {
            let name = w[0].as_str().unwrap_or("?");
            let meaning = fre_explore::decision::scores::ScoreName::from_name(name)
                .map_or(name, |s| s.meaning());
            format!("{meaning} (weight {:.3})", f(&w[1]))
        })
        .collect();
    match parts.len() {
        1 => parts[0].clone(),
        _ => format!("weighted mean of the {}", parts.join(" and the ")),
    }
}

/// The decision headline of one sweep's `summary.json`: the question, the recommendation and
/// its near-equivalents, edges and plateaus, the refinement, the smallest margins, the
/// confidence, and what each stage cost beside the sweep.
pub fn decision_headline(s: &Value) -> String {
    let d = &s["decision"];
    let mut out = String::new();
    let name = s["scenario"].as_str().unwrap_or("?");
    if d.is_null() {
        let _ = writeln!(out, "`{name}` has no decision.");
        return out;
    }
    let h = &d["confidence"]["horizon"];
    let _ = writeln!(
        out,
        "**The question** (`{name}.json`'s `decision`): a gain pair meets the requirements at a condition when its run is {}; pick the pair that meets them at the largest share of the operating envelope, then the least {} over the whole envelope (a failed condition counts as the worst), near-equivalent within {} in share and {} in score (`crates/explore/src/decision/scores.rs` has the formulas). Of the grid's {} cells, {} had not settled by {} s (their walls still warming, `model::settled`); each ran again with its horizon doubled until it settled{}, the longest to {} s ({} still unsettled at the {} s maximum). The envelope is {} of the {} conditions.\n",
        d["requirements"].as_str().unwrap_or("?"),
        objective_text(&d["objective"]),
        f(&d["objective"]["share_tolerance"]),
        f(&d["objective"]["score_tolerance"]),
        thousands(s["instances"].as_u64().unwrap_or(0)),
        thousands(h["unsettled_at_sweep_horizon"].as_u64().unwrap_or(0)),
        f(&h["sweep_horizon_s"]),
        match h["structure_cells"].as_u64().unwrap_or(0) {
            0 => String::new(),
            n => format!(
                " (and the structures' own designs, {} cells more, ran the same way)",
                thousands(n)
            ),
        },
        f(&h["longest_s"]),
        h["unsettled_at_max"].as_u64().unwrap_or(0),
        f(&h["max_s"]),
        d["envelope"].as_u64().unwrap_or(0),
        d["conditions"].as_u64().unwrap_or(0)
    );
    if let Some(why) = d["no_answer"].as_str() {
        let _ = writeln!(out, "**No answer**: {why}.\n");
        return out;
    }
    // Each score by its name in the summary (the serde field is the scenario name), from the
    // one table of scores (`ScoreName`); a CVaR in rad/s at two decimals, a regret at three.
    let scores_of = |e: &Value| -> String {
        ScoreName::ALL
            .iter()
            .map(|n| match n {
                ScoreName::CvarEpsOmega => format!("{:.2}", f(&e[n.name()])),
                _ => format!("{:.3}", f(&e[n.name()])),
            })
            .collect::<Vec<_>>()
            .join(" | ")
    };
    let row = |e: &Value| {
        format!(
            "| {} | {} of {} ({:.1} %; {:.1} % of the range) | {} | {:.4} | {} |",
            design(&e["values"]),
            e["meets"].as_u64().unwrap_or(0),
            d["envelope"].as_u64().unwrap_or(0),
            100.0 * f(&e["share"]),
            percent_of_range(&e["meets"], d),
            scores_of(e),
            f(&e["score"]),
            e["uncertainty"]
                .as_f64()
                .map_or("–".to_string(), |u| format!("{u:.4}"))
        )
    };
    let rec: Vec<&Value> = d["recommended"]
        .as_array()
        .map(|a| a.iter().collect())
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "**The answer: {}**{}, with {} near-equivalent designs:\n",
        rec.iter()
            .map(|e| design(&e["values"]))
            .collect::<Vec<_>>()
            .join(" and "),
        if rec.len() > 1 {
            " (recommended together: their scores tie or differ by less than their combined numerical uncertainty)"
        } else {
            ""
        },
        d["near_equivalent"]
            .as_array()
            .map_or(0, |a| a.len().saturating_sub(rec.len()))
    );
    let labels: Vec<&str> = ScoreName::ALL.iter().map(|n| n.label()).collect();
    let _ = writeln!(
        out,
        "| design | meets at | {} | score | ± (dt/2) |\n|---|---|{}---|---|",
        labels.join(" | "),
        "---|".repeat(labels.len())
    );
    for e in d["near_equivalent"].as_array().into_iter().flatten() {
        let _ = writeln!(out, "{}", row(e));
    }
    out.push('\n');
    if let Some(text) = actuator_text(&d["actuator"]) {
        let _ = writeln!(out, "**What it asks of the actuator**: {text}.\n");
    }
    let notes: Vec<&str> = d["edges"]
        .as_array()
        .into_iter()
        .flatten()
        .chain(d["plateaus"].as_array().into_iter().flatten())
        .filter_map(Value::as_str)
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "Edges and plateaus: {}.\n", notes.join("; "));
    }
    let r = &d["refinement"];
    if !r.is_null() {
        let _ = writeln!(
            out,
            "Refined off the grid ({} rounds, {} candidates, each at every envelope condition): from {} to {}, share {:.1} → {:.1} %, score {:.4} → {:.4}; {}.\n",
            r["rounds"],
            r["candidates"],
            design(&r["from"]),
            design(&r["to"]),
            100.0 * f(&r["from_scores"]["share"]),
            100.0 * f(&r["to_scores"]["share"]),
            f(&r["from_scores"]["score"]),
            f(&r["to_scores"]["score"]),
            r["stopped"].as_str().unwrap_or("?")
        );
    }
    let rec_design = rec
        .first()
        .map(|e| e["design"].clone())
        .unwrap_or(Value::Null);
    let margins: Vec<String> = d["margins"]["smallest"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|m| m["design"] == rec_design)
        .map(|m| {
            let unit = Params::unit_of(m["along"].as_str().unwrap_or(""));
            let requirement = m["requirement"].as_str().unwrap_or("?").replace('_', " ");
            format!(
                "{requirement} {}{:+.2} {unit} (at {})",
                if m["at_least"] == true { "≥ " } else { "" },
                f(&m["margin"]),
                m["at"].as_str().unwrap_or("?")
            )
        })
        .collect();
    if !margins.is_empty() {
        let _ = writeln!(
            out,
            "**Its smallest margins** (`margins.csv`; how far past the envelope's edge it holds, negative where it fails inside): {}.\n",
            margins.join(", ")
        );
    }
    let c = &d["confidence"];
    let mut conf = vec![match h["same_at_double_max"].as_bool() {
        Some(true) => "doubling the horizon's maximum leaves the answer as it is".to_string(),
        Some(false) => "doubling the horizon's maximum changes the answer".to_string(),
        None => "the horizon was not extended".to_string(),
    }];
    if let Some(x) = c.get("dt_check").filter(|x| !x.is_null()) {
        let names = |v: &Value| {
            v.as_array()
                .into_iter()
                .flatten()
                .map(design)
                .collect::<Vec<_>>()
                .join("; ")
        };
        conf.push(format!(
            "at dt/2 with the governor's sample period held at {} s (every design at every envelope condition, the reference recomputed) the scores move by a median {:.4} and at most {:.4}, the recommendation's by {:.4}, and the recommended set {}",
            f(&x["t_s_s"]),
            f(&x["median_uncertainty"]),
            f(&x["max_uncertainty"]),
            f(&x["recommended_uncertainty"]),
            if x["same_set"] == true {
                "is the same".to_string()
            } else {
                format!("changes to {}", names(&x["recommended_at_half"]))
            }
        ));
    }
    for n in c["numerics"].as_array().into_iter().flatten() {
        let stays = n["stays"]
            .as_array()
            .map_or(0, |a| a.iter().filter(|x| x == &&Value::Bool(true)).count());
        let all = n["stays"].as_array().map_or(0, |a| a.len());
        conf.push(format!(
            "at {} the recommendation {} ({stays} of the {all} checked designs stay in the set; the best of them there: {})",
            n["variant"].as_str().unwrap_or("?"),
            if n["recommendation_stays"] == true { "stays" } else { "does not stay" },
            design(&n["best"])
        ));
    }
    if !c["model"].is_null() {
        conf.push(format!(
            "under {} draws of the open parameters jittered by ±{} % it stays the best in {:.0} % of them",
            c["model"]["draws"],
            100.0 * f(&c["model"]["jitter"]),
            100.0 * f(&c["model"]["recommendation_share"])
        ));
    }
    let _ = writeln!(out, "**Confidence**: {}.\n", conf.join("; "));
    let k = &d["cost"];
    let stage = |v: &Value| {
        format!(
            "{} runs, {:.1} s",
            thousands(v["runs"].as_u64().unwrap_or(0)),
            f(&v["seconds"])
        )
    };
    let stages: Vec<String> = fre_explore::decision::DecisionCost::default()
        .stages()
        .iter()
        .map(|(key, words, _)| format!("{words} {}", stage(&k[key])))
        .collect();
    let _ = writeln!(
        out,
        "**What it cost** ({}): the sweep {} runs, {:.1} s; {}.",
        s["backend"].as_str().unwrap_or("?"),
        thousands(s["instances"].as_u64().unwrap_or(0)),
        f(&s["seconds"]),
        stages.join("; ")
    );
    out
}

/// The first crossing of boundary `name` of a summary at `across` (the nearest column).
fn crossing(s: &Value, name: &str, across: f64) -> Option<(f64, f64)> {
    s["boundaries"][name]["points"]
        .as_array()?
        .iter()
        .filter(|p| p["crossing"] == 0)
        .min_by(|a, b| {
            (f(&a["across"]) - across)
                .abs()
                .total_cmp(&(f(&b["across"]) - across).abs())
        })
        .map(|p| (f(&p["refined"]), f(&p["analytic"])))
}

/// The gain grid's knee and the regime map's boundaries at its slice, from the two summaries.
pub fn maps_paragraph(gains: &Value, map: &Value) -> String {
    let mut out = String::new();
    let steady = gains["regime_counts"]["steady"].as_u64().unwrap_or(0);
    let k = &gains["knee"];
    let verdict = match gains["knee_verdict"]["reason"].as_str() {
        Some(why) => format!("; {why}"),
        None => format!(
            "; it stands {:.2} from the front's chord, a distinct knee",
            f(&gains["knee_verdict"]["distance"])
        ),
    };
    let _ = write!(
        out,
        "On the paper's 9 × 8 grid at {} s, {steady} pairs are steady and the knee of their front is {} (E_ctrl {:.0} J, ε_ω {:.3} rad/s; front of {}{verdict}), not the paper's Kp = 0.8, Kd = 0.15",
        f(&gains["horizon_s"]),
        design(&k["values"]),
        f(&k["e_ctrl"]),
        f(&k["eps_omega"]),
        gains["pareto_front_size"],
    );
    let u = &gains["knee_unfiltered"];
    if !u.is_null() && u["index"] != k["index"] {
        let _ = write!(
            out,
            "; the front of every pair would put it at {}, a design that is {}",
            design(&u["values"]),
            u["regime"].as_str().unwrap_or("?")
        );
    }
    out.push_str(". ");
    let t = f(&map["slice"][Role::Source.param()]);
    let load = f(&map["slice"][Role::Load.param()]);
    if let Some((sim, analytic)) = crossing(map, "stall", t) {
        let _ = write!(
            out,
            "On the regime map ({} s), at T_source = {t} °C the stall boundary (bisected on `stalled`) is tau0* = {sim:.2} N m, against {analytic:.2} N m from the analytic condition (40), the load the rotor cannot start against. ",
            f(&map["horizon_s"])
        );
    }
    if let Some((sim, analytic)) = crossing(map, "underspeed", t) {
        let _ = write!(
            out,
            "The underspeed region begins at {sim:.2} N m, below the {analytic:.2} N m of Section 9.1's steady-state condition (full EM assist meets the demand at ω_target); the reproduction section above splits that gap into the proportional droop and the EM authority the raw derivative spends. "
        );
    }
    if let Some((sim, analytic)) = crossing(map, "collapse", load) {
        let _ = write!(
            out,
            "At tau0 = {load} N m the collapse boundary (bisected on `collapsed`) is T_source* = {sim:.1} °C, against {analytic:.1} °C from the settled walls at t_min."
        );
    }
    out.push('\n');
    out
}

/// The smallest margin of design `design` among a decision's `margins.smallest`, in words.
fn smallest_margin(d: &Value, design: &Value) -> String {
    d["margins"]["smallest"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|m| &m["design"] == design)
        .min_by(|a, b| f(&a["margin"]).total_cmp(&f(&b["margin"])))
        .map_or("–".into(), |m| {
            let unit = Params::unit_of(m["along"].as_str().unwrap_or(""));
            format!(
                "{} {}{:+.2} {unit} at {}",
                m["requirement"].as_str().unwrap_or("?").replace('_', " "),
                if m["at_least"] == true { "≥ " } else { "" },
                f(&m["margin"]),
                m["at"].as_str().unwrap_or("?")
            )
        })
}

/// The governor structures of one sweep's decision: what each covers, its recommendation and
/// what that costs, and its best share at each value of the `by` axis (the EM torque cap).
pub fn governor_section(s: &Value) -> String {
    let d = &s["decision"];
    let mut out = String::new();
    let structures = d["structures"].as_array().cloned().unwrap_or_default();
    if structures.is_empty() {
        return "The scenario's decision names no structures.\n".into();
    }
    let _ = writeln!(
        out,
        "Over the {} conditions of `{}.json` (T_source × tau0), {} of them in the envelope (some design steady there, its cells run until settled), each structure answered on its own against the same envelope and the same per-condition best (regrets comparable across structures):\n",
        d["conditions"],
        s["scenario"].as_str().unwrap_or("?"),
        d["envelope"]
    );
    out.push_str("| structure | designs | conditions some design of it holds | recommended | meets at (of the envelope; of the range) | score | f_EM | mean P_ctrl | at the cap, at most | smallest margin |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for st in &structures {
        let Some(e) = st["recommended"].get(0) else {
            let _ = writeln!(
                out,
                "| {} | {} | 0 | none | – | – | – | – | – | – |",
                st["name"].as_str().unwrap_or("?"),
                st["designs"]
            );
            continue;
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} ({:.0} %) | {} | {} ({:.1} %; {:.1} % of the range) | {:.3} | {:.3} | {:.0} W | {:.0} % | {} |",
            st["name"].as_str().unwrap_or("?"),
            st["designs"],
            st["covered"],
            100.0 * f(&st["covered_share"]),
            design(&e["values"]),
            e["meets"],
            100.0 * f(&e["share"]),
            percent_of_range(&e["meets"], d),
            f(&e["score"]),
            f(&st["actuator"]["f_em"]),
            f(&st["actuator"]["mean_p_ctrl"]),
            100.0 * f(&st["actuator"]["em_saturated_max"]),
            smallest_margin(d, &e["design"])
        );
    }
    let by = d["by"].as_str();
    let values: Vec<f64> = structures[0]["by_value"]
        .as_array()
        .map(|a| a.iter().map(|b| f(&b["value"])).collect())
        .unwrap_or_default();
    if !values.is_empty() {
        let axis = by.unwrap_or("tau_em_max");
        let _ = write!(out, "\nThe best design of each structure at each {axis} (its share of the envelope, and its f_EM: the price of the EM authority):\n\n| structure |");
        for v in &values {
            let _ = write!(out, " {axis} = {v} |");
        }
        out.push_str("\n|---|");
        out.push_str(&"---|".repeat(values.len()));
        out.push('\n');
        for st in &structures {
            let _ = write!(out, "| {} |", st["name"].as_str().unwrap_or("?"));
            for b in st["by_value"].as_array().into_iter().flatten() {
                match b["best"].get("share") {
                    Some(share) => {
                        let _ = write!(
                            out,
                            " {:.0} % (f_EM {:.2}) |",
                            100.0 * f(share),
                            f(&b["f_em"])
                        );
                    }
                    None => out.push_str(" – |"),
                }
            }
            out.push('\n');
        }
        out.push('\n');
        let needs: Vec<String> = structures
            .iter()
            .map(|st| {
                let name = st["name"].as_str().unwrap_or("?");
                let rows = st["by_value"].as_array().cloned().unwrap_or_default();
                match rows.iter().find(|b| f(&b["best"]["share"]) >= 1.0) {
                    Some(b) => format!("{name} holds the whole envelope from {axis} = {} on", f(&b["value"])),
                    None => {
                        let best = rows
                            .iter()
                            .filter(|b| b["best"].is_object())
                            .max_by(|a, b| f(&a["best"]["share"]).total_cmp(&f(&b["best"]["share"])));
                        match best {
                            Some(b) if b["best"].is_object() => format!(
                                "{name} does not with any cap swept (at best {:.0} %, at {axis} = {})",
                                100.0 * f(&b["best"]["share"]),
                                f(&b["value"])
                            ),
                            _ => format!("{name} meets the requirements nowhere"),
                        }
                    }
                }
            })
            .collect();
        let _ = writeln!(
            out,
            "The actuator each needs to hold the envelope: {}.",
            needs.join("; ")
        );
    }
    out
}

/// `meets` conditions as a percentage of the decision `d`'s whole range of conditions.
fn percent_of_range(meets: &Value, d: &Value) -> f64 {
    100.0 * meets.as_f64().unwrap_or(0.0) / d["conditions"].as_f64().unwrap_or(1.0).max(1.0)
}

/// "m conditions, a % of the envelope (E) and b % of the stated range (C)".
fn shares(m: u64, envelope: u64, range: u64) -> String {
    let pct = |n: u64| 100.0 * m as f64 / n.max(1) as f64;
    format!(
        "{m} conditions, {:.1} % of the envelope ({envelope}) and {:.1} % of the stated operating range ({range})",
        pct(envelope),
        pct(range)
    )
}

/// The structure answer that leads the README, from the headline scenario's decision
/// (`decision.structures`): the best structure and its gains, its share of the envelope and of
/// the stated range, its demand on the actuator and whether its set holds at dt/2; then the
/// paper's P-D governor at its best gains (the decision's own answer, over the grid); then every
/// structure's row.
pub fn structure_headline(s: &Value) -> String {
    let d = &s["decision"];
    let name = s["scenario"].as_str().unwrap_or("?");
    let mut out = String::new();
    let count = |v: &Value| v.as_u64().unwrap_or(0);
    let (envelope, range) = (count(&d["envelope"]), count(&d["conditions"]));
    let structures = d["structures"].as_array().cloned().unwrap_or_default();
    let best_names: Vec<&str> = d["best_structures"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_str)
        .collect();
    let best = best_names
        .first()
        .and_then(|b| structures.iter().find(|x| x["name"] == *b));
    let Some((best, rec)) = best.and_then(|b| b["recommended"].get(0).map(|r| (b, r))) else {
        let _ = writeln!(
            out,
            "No structure of `{name}.json`'s decision meets the requirements anywhere: {}.",
            d["no_answer"]
                .as_str()
                .unwrap_or("none names a design that does")
        );
        return out;
    };
    let unordered = if best_names.len() > 1 {
        format!(
            " (with {}: closer than their numerical uncertainty, so not ordered)",
            best_names[1..].join(", ")
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        out,
        "**The best structure: {}{unordered}, at {}{}.** On `{name}.json`'s {range} conditions and its actuator (requirements: {}), it meets the requirements at {}.{} {}.\n\n![Where each structure holds the requirements over the operating range: its recommended design, another of its designs, none of them](results/{name}/structures.png)\n",
        best["name"].as_str().unwrap_or("?"),
        design(&rec["values"]),
        unordered_designs(&best["recommended"]),
        d["requirements"].as_str().unwrap_or("?"),
        shares(count(&rec["meets"]), envelope, range),
        actuator_text(&best["actuator"]).map_or(String::new(), |t| format!(" {}.", capitalised(&t))),
        match best["same_at_half"].as_bool() {
            Some(true) => "Its recommended set is the same at dt/2 with the governor's rate held",
            Some(false) => "Its recommended set CHANGES at dt/2 with the governor's rate held",
            None => "No dt check was run",
        },
    );
    if let Some(p) = d["recommended"].get(0) {
        let ratio = count(&rec["meets"]) as f64 / count(&p["meets"]).max(1) as f64;
        let _ = writeln!(
            out,
            "**The paper's governor** (P-D, raw derivative), at its best gains on the grid's {} Kp × Kd pairs, {}{}: it meets the same requirements at {}. The best structure holds {ratio:.1}× as many conditions. The decision below asks the paper's question, the gain pair, against the same envelope.\n",
            count(&d["grid_designs"]),
            design(&p["values"]),
            unordered_designs(&d["recommended"]),
            shares(count(&p["meets"]), envelope, range)
        );
    }
    let edges: Vec<String> = structures
        .iter()
        .filter_map(|st| {
            let e: Vec<&str> = st["edges"]
                .as_array()?
                .iter()
                .filter_map(Value::as_str)
                .collect();
            (!e.is_empty())
                .then(|| format!("{}: {}", st["name"].as_str().unwrap_or("?"), e.join(", ")))
        })
        .collect();
    if !edges.is_empty() {
        let _ = writeln!(
            out,
            "On the ends of each structure's gain lists (where a finer or wider grid could move the answer; an end that defines a structure, as kd = 0 for PI, is listed too): {}.\n",
            edges.join("; ")
        );
    }
    out.push_str(&governor_section(s));
    out
}

/// " (and kp = 0.9, kd = 0.325, not ordered against it: closer than their numerical
/// uncertainty)" for a recommended set of more than one design; "" for one.
fn unordered_designs(recommended: &Value) -> String {
    let others: Vec<String> = recommended
        .as_array()
        .into_iter()
        .flatten()
        .skip(1)
        .map(|e| design(&e["values"]))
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

/// `docs` (the README and its guides) with the sections rendered from the summaries under
/// `results`, each section in the one document that holds its markers.
pub fn render(docs: &[String], results: &Path) -> Result<Vec<String>> {
    let summaries = sweep_summaries(results)?;
    let table = sweeps_table(&summaries);
    let headline = summaries
        .iter()
        .find(|s| s["scenario"] == HEADLINE_SCENARIO)
        .map(decision_headline)
        .unwrap_or_else(|| format!("results/{HEADLINE_SCENARIO}/summary.json is missing.\n"));
    let named = |name: &str| summaries.iter().find(|s| s["scenario"] == name);
    let maps = match (named("gains"), named("regime_map")) {
        (Some(g), Some(m)) => maps_paragraph(g, m),
        _ => "results/gains or results/regime_map is missing.\n".into(),
    };
    let governor = named(GOVERNOR_SCENARIO)
        .map(governor_section)
        .unwrap_or_else(|| format!("results/{GOVERNOR_SCENARIO}/summary.json is missing.\n"));
    let structures = named(HEADLINE_SCENARIO)
        .map(structure_headline)
        .unwrap_or_else(|| format!("results/{HEADLINE_SCENARIO}/summary.json is missing.\n"));
    let mut sections = vec![
        (SWEEPS, table),
        (STRUCTURES, structures),
        (DECISION, headline),
        (MAPS, maps),
        (GOVERNOR, governor),
        (PRODUCTS, products_table()),
    ];
    for (folder, section) in BENCH_TABLES {
        let path = results.join(folder).join("table.md");
        let body = std::fs::read_to_string(&path)
            .unwrap_or_else(|_| format!("results/{folder}/table.md is missing.\n"));
        sections.push((section, body));
    }
    let mut docs = docs.to_vec();
    for (section, body) in sections {
        let holders: Vec<usize> = (0..docs.len())
            .filter(|&k| section.current(&docs[k]).is_some())
            .collect();
        let [k] = holders[..] else {
            anyhow::bail!(
                "{} documents hold the markers {} … {}: one must",
                holders.len(),
                section.begin,
                section.end
            );
        };
        docs[k] = section
            .replace(&docs[k], &body)
            .expect("the markers were found");
    }
    Ok(docs)
}
