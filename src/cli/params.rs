//! `fre params`: the parameter table, as text, Markdown or JSON, and the README's reference.

use anyhow::{bail, Context, Result};

use super::args::ParamsArgs;
use crate::report::products::params_table::{params_json, params_markdown, params_text};
use crate::report::text::readme::PARAMETERS;

pub fn params(args: &ParamsArgs) -> Result<()> {
    if let Some(readme) = &args.update_readme {
        let text = std::fs::read_to_string(readme)
            .with_context(|| format!("--update-readme: cannot read {}", readme.display()))?;
        let Some(updated) = PARAMETERS.replace(&text, &params_markdown()) else {
            bail!(
                "--update-readme {}: the README has no parameter reference markers ({} … {})",
                readme.display(),
                PARAMETERS.begin,
                PARAMETERS.end
            );
        };
        std::fs::write(readme, updated)
            .with_context(|| format!("cannot write {}", readme.display()))?;
        println!("updated the parameter reference of {}", readme.display());
        return Ok(());
    }
    if args.json {
        println!("{}", params_json());
    } else if args.markdown {
        print!("{}", params_markdown());
    } else {
        print!("{}", params_text());
    }
    Ok(())
}
