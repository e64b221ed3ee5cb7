//! `fre readme`: rewrites the sections of the README and its guides (`docs/*.md`) that quote
//! the committed results (`report::readme_results`), or with `--check` says whether they are up
//! to date.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use super::args::ReadmeArgs;
use crate::report::readme_results::render;

/// The documents `fre readme` rewrites when none are named: README.md and every docs/*.md.
pub fn default_docs() -> Result<Vec<PathBuf>> {
    let mut docs = vec![PathBuf::from("README.md")];
    if let Ok(entries) = std::fs::read_dir("docs") {
        let mut guides: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "md"))
            .collect();
        guides.sort();
        docs.extend(guides);
    }
    Ok(docs)
}

pub fn readme(args: &ReadmeArgs) -> Result<()> {
    let paths = if args.docs.is_empty() {
        default_docs()?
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
    for (p, text) in paths.iter().zip(&updated) {
        if stale.contains(&p) {
            std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    println!(
        "updated the sections of {} that quote {}",
        shown(),
        args.results.display()
    );
    Ok(())
}
