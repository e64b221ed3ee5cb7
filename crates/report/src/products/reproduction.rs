//! `results/reproduction/REPORT.md`: for each model (the paper's, and the amended one where a
//! fit exists) the table of claims, then both side by side with their calibrated values, then
//! the evidence for every claim not reproduced, including what the calibration's candidates
//! say about it (`results/calibration/<model>/claims.json`).

use std::fmt::Write as _;

use serde_json::Value;

use crate::text::claim_text::Claim;
use fre_paper::reproduce::{Robustness, UnderspeedCause};

/// Four significant digits, as the scenario files carry the calibrated values.
pub fn significant4(x: f64) -> f64 {
    format!("{x:.3e}").parse().unwrap_or(x)
}

/// One model's reproduction.
pub struct ModelReport {
    /// "paper" or "amended": names its calibration folder.
    pub model: &'static str,
    pub title: &'static str,
    /// The scenario the claims were evaluated on.
    pub scenario: String,
    pub claims: Vec<Claim>,
    /// The traces picture, relative to REPORT.md.
    pub traces: String,
    /// `results/calibration/<model>/best.json` and `claims.json`, when present.
    pub best: Option<Value>,
    pub tallies: Option<Value>,
    /// The 10.1 group under jitters of the calibrated values: (what was jittered, result).
    pub robustness: Vec<(String, Robustness)>,
    /// Why the underspeed onset lies below Section 9.1's load (the paper's model only).
    pub underspeed: Option<UnderspeedCause>,
}

/// The underspeed onset's cause in words, with the numbers: the droop and the derivative's
/// saturation, each the gap a variant without it closes.
pub fn underspeed_text(u: &UnderspeedCause) -> String {
    let show =
        |x: Option<f64>| x.map_or("none up to 20 N m".to_string(), |v| format!("{v:.2} N m"));
    let mut s = format!(
        "At T_source = {} °C over {} s the underspeed region (`below_band`, bisected) begins at {} with the paper's P-D governor (Kp 0.8, Kd 0.2, raw derivative); with integral action added (ki = {} N m/rad, anti-windup, MODEL.md step 12) at {}, and with it but without the derivative (Kd = 0) at {}; Section 9.1's steady-state condition puts it at {:.2} N m.",
        u.t_source,
        u.horizon_s,
        show(u.pd),
        u.ki,
        show(u.pid),
        show(u.pi),
        u.analytic
    );
    if let (Some(pd), Some(pid), Some(pi)) = (u.pd, u.pid, u.pi) {
        let _ = write!(
            s,
            " So {:.2} N m of the onset's shortfall is the proportional droop, which integral action removes, and {:.2} N m is EM authority the raw derivative spends on the pulsing base torque, driving the command to its cap",
            pid - pd,
            pi - pid
        );
        if let Some(f) = u.pid_filtered {
            let _ = write!(
                s,
                "; a filtered derivative ({} s) gives {:.2} N m of it back (onset {f:.2} N m with integral action)",
                u.filter_s,
                f - pid
            );
        }
        s.push('.');
    }
    if let Some(f) = u.pd_filtered {
        let _ = write!(
            s,
            " Without integral action the filter alone moves the onset to {f:.2} N m: the raw derivative's clipped answer to each pulse had been lifting the mean EM torque, offsetting part of the droop."
        );
    }
    s
}

/// A `|` inside a cell (|ω − ω_target|) would end the cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "reproduced"
    } else {
        "not reproduced"
    }
}

/// The claims table of one model (the rows [`verdicts_of_report`] reads).
pub fn claims_table(claims: &[Claim]) -> String {
    let mut out = String::from(
        "| § | paper's claim | fre measures | tolerance | verdict |\n|---|---|---|---|---|\n",
    );
    for c in claims {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            cell(c.section),
            cell(c.statement),
            cell(&c.measured),
            cell(&c.tolerance),
            verdict(c.reproduced)
        );
    }
    let n_ok = claims.iter().filter(|c| c.reproduced).count();
    let _ = writeln!(out, "\n{n_ok} of {} claims reproduced.", claims.len());
    out
}

/// "met by K of N candidates (lowest score s); never together with: a, b".
fn calibration_evidence(m: &ModelReport, id: &str) -> Option<String> {
    let best = m.best.as_ref()?;
    let tally = m
        .tallies
        .as_ref()?
        .get("tallies")?
        .as_array()?
        .iter()
        .find(|t| t["id"] == id)?;
    let n = best["candidates"].as_u64()?;
    let met_by = tally["met_by"].as_u64()?;
    let never: Vec<&str> = tally["never_met_with"]
        .as_array()?
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    let mut s = if met_by == 0 {
        format!(
            "no candidate of the calibration ({n} over the ranges of scenarios/calibration.json) meets it; the lowest score is {:.2} tolerances",
            tally["lowest_score"].as_f64()?
        )
    } else {
        format!("{met_by} of the calibration's {n} candidates meet it")
    };
    if met_by > 0 && !never.is_empty() {
        let _ = write!(s, ", but none of them also meets {}", never.join(", "));
    }
    Some(s)
}

/// REPORT.md for `models` (the paper's first).
pub fn report_markdown(models: &[ModelReport], backend: &str) -> String {
    let mut out = String::from("# Reproduction of the paper's Section 10\n\n");
    let _ = writeln!(
        out,
        "Generated by `fre reproduce` on {backend}. Each row is one claim of the paper (Section 10, with 6.4 and 7.2), the value fre measures, the tolerance the verdict uses, and the verdict. The open parameters of each scenario were found by `fre calibrate` (scenarios/calibration.json; results/calibration/).\n"
    );
    for m in models {
        let _ = writeln!(out, "## {} ({})\n", m.title, m.scenario);
        out.push_str(&claims_table(&m.claims));
        out.push('\n');
    }
    if models.len() > 1 {
        out.push_str(&side_by_side(models));
    }
    out.push_str(&trade_off(models));
    out.push_str(&robustness(models));
    if let Some(u) = models.first().and_then(|m| m.underspeed.as_ref()) {
        out.push_str(
            "## Why underspeed begins below Section 9.1's load

",
        );
        out.push_str(&underspeed_text(u));
        out.push_str(
            "

",
        );
    }
    out.push_str("## Claims and targets\n\nThe claims table (`explore::claims`), from which every verdict above and every calibration score is read: a claim is met when each of its parts meets its target; the calibration scores a miss by the formula, in tolerances of x, the measured value (x is 1 or 0 for a property that holds or not).\n\n");
    out.push_str(&fre_paper::claims::markdown_table());
    out.push('\n');
    out.push_str("## Why the others are not\n\n");
    out.push_str("Each claim's evidence: what the run shows, then what the calibration's candidates show (a claim no candidate meets together with another cannot be met with it anywhere in the searched ranges).\n\n");
    for m in models {
        let _ = writeln!(out, "### {}\n", m.title);
        for c in m.claims.iter().filter(|c| !c.reproduced) {
            let _ = write!(out, "- **{} — {}**: {}", c.section, c.statement, c.evidence);
            if let Some(e) = calibration_evidence(m, c.id) {
                let _ = write!(out, ". Calibration: {e}");
            }
            out.push_str(".\n");
        }
        if let Some(front) = m
            .tallies
            .as_ref()
            .and_then(|t| t.get("front"))
            .filter(|f| !f.is_null())
        {
            let claims: Vec<&str> = front["claims"]
                .as_array()
                .map(|a| a.iter().filter_map(|v| v.as_str()).collect())
                .unwrap_or_default();
            if let [a, b] = claims[..] {
                let pts: Vec<String> = front["points"]
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .map(|p| {
                                format!(
                                    "({:.2}, {:.2})",
                                    p[0].as_f64().unwrap_or(f64::NAN),
                                    p[1].as_f64().unwrap_or(f64::NAN)
                                )
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "\nThe calibration's front of the {a} and {b} scores (0 = met; results/calibration/{}/front.csv): {}.\n\n![{a} vs {b} scores of every candidate, {} model](../calibration/{}/front.png)",
                    m.model,
                    pts.join(", "),
                    m.model,
                    m.model
                );
            }
        }
        out.push('\n');
    }
    for m in models {
        let _ = writeln!(
            out,
            "![Section 10.1 traces, {}]({})\n",
            m.title.to_lowercase(),
            m.traces
        );
    }
    out
}

/// What the calibration's priorities trade: per model, the shipped fit (best by priority: the
/// 10.1 group first) beside the candidate that meets the most claims, claim by claim, as the
/// calibration scored them on its own grids.
fn trade_off(models: &[ModelReport]) -> String {
    let mut out = String::new();
    for m in models {
        let Some(best) = &m.best else { continue };
        let count = &best["best_by_count"];
        let (Some(a), Some(b)) = (best["claims"].as_array(), count["claims"].as_array()) else {
            continue;
        };
        if out.is_empty() {
            out.push_str("## What the priorities trade\n\nThe calibration ranks the claims (`priorities` in scenarios/calibration.json: the Section 10.1 group first, every other claim second) and ships the best candidate by that order. Beside it, the candidate that meets the most claims whatever their rank. Verdicts as the calibration scores them, on its own coarser grids (results/calibration/<model>/best.json).\n\n");
        }
        let met = |c: &Value| {
            if c["met"].as_bool() == Some(true) {
                "met"
            } else {
                "missed"
            }
        };
        let _ = writeln!(
            out,
            "### {}\n\n| § | claim | priority | shipped fit (10.1 first) | most claims met |\n|---|---|---|---|---|",
            m.title
        );
        for (x, y) in a.iter().zip(b) {
            let id = x["id"].as_str().unwrap_or("?");
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} |",
                cell(x["section"].as_str().unwrap_or("")),
                cell(x["statement"].as_str().unwrap_or("")),
                best["priorities"][id],
                met(x),
                met(y)
            );
        }
        let _ = writeln!(
            out,
            "| | claims met | | {} of {} | {} of {} |
",
            best["claims_met"],
            a.len(),
            count["claims_met"],
            b.len()
        );
        let gives_up: Vec<&str> = a
            .iter()
            .zip(b)
            .filter(|(x, y)| met(x) == "missed" && met(y) == "met")
            .filter_map(|(x, _)| x["id"].as_str())
            .collect();
        let keeps: Vec<&str> = a
            .iter()
            .zip(b)
            .filter(|(x, y)| met(x) == "met" && met(y) == "missed")
            .filter_map(|(x, _)| x["id"].as_str())
            .collect();
        let list = |v: &[&str]| {
            if v.is_empty() {
                "no claim".to_string()
            } else {
                v.join(", ")
            }
        };
        let loss = |b: &Value| b["loss"].as_f64().unwrap_or(f64::NAN);
        if gives_up.is_empty() && keeps.is_empty() {
            let _ = writeln!(
                out,
                "Both meet the same claims: no candidate of the search meets more, so ranking 10.1 first costs no claim here.\n"
            );
        } else {
            let _ = writeln!(
                out,
                "Against the candidate that meets the most claims, the shipped fit gives up {} and gains {}; its loss is {:.2} against {:.2} (the loss also weighs how far each missed claim is missed, so fewer claims met can still score better).\n",
                list(&gives_up),
                list(&keeps),
                loss(best),
                loss(count)
            );
        }
    }
    out
}

/// How each fit's 10.1 group holds when its calibrated values are jittered.
fn robustness(models: &[ModelReport]) -> String {
    if models.iter().all(|m| m.robustness.is_empty()) {
        return String::new();
    }
    let mut out = String::from("## How robust each fit is

The 10.1 group (speed within 0.4 rad/s after 5 s, walls 420 ± 15 °C, core 480 ± 10 °C) re-run with the fit's calibrated values jittered: each multiplied by (1 + u), u uniform in [−rel, rel], independently per draw (a scrambled Sobol sequence, reproducible).

| model | jittered | ± | draws | 10.1 group met | max \\|ω − ω_target\\| after 5 s | walls | core |\n|---|---|---|---|---|---|---|---|\n");
    for m in models {
        for (what, r) in &m.robustness {
            let _ = writeln!(
                out,
                "| {} | {what} | {:.0} % | {} | {} ({:.0} %) | {:.3}–{:.3} rad/s | {:.1}–{:.1} °C | {:.1}–{:.1} °C |",
                m.title,
                100.0 * r.rel,
                r.draws,
                r.met,
                100.0 * r.met as f64 / r.draws.max(1) as f64,
                r.deviation.0,
                r.deviation.1,
                r.walls.0,
                r.walls.1,
                r.core.0,
                r.core.1
            );
        }
    }
    out.push('\n');
    out
}

/// Both models' verdicts and calibrated values in one table each.
fn side_by_side(models: &[ModelReport]) -> String {
    let mut out = String::from("## Both fits side by side\n\n| § | claim |");
    for m in models {
        let _ = write!(out, " {} |", m.title);
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---|".repeat(models.len()));
    out.push('\n');
    for (i, c) in models[0].claims.iter().enumerate() {
        let _ = write!(out, "| {} | {} |", cell(c.section), cell(c.statement));
        for m in models {
            let _ = write!(
                out,
                " {} |",
                if m.claims[i].reproduced {
                    "met"
                } else {
                    "missed"
                }
            );
        }
        out.push('\n');
    }
    out.push_str("| | claims met |");
    for m in models {
        let _ = write!(
            out,
            " {} of {} |",
            m.claims.iter().filter(|c| c.reproduced).count(),
            m.claims.len()
        );
    }
    out.push_str("\n\nThe calibrated values (— : not searched in that model; the paper's model keeps kd_filter_tau = 0, the raw derivative):\n\n| parameter | searched range |");
    for m in models {
        let _ = write!(out, " {} |", m.title);
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---|".repeat(models.len()));
    out.push('\n');
    let last = models.last().and_then(|m| m.best.as_ref());
    if let Some(Value::Object(params)) = last.map(|b| &b["params"]) {
        for (name, p) in params {
            let _ = write!(
                out,
                "| {name} | {} – {}{} |",
                p["min"].as_f64().map_or("?".into(), |v| v.to_string()),
                p["max"].as_f64().map_or("?".into(), |v| v.to_string()),
                if p["scale"] == "log" { " (log)" } else { "" }
            );
            for m in models {
                let v = m
                    .best
                    .as_ref()
                    .and_then(|b| b["params"][name]["value"].as_f64());
                let _ = write!(
                    out,
                    " {} |",
                    v.map_or("—".into(), |v| format!("{}", significant4(v)))
                );
            }
            out.push('\n');
        }
    }
    out.push_str("| search | |");
    for m in models {
        let b = m.best.as_ref();
        let _ = write!(
            out,
            " {} |",
            b.map_or("not calibrated".into(), |b| format!(
                "{} candidates, {} in {:.0} s, loss {:.2}",
                b["candidates"],
                b["backend"].as_str().unwrap_or("?"),
                b["wall_s"].as_f64().unwrap_or(f64::NAN),
                b["loss"].as_f64().unwrap_or(f64::NAN)
            ))
        );
    }
    out.push_str("\n\n");
    out
}

/// Reads the verdicts of REPORT.md's claims tables, in order (every model's, one after another).
pub fn verdicts_of_report(markdown: &str) -> Vec<bool> {
    markdown
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| §"))
        .filter_map(|l| {
            let cell = l.trim_end_matches('|').rsplit('|').next()?.trim();
            match cell {
                "reproduced" => Some(true),
                "not reproduced" => Some(false),
                _ => None,
            }
        })
        .collect()
}
