//! `fre readme`: rewrites the README's sections that quote the committed results
//! (`report::readme_results`), or with `--check` says whether they are up to date.

use anyhow::{bail, Context, Result};

use super::args::ReadmeArgs;
use crate::report::readme_results::render;

pub fn readme(args: &ReadmeArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.readme)
        .with_context(|| format!("cannot read {}", args.readme.display()))?;
    let updated =
        render(&text, &args.results).with_context(|| format!("{}", args.readme.display()))?;
    if args.check {
        if updated != text {
            bail!(
                "{}: the sections that quote {} are out of date: run `fre readme`",
                args.readme.display(),
                args.results.display()
            );
        }
        println!(
            "{} quotes {} as it is",
            args.readme.display(),
            args.results.display()
        );
        return Ok(());
    }
    std::fs::write(&args.readme, &updated)
        .with_context(|| format!("cannot write {}", args.readme.display()))?;
    println!(
        "updated the sections of {} that quote {}",
        args.readme.display(),
        args.results.display()
    );
    Ok(())
}
