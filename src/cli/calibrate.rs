//! `fre calibrate [FILE]`: searches the open parameters of the paper's model (and of the
//! amended model) against the paper's claims; writes `results/calibration/<model>/`, and with
//! `--write-baseline` the best fits back into `scenarios/`.

use anyhow::{bail, Result};

use super::args::CalibrateArgs;
use super::settings::Settings;
use crate::backend::Backend;
use crate::paper::calibrate::config::{Calibration, ModelSpace};
use crate::paper::calibrate::loss::LOSS_CLAIMS;
use crate::paper::calibrate::{calibrate as run_calibration, Fit};
use crate::report::products::calibration_files::{write_fit, write_scenario};
use crate::report::products::reproduction::significant4;
use crate::report::text::progress::progress_bar;
use crate::store::output_dir::check_writable;
use crate::store::provenance::Provenance;

pub fn calibrate(args: &CalibrateArgs, settings: &Settings) -> Result<()> {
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
    let backend = Backend::select(e.backend, e.precision, &settings.gpu_options(e.adapter()))?;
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
        check_writable(
            &args.out.join(space.model),
            &crate::store::output_dir::Owner::calibrate(space.model),
        )?;
    }
    let mut fits = Vec::new();
    for space in spaces {
        println!(
            "calibrating the {} model: {} parameters, {} candidates × {} runs on {name}",
            space.model,
            space.ranges.len(),
            cal.search.total(),
            crate::paper::experiments::Plan::calibration().run_count()
        );
        // What the fit depends on: the baseline it starts from, the ranges and the plan.
        let mut provenance = Provenance::of(
            &cal.baseline,
            &(&cal.baseline.params, &space.ranges, &cal.search),
        );
        let bar = progress_bar(cal.search.total(), "candidates", !args.quiet);
        let fit = run_calibration(&cal, space, &backend, |done, _| {
            bar.set_position(done as u64)
        })?;
        bar.finish_and_clear();
        print_fit(&fit);
        provenance.finish();
        let dir = write_fit(&fit, &args.out, &name, &cal, &provenance)?;
        println!("  wrote {}/", dir.display());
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
