//! The sections of the README and docs/ written from the committed results, so that every
//! number they quote from a shipped sweep is fre's: the table of shipped sweeps (from each
//! `results/<name>/summary.json`), the decision headline (from the design space's) and the
//! benchmark scripts' tables (each `results/<script>/table.md`, copied as it is).
//! `fre readme` rewrites them; a test renders them again and compares.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use fre_explore::axis::Role;
use fre_explore::decision::Decision;
use serde::Deserialize;
use serde_json::Value;

use crate::text::decision_text::{
    structures_markdown, structures_table, thousands, DecisionWords, SweepFacts,
};
use crate::text::readme::Section;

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
    for p in crate::products::registry::Product::ALL {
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

/// The decision of one sweep's `summary.json`, read back into the type it was written from.
pub fn decision_of(s: &Value) -> Result<Option<Decision>> {
    let name = s["scenario"].as_str().unwrap_or("?");
    if s["decision"].is_null() {
        return Ok(None);
    }
    Decision::deserialize(&s["decision"])
        .map(Some)
        .with_context(|| format!("results/{name}/summary.json: its `decision` does not read back"))
}

/// The decision headline of one sweep's `summary.json` (`decision_text`): the question, the
/// recommendation and its near-equivalents, edges and plateaus, the pattern search, the
/// smallest margins, the confidence, and what each stage cost beside the sweep.
pub fn decision_headline(s: &Value) -> Result<String> {
    let name = s["scenario"].as_str().unwrap_or("?");
    Ok(match decision_of(s)? {
        Some(d) => headline_of(&d, s),
        None => format!("`{name}` has no decision.\n"),
    })
}

/// The headline of `decision`, read back from the summary `s`.
fn headline_of(decision: &Decision, s: &Value) -> String {
    DecisionWords {
        decision,
        sweep: SweepFacts {
            scenario: s["scenario"].as_str().unwrap_or("?"),
            instances: s["instances"].as_u64().unwrap_or(0),
            backend: s["backend"].as_str().unwrap_or("?"),
            seconds: f(&s["seconds"]),
        },
    }
    .markdown()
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

/// `docs` (the README and its guides) with the sections rendered from the summaries under
/// `results`, each section in the one document that holds its markers.
pub fn render(docs: &[String], results: &Path) -> Result<Vec<String>> {
    let summaries = sweep_summaries(results)?;
    let table = sweeps_table(&summaries);
    let named = |name: &str| summaries.iter().find(|s| s["scenario"] == name);
    let maps = match (named("gains"), named("regime_map")) {
        (Some(g), Some(m)) => maps_paragraph(g, m),
        _ => "results/gains or results/regime_map is missing.\n".into(),
    };
    // A scenario's summary with its decision, read back once, or the line saying why there is
    // none.
    let read = |scenario: &str| -> Result<std::result::Result<(&Value, Decision), String>> {
        Ok(match named(scenario) {
            None => Err(format!("results/{scenario}/summary.json is missing.\n")),
            Some(s) => decision_of(s)?
                .map(|d| (s, d))
                .ok_or_else(|| format!("`{scenario}` has no decision.\n")),
        })
    };
    let design_space = read(HEADLINE_SCENARIO)?;
    let headline = match &design_space {
        Ok((s, d)) => headline_of(d, s),
        Err(why) => why.clone(),
    };
    let structures = match &design_space {
        Ok((_, d)) => structures_markdown(d, HEADLINE_SCENARIO),
        Err(why) => why.clone(),
    };
    let governor = match read(GOVERNOR_SCENARIO)? {
        Ok((_, d)) => structures_table(&d, GOVERNOR_SCENARIO),
        Err(why) => why,
    };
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
