//! `fre reproduce`: every Section 10 claim (with 6.4 and 7.2) on the baseline, and on the
//! amended model's scenario where `fre calibrate` wrote one; printed, written to
//! results/reproduction/{REPORT.md, claims.json, provenance.json, traces*.png}, and the
//! README's reproduction section rewritten.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::args::ReproduceArgs;
use super::load_scenario;
use super::settings::Settings;
use crate::backend::Backend;
use crate::model::Scenario;
use crate::paper::calibrate::fitted::AMENDED_SCENARIO;
use crate::paper::reproduce::{evaluate_claims, jitter_10_1, underspeed_cause};
use crate::report::figures::trace_plot::draw_traces;
use crate::report::products::reproduction::{
    claims_table, report_markdown, underspeed_text, ModelReport,
};
use crate::report::text::readme::REPRODUCTION;
use crate::store::output_dir::{Owner, StagedDir};
use crate::store::provenance::Provenance;

fn read_json(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

pub fn reproduce(args: &ReproduceArgs, settings: &Settings) -> Result<()> {
    let baseline = load_scenario(args.scenario.as_deref(), &[])?;
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
    let name = backend.describe();
    let amended_path = Path::new(&baseline.origin).with_file_name(AMENDED_SCENARIO);
    let mut scenarios: Vec<(&'static str, &'static str, Scenario)> =
        vec![("paper", "The paper's model", baseline.clone())];
    if !args.paper_only && amended_path.exists() {
        scenarios.push((
            "amended",
            "The amended model",
            crate::explore::load_scenario(&amended_path, &[])?,
        ));
    }
    let link = match &args.update_readme {
        Some(readme) => Some(readme_link(readme, &args.out)?),
        None => None,
    };
    // The claims depend on every model's parameters (the amended scenario extends the baseline).
    let grid: Vec<_> = scenarios
        .iter()
        .map(|(m, _, sc)| (*m, &sc.params))
        .collect();
    let mut provenance = Provenance::of(&baseline, &grid);
    let staged = StagedDir::new(&args.out, Owner::reproduce())?;
    let mut models = Vec::new();
    for (model, title, sc) in scenarios {
        let claims = crate::report::text::claim_text::claims(&evaluate_claims(
            &sc.params,
            &sc.regimes,
            &backend,
        )?);
        println!("{title} ({}):", sc.origin);
        for c in &claims {
            println!(
                "  {:<15} {:<16} {} — {}",
                c.section,
                if c.reproduced {
                    "reproduced"
                } else {
                    "NOT reproduced"
                },
                c.statement,
                c.measured
            );
        }
        let n_ok = claims.iter().filter(|c| c.reproduced).count();
        println!("  {n_ok} of {} claims reproduced on {name}", claims.len());
        let traces = if model == "paper" {
            "traces.png".to_string()
        } else {
            format!("traces_{model}.png")
        };
        let trace = backend.trace(&sc.params, 1);
        draw_traces(
            &staged.file(&traces),
            &trace,
            sc.params.omega_target,
            &format!(
                "Section 10.1 baseline, {} ({})",
                title.to_lowercase(),
                sc.origin
            ),
        )?;
        let calibration = args.calibration.join(model);
        let best = read_json(&calibration.join("best.json"));
        // The calibrated values, jittered together by ±2 %, and k_drag alone by ±5 %.
        let calibrated: Vec<String> = best
            .as_ref()
            .and_then(|b| b["params"].as_object())
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default();
        let mut robustness = Vec::new();
        if !calibrated.is_empty() {
            for (what, names, rel, draws) in [
                ("every calibrated value", calibrated.clone(), 0.02, 64),
                ("k_drag alone", vec!["k_drag".to_string()], 0.05, 32),
            ] {
                let r = jitter_10_1(&sc.params, &sc.regimes, &names, rel, draws, &backend)?;
                robustness.push((what.to_string(), r));
            }
        }
        // The paper's model: why its underspeed region begins below 9.1's load.
        let underspeed = if model == "paper" {
            Some(underspeed_cause(
                &sc.params,
                &sc.regimes,
                500.0,
                UNDERSPEED_KI,
                UNDERSPEED_FILTER_S,
                &backend,
            )?)
        } else {
            None
        };
        models.push(ModelReport {
            model,
            title,
            scenario: sc.origin.clone(),
            claims,
            traces,
            best,
            tallies: read_json(&calibration.join("claims.json")),
            robustness,
            underspeed,
        });
    }
    let report = report_markdown(&models, &name);
    staged.write("REPORT.md", report.as_bytes())?;
    let claims: Vec<_> = models.iter().map(|m| (m.model, &m.claims)).collect();
    staged.write(
        "claims.json",
        serde_json::to_string_pretty(&claims)?.as_bytes(),
    )?;
    provenance.finish();
    staged.write(
        "provenance.json",
        serde_json::to_string_pretty(&provenance)?.as_bytes(),
    )?;
    let dir = staged.commit()?;
    println!("wrote {}/REPORT.md", dir.display());
    if let (Some(readme), Some(rel)) = (&args.update_readme, &link) {
        update_readme(readme, &models, rel)?;
    }
    Ok(())
}

/// Rewrites the README's reproduction section: the paper model's table, both fits side by
/// side, and the traces.
/// The folder `out` as the document at `readme` (the README, or a guide under `docs/`) links
/// to it: relative to the document's folder, so that the links hold wherever the repository is
/// cloned. Err when the document cannot be read, has no markers, or `out` lies outside both its
/// folder and the git work tree it is in. Checked before any work.
fn readme_link(readme: &Path, out: &Path) -> Result<PathBuf> {
    let text = std::fs::read_to_string(readme)
        .with_context(|| format!("--update-readme: cannot read {}", readme.display()))?;
    if REPRODUCTION.current(&text).is_none() {
        bail!(
            "--update-readme {}: the README has no reproduction section markers",
            readme.display()
        );
    }
    let base = std::path::absolute(readme)?
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    // The work tree the document is in (its folder where it is in none).
    let root = base
        .ancestors()
        .find(|d| d.join(".git").exists())
        .unwrap_or(&base)
        .to_path_buf();
    let images = std::path::absolute(out)?;
    if !images.starts_with(&root) {
        bail!(
            "--update-readme {}: --out {} lies outside the README's folder (and the repository \
             it is in), so the README's links would not resolve; write the results under {} or \
             leave the README alone",
            readme.display(),
            out.display(),
            root.display()
        );
    }
    Ok(relative_link(&base, &images))
}

/// The path from folder `from` to `to` (both absolute, within one tree): up to their common
/// folder, then down.
fn relative_link(from: &Path, to: &Path) -> PathBuf {
    let common = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut link = PathBuf::new();
    for _ in from.components().skip(common) {
        link.push("..");
    }
    for c in to.components().skip(common) {
        link.push(c);
    }
    link
}

/// The filter time constant of the underspeed evidence's filtered variants: near the
/// derivative time Kd/Kp = 0.25 s of the paper's gains, and the amended model's calibrated
/// value.
const UNDERSPEED_FILTER_S: f64 = 0.2;
/// The integral gain of its variants with integral action, N m/rad: integral time kw/ki =
/// 0.5 s, quick against the rotor's spin-up.
const UNDERSPEED_KI: f64 = 1.0;

fn update_readme(readme: &Path, models: &[ModelReport], rel: &Path) -> Result<()> {
    let text = std::fs::read_to_string(readme)
        .with_context(|| format!("--update-readme: cannot read {}", readme.display()))?;
    let mut section = String::new();
    for m in models {
        section.push_str(&format!("**{}** (`{}`):\n\n", m.title, m.scenario));
        section.push_str(&claims_table(&m.claims));
        section.push('\n');
    }
    if let Some(u) = models.first().and_then(|m| m.underspeed.as_ref()) {
        section.push_str(&underspeed_text(u));
        section.push_str("\n\n");
    }
    for m in models {
        section.push_str(&format!(
            "![Section 10.1 traces, {}]({}/{})\n\n",
            m.title.to_lowercase(),
            rel.display(),
            m.traces
        ));
    }
    let Some(updated) = REPRODUCTION.replace(&text, &section) else {
        bail!(
            "--update-readme {}: the README has no reproduction section markers",
            readme.display()
        );
    };
    std::fs::write(readme, updated)
        .with_context(|| format!("cannot write {}", readme.display()))?;
    println!("updated the reproduction section of {}", readme.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::relative_link;
    use std::path::Path;

    #[test]
    fn a_link_goes_up_to_the_common_folder_then_down() {
        let up = relative_link(Path::new("/r/docs"), Path::new("/r/results/reproduction"));
        assert_eq!(up, Path::new("../results/reproduction"));
        let down = relative_link(Path::new("/r"), Path::new("/r/results/reproduction"));
        assert_eq!(down, Path::new("results/reproduction"));
        assert_eq!(
            relative_link(Path::new("/r/a/b"), Path::new("/r/c")),
            Path::new("../../c")
        );
    }
}
