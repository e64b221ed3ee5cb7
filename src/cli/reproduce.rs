//! `fre reproduce`: every Section 10 claim on the baseline, printed and written to
//! results/reproduction/{REPORT.md, claims.json}.

use anyhow::Result;

use super::args::ReproduceArgs;
use super::load_scenario;
use crate::backend::Backend;
use crate::explore::reproduce::{evaluate_claims, report_markdown};
use crate::report::output_dir::StagedDir;

pub fn reproduce(args: &ReproduceArgs) -> Result<()> {
    let scenario = load_scenario(args.scenario.as_deref(), &[])?;
    let e = &args.engine;
    let backend = Backend::select(e.backend, e.precision, e.adapter.as_deref())?;
    let name = backend.describe();
    let claims = evaluate_claims(&scenario.params, &scenario.regimes, &backend)?;
    for c in &claims {
        println!(
            "{:<15} {:<16} {} — {}",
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
    println!("{n_ok} of {} claims reproduced on {name}", claims.len());
    let staged = StagedDir::new(&args.out)?;
    staged.write("REPORT.md", report_markdown(&claims, &name).as_bytes())?;
    staged.write(
        "claims.json",
        serde_json::to_string_pretty(&claims)?.as_bytes(),
    )?;
    let dir = staged.commit()?;
    println!("wrote {}/REPORT.md", dir.display());
    Ok(())
}
