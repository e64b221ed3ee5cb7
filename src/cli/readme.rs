//! `fre readme`: rewrites the sections of the README and its guides (`docs/*.md`) that quote
//! the committed results (`report::text::readme_results`), or with `--check` says whether they are up
//! to date.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::args::ReadmeArgs;
use crate::report::text::readme::documents;
use crate::report::text::readme_results::render;

pub fn readme(args: &ReadmeArgs) -> Result<()> {
    // Unnamed, the documents of the repository fre runs in.
    let paths = if args.docs.is_empty() {
        documents(Path::new(""))
    } else {
        args.docs.clone()
    };
    let texts = paths
        .iter()
        .map(|p| std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display())))
        .collect::<Result<Vec<_>>>()?;
    let shown = || {
        paths
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let updated = render(&texts, &args.results).with_context(shown)?;
    let stale: Vec<&PathBuf> = paths
        .iter()
        .zip(texts.iter().zip(&updated))
        .filter(|(_, (a, b))| a != b)
        .map(|(p, _)| p)
        .collect();
    if args.check {
        if !stale.is_empty() {
            bail!(
                "{}: the sections that quote {} are out of date: run `fre readme`",
                stale
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                args.results.display()
            );
        }
        println!("{} quote {} as it is", shown(), args.results.display());
        return Ok(());
    }
    for (p, (old, new)) in paths.iter().zip(texts.iter().zip(&updated)) {
        if old != new {
            std::fs::write(p, new).with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    println!(
        "updated the sections of {} that quote {}",
        shown(),
        args.results.display()
    );
    Ok(())
}
