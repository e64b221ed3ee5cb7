//! Which shard of a run this process is (`--shard I/N`, or a batch system's array variables),
//! for `fre sweep` and `fre eval` alike.

use anyhow::{bail, Result};

use super::args::SplitArgs;
use crate::explore::shard::Shard;

impl SplitArgs {
    /// The shard to run, `None` for the whole run; Err for flags that contradict each other.
    pub fn shard(&self) -> Result<Option<Shard>> {
        if self.shard_count.is_some() && self.shard.is_some() {
            bail!("--shard-count: give the count in --shard I/N, or --shard-count with the batch system's index, not both");
        }
        let shard = match &self.shard {
            Some(text) => Some(Shard::parse(text).map_err(|m| anyhow::anyhow!("--shard {m}"))?),
            None => Shard::from_env(super::settings::var, self.shard_count)
                .map_err(|m| anyhow::anyhow!("{m}"))?,
        };
        if shard.is_some() && self.resume {
            // As `--shard` with `--resume` is refused: a shard writes its part whole at the end.
            bail!(
                "--resume: this is a shard (from the batch system's array variables), and a shard \
                 is rerun whole, not resumed: drop --resume"
            );
        }
        Ok(shard)
    }
}
