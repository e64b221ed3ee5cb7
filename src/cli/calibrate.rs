//! `fre calibrate [FILE]`: searches the open parameters of the paper's model (and of the
//! amended model) against the paper's claims; writes `results/calibration/<model>/`, and with
//! `--write-baseline` the best fits back into `scenarios/`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::{Map, Value};

use super::args::CalibrateArgs;
use crate::backend::Backend;
use crate::explore::calibrate::config::{Calibration, ModelSpace};
use crate::explore::calibrate::evidence::{
    conflicting_pair, most_met_together, pair_scores, score_front, tally,
};
use crate::explore::calibrate::fitted::{fitted_scenario, scenario_path};
use crate::explore::calibrate::loss::LOSS_CLAIMS;
use crate::explore::calibrate::{calibrate as run_calibration, Fit};
use crate::model::Scenario;
use crate::report::calibration_files::{best_fit, candidates_csv, front_csv, ClaimsFile};
use crate::report::calibration_plot::draw_score_front;
use crate::report::output_dir::{check_writable, StagedDir};
use crate::report::progress::progress_bar;
use crate::report::reproduction::significant4;

pub fn calibrate(args: &CalibrateArgs) -> Result<()> {
    let mut cal = Calibration::load(&args.file)?;
    if let Some(n) = args.candidates {
        cal.search.candidates = n;
        cal.search
            .check()
            .map_err(|m| anyhow::anyhow!("--candidates: {m}"))?;
    }
    let e = &args.engine;
    // As every command: f64 on the CPU unless asked (the precision `fre reproduce` judges in,
    // so a knee or a threshold does not move between the fit and its verdict), f32 on the GPU.
    let backend = Backend::select(e.backend, e.precision, e.adapter.as_deref())?;
    let name = backend.describe();
    let spaces: Vec<&ModelSpace> = cal
        .models
        .iter()
        .filter(|m| args.model.as_deref().is_none_or(|w| w == m.model))
        .collect();
    if spaces.is_empty() {
        bail!(
            "--model {}: the calibration file has {}",
            args.model.as_deref().unwrap_or(""),
            cal.models
                .iter()
                .map(|m| m.model)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !cal.held.is_empty() {
        println!(
            "held at the baseline's values (open, but no range): {}",
            cal.held.join(", ")
        );
    }
    // Refused before hours of work, not after: an output folder fre may not write.
    for space in &spaces {
        check_writable(&args.out.join(space.model))?;
    }
    let mut fits = Vec::new();
    for space in spaces {
        println!(
            "calibrating the {} model: {} parameters, {} candidates × {} runs on {name}",
            space.model,
            space.ranges.len(),
            cal.search.total(),
            crate::explore::calibrate::experiments::RUNS_PER_CANDIDATE
        );
        let bar = progress_bar(cal.search.total(), "candidates", !args.quiet);
        let fit = run_calibration(&cal, space, &backend, |done, _| {
            bar.set_position(done as u64)
        })?;
        bar.finish_and_clear();
        print_fit(&fit);
        write_fit(&fit, &args.out, &name, &cal.priorities)?;
        fits.push(fit);
    }
    if args.write_baseline {
        for fit in &fits {
            let path = write_scenario(&cal, fit)?;
            println!(
                "wrote the {} model's fit to {}",
                fit.space.model,
                path.display()
            );
        }
    }
    Ok(())
}

fn print_fit(fit: &Fit) {
    let m = fit.best_measures();
    let scores = m.scores();
    println!(
        "  best of {} candidates ({} invalid, {} runs, {:.0} s): loss {:.3}, {} of {} claims met",
        fit.evaluated.len(),
        fit.invalid(),
        fit.runs,
        fit.wall_s,
        m.loss(),
        scores.iter().filter(|&&s| s == 0.0).count(),
        scores.len()
    );
    for ((name, r), v) in fit.space.ranges.iter().zip(fit.values(fit.best)) {
        let shown = format!("{}", significant4(v));
        println!(
            "    {name:<14} {shown:<12} (searched {} – {})",
            r.min, r.max
        );
    }
    for (c, s) in LOSS_CLAIMS.iter().zip(scores) {
        let (id, section) = (c.id, c.section);
        println!(
            "    {section:<5} {id:<14} {}",
            if s == 0.0 {
                "met".into()
            } else {
                format!("score {s:.2}")
            }
        );
    }
}

fn write_fit(fit: &Fit, out: &Path, backend: &str, priorities: &[u32]) -> Result<()> {
    let tallies = tally(fit);
    let pair = conflicting_pair(&tallies);
    let front = pair.map(|(a, b)| score_front(fit, a, b));
    let staged = StagedDir::new(&out.join(fit.space.model))?;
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
    let best = best_fit(fit, backend, most_met_together(fit), priorities);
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
    let dir = staged.commit()?;
    println!("  wrote {}/", dir.display());
    Ok(())
}

/// Writes the paper model's fit into the baseline itself, the amended model's into
/// `amended.json` beside it (which extends the baseline); the document comes from
/// [`fitted_scenario`].
fn write_scenario(cal: &Calibration, fit: &Fit) -> Result<PathBuf> {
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
    if let Err(e) = Scenario::load(&staging, &[]) {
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
