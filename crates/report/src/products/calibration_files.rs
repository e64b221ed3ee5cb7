//! The files of `fre calibrate`, per model under `results/calibration/<model>/`: `best.json`
//! (the best candidate, its claims' measures and scores, and where the fit came from),
//! `claims.json` (each claim across all candidates), `front.csv` (two conflicting claims' score
//! front) and `candidates.csv` (every candidate, git-ignored).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::{Map, Value};

use crate::figures::calibration_plot::draw_score_front;
use fre_paper::calibrate::config::{Calibration, Range, Scale};
use fre_paper::calibrate::evidence::{
    conflicting_pair, most_met_together, pair_scores, score_front, tally, ClaimTally, ScoreFront,
};
use fre_paper::calibrate::fitted::{fitted_scenario, scenario_path};
use fre_paper::calibrate::loss::{ClaimMeasures, LOSS_CLAIMS};
use fre_paper::calibrate::Fit;
use fre_store::output_dir::{Owner, StagedDir};
use fre_store::provenance::Provenance;

#[derive(Serialize)]
pub struct ClaimScore {
    pub id: &'static str,
    pub section: &'static str,
    pub statement: &'static str,
    pub score: f64,
    pub met: bool,
}

#[derive(Serialize)]
pub struct SearchedParam<'a> {
    pub value: f64,
    pub min: f64,
    pub max: f64,
    pub scale: Scale,
    pub why: &'a str,
}

/// One candidate as `best.json` describes it.
#[derive(Serialize)]
pub struct CandidateSummary<'a> {
    pub candidate: usize,
    pub loss: f64,
    pub priority_loss: f64,
    pub claims_met: usize,
    pub claims: Vec<ClaimScore>,
    pub measures: &'a ClaimMeasures,
    pub params: BTreeMap<&'a str, SearchedParam<'a>>,
}

/// `best.json`.
#[derive(Serialize)]
pub struct BestFit<'a> {
    pub model: &'a str,
    pub description: &'a str,
    pub backend: &'a str,
    /// The calibration file the fit searched by (its ranges, plan and priorities).
    pub calibration_file: &'a str,
    /// Each claim's priority (1 first), by claim id.
    pub priorities: BTreeMap<&'static str, u32>,
    /// The fit: the best candidate by the priority loss.
    #[serde(flatten)]
    pub best: CandidateSummary<'a>,
    /// The candidate that meets the most claims regardless of priority.
    pub best_by_count: CandidateSummary<'a>,
    pub candidates: usize,
    pub invalid_candidates: usize,
    pub runs: usize,
    pub wall_s: f64,
    pub most_claims_met_by_one_candidate: usize,
    /// fre's build, the baseline the search started from, the hash of what was searched
    /// (the baseline, the ranges and the plan), and when.
    pub provenance: &'a Provenance<'a>,
}

fn claim_scores(m: &ClaimMeasures) -> Vec<ClaimScore> {
    LOSS_CLAIMS
        .iter()
        .zip(m.scores())
        .map(|(c, score)| ClaimScore {
            id: c.id.name(),
            section: c.section,
            statement: c.statement,
            score,
            met: score == 0.0,
        })
        .collect()
}

fn searched<'a>(fit: &'a Fit, i: usize) -> BTreeMap<&'a str, SearchedParam<'a>> {
    fit.space
        .ranges
        .iter()
        .zip(fit.values(i))
        .map(|((name, r), value): (&(String, Range), f64)| {
            (
                name.as_str(),
                SearchedParam {
                    value,
                    min: r.min,
                    max: r.max,
                    scale: r.scale,
                    why: &r.why,
                },
            )
        })
        .collect()
}

fn summary<'a>(fit: &'a Fit, i: usize, priorities: &[u32]) -> CandidateSummary<'a> {
    let m = fit.measures[i].as_ref().expect("a reported candidate ran");
    CandidateSummary {
        candidate: i,
        loss: m.loss(),
        priority_loss: m.priority_loss(priorities),
        claims_met: m.met_count(),
        claims: claim_scores(m),
        measures: m,
        params: searched(fit, i),
    }
}

pub fn best_fit<'a>(
    fit: &'a Fit,
    backend: &'a str,
    most_met: usize,
    cal: &'a Calibration,
    provenance: &'a Provenance<'a>,
) -> BestFit<'a> {
    let priorities = &cal.priorities;
    BestFit {
        model: fit.space.model,
        description: &fit.space.description,
        backend,
        calibration_file: &cal.origin,
        priorities: LOSS_CLAIMS
            .iter()
            .map(|c| c.id.name())
            .zip(priorities.iter().copied())
            .collect(),
        best: summary(fit, fit.best, priorities),
        best_by_count: summary(fit, fit.best_by_count, priorities),
        candidates: fit.evaluated.len(),
        invalid_candidates: fit.invalid(),
        runs: fit.runs,
        wall_s: fit.wall_s,
        most_claims_met_by_one_candidate: most_met,
        provenance,
    }
}

/// `claims.json`: the tallies and the score front.
#[derive(Serialize)]
pub struct ClaimsFile<'a> {
    pub tallies: &'a [ClaimTally],
    pub front: Option<&'a ScoreFront>,
}

/// `candidates.csv`: stage, the search's objective (the priority loss), searched values, then
/// every claim's score.
pub fn candidates_csv(fit: &Fit) -> String {
    let mut out = String::from("candidate,stage,priority_loss");
    for (name, _) in &fit.space.ranges {
        let _ = write!(out, ",{name}");
    }
    for c in LOSS_CLAIMS.iter() {
        let _ = write!(out, ",score_{}", c.id);
    }
    out.push('\n');
    for (i, e) in fit.evaluated.iter().enumerate() {
        let _ = write!(out, "{i},{},{}", e.stage, e.loss);
        for v in fit.values(i) {
            let _ = write!(out, ",{v}");
        }
        match &fit.measures[i] {
            Some(m) => m.scores().iter().for_each(|s| {
                let _ = write!(out, ",{s}");
            }),
            None => out.push_str(&",".repeat(LOSS_CLAIMS.len())),
        }
        out.push('\n');
    }
    out
}

/// `front.csv`.
pub fn front_csv(front: &ScoreFront) -> String {
    let mut out = format!(
        "candidate,score_{},score_{}\n",
        front.claims[0], front.claims[1]
    );
    for (a, b, i) in &front.points {
        let _ = writeln!(out, "{i},{a},{b}");
    }
    out
}

/// Writes `best.json`, `claims.json`, `candidates.csv` and, where two claims conflict,
/// `front.csv` and `front.png` into `out/<model>/`; returns that folder.
pub fn write_fit(
    fit: &Fit,
    out: &Path,
    backend: &str,
    cal: &Calibration,
    provenance: &Provenance,
) -> Result<PathBuf> {
    let tallies = tally(fit);
    let pair = conflicting_pair(&tallies);
    let front = pair.map(|(a, b)| score_front(fit, a, b));
    let staged = StagedDir::new(
        &out.join(fit.space.model),
        Owner::calibrate(fit.space.model),
    )?;
    if let (Some((a, b)), Some(f)) = (pair, &front) {
        let scores: Vec<(f64, f64)> = pair_scores(fit, a, b)
            .iter()
            .map(|&(x, y, _)| (x, y))
            .collect();
        draw_score_front(
            &staged.file("front.png"),
            &scores,
            f,
            &format!(
                "{} model: {} vs {} over {} candidates",
                fit.space.model,
                f.claims[0],
                f.claims[1],
                scores.len()
            ),
        )?;
    }
    let best = best_fit(fit, backend, most_met_together(fit), cal, provenance);
    staged.write("best.json", serde_json::to_string_pretty(&best)?.as_bytes())?;
    let claims = ClaimsFile {
        tallies: &tallies,
        front: front.as_ref(),
    };
    staged.write(
        "claims.json",
        serde_json::to_string_pretty(&claims)?.as_bytes(),
    )?;
    if let Some(f) = &front {
        staged.write("front.csv", front_csv(f).as_bytes())?;
    }
    staged.write("candidates.csv", candidates_csv(fit).as_bytes())?;
    Ok(staged.commit()?)
}

/// Writes the paper model's fit into the baseline itself, the amended model's into
/// `amended.json` beside it (which extends the baseline); the document comes from
/// [`fitted_scenario`].
pub fn write_scenario(cal: &Calibration, fit: &Fit) -> Result<PathBuf> {
    let path = scenario_path(cal, fit);
    let existing: Option<Map<String, Value>> = if fit.space.model == "paper" {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Some(serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?)
    } else {
        None
    };
    let doc = fitted_scenario(cal, fit, existing);
    let text = serde_json::to_string_pretty(&doc)? + "\n";
    // Written beside and renamed, so a failure leaves the old file; checked before it replaces it.
    let staging = path.with_extension("json.partial");
    std::fs::write(&staging, &text)
        .with_context(|| format!("cannot write {}", staging.display()))?;
    if let Err(e) = fre_explore::load_scenario(&staging, &[]) {
        let _ = std::fs::remove_file(&staging);
        bail!(
            "the fit does not make a valid scenario, {} left as it was: {e}",
            path.display()
        );
    }
    std::fs::rename(&staging, &path)
        .with_context(|| format!("cannot replace {}", path.display()))?;
    Ok(path)
}
