//! How a long run is split or resumed, for `fre sweep` and `fre eval` alike: which shard of it
//! this process is (`--shard I/N`, or a batch system's array variables), and the journal a
//! whole run keeps of its completed chunks (`--resume`).

use std::path::Path;

use anyhow::{bail, Result};

use super::args::SplitArgs;
use crate::explore::identity::StudyIdentity;
use crate::explore::shard::Shard;
use crate::store::journal::{Journal, JournalHeader};
use crate::store::output_dir::set_interrupt_note;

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

    /// The journal of the whole run `study` of `total` instances in chunks of `chunk` into
    /// `out`: continued with `--resume` (and said so), else new; an interruption from now on
    /// says how to continue.
    pub fn journal(
        &self,
        out: &Path,
        study: StudyIdentity,
        chunk: usize,
        total: usize,
    ) -> Result<Journal> {
        let journal = Journal::open(
            out,
            JournalHeader {
                study,
                chunk,
                total,
            },
            self.resume,
        )?;
        if self.resume {
            eprintln!(
                "fre: resuming from {}: {} chunks of {chunk} journaled",
                journal.dir().display(),
                journal.completed()
            );
        }
        set_interrupt_note(format!(
            "the completed chunks are journaled in {}; continue with the same command and --resume",
            journal.dir().display()
        ));
        Ok(journal)
    }
}

/// ", shard 2 of 4" for a shard's run, "" for a whole one: the end of the line a run starts with.
pub fn shard_note(shard: Option<Shard>) -> String {
    shard.map_or(String::new(), |s| {
        format!(", shard {} of {}", s.index, s.count)
    })
}
