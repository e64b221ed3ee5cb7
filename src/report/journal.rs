//! A sweep's journal of completed chunks, so that `fre sweep … --resume` after an interrupt
//! (SIGINT, SIGTERM at a batch system's time limit, or `kill -9`) recomputes only the chunks
//! that did not finish.
//!
//! The journal is the visible folder `<out>.journal/` beside the output folder: `journal.json`
//! (the sweep's grid hash and chunk size) and one `chunk-KKKKKKK.jsonl` per completed chunk
//! (its records, one JSON object per line: exact). Each chunk file is written under a
//! temporary name and renamed, so a chunk file that exists is complete, whatever killed the
//! process. A sweep that finishes removes its journal; one that is interrupted keeps it and
//! says how to resume.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::model::SummaryRecord;

/// What identifies the sweep a journal belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalHeader {
    pub grid_hash: String,
    /// Instances per chunk: chunk k holds grid indices [k·chunk, (k+1)·chunk).
    pub chunk: usize,
    pub total: usize,
}

/// An open journal.
pub struct Journal {
    dir: PathBuf,
    header: JournalHeader,
}

const HEADER: &str = "journal.json";

fn chunk_name(k: usize) -> String {
    format!("chunk-{k:07}.jsonl")
}

/// Whether `name` is a file a journal writes.
fn is_journal_file(name: &str) -> bool {
    name == HEADER
        || (name.starts_with("chunk-") && (name.ends_with(".jsonl") || name.ends_with(".tmp")))
}

/// The journal folder of output folder `out`.
pub fn journal_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!("{name}.journal"))
}

impl Journal {
    /// Opens the journal of the sweep `header` writing into `out`. With `resume`, the journal
    /// must exist and belong to the same sweep; without, any earlier journal of `out` is
    /// cleared (its files are fre's) and a new one started. A folder there holding files a
    /// journal does not write is refused.
    pub fn open(out: &Path, header: JournalHeader, resume: bool) -> Result<Self> {
        let dir = journal_dir(out);
        if dir.exists() {
            for e in
                std::fs::read_dir(&dir).with_context(|| format!("cannot read {}", dir.display()))?
            {
                let name = e?.file_name().to_string_lossy().into_owned();
                if !is_journal_file(&name) {
                    bail!(
                        "{} holds `{name}`, which fre's journal does not write, and fre never \
                         deletes such files: move it, or give --out another folder",
                        dir.display()
                    );
                }
            }
        }
        if resume {
            let path = dir.join(HEADER);
            let text = std::fs::read_to_string(&path).with_context(|| {
                format!(
                    "--resume: no journal at {} (a sweep keeps one only when it was interrupted)",
                    dir.display()
                )
            })?;
            let old: JournalHeader = serde_json::from_str(&text)
                .with_context(|| format!("--resume: {} is not a journal of fre", path.display()))?;
            if old != header {
                bail!(
                    "--resume: {} is the journal of another sweep (grid hash {}, {} points, chunks \
                     of {}; this one: {}, {}, {}): run without --resume to start over",
                    dir.display(),
                    old.grid_hash,
                    old.total,
                    old.chunk,
                    header.grid_hash,
                    header.total,
                    header.chunk
                );
            }
            // A temporary file is a chunk a killed process did not finish.
            for e in std::fs::read_dir(&dir)? {
                let p = e?.path();
                if p.extension().is_some_and(|x| x == "tmp") {
                    let _ = std::fs::remove_file(p);
                }
            }
        } else {
            if dir.exists() {
                remove_journal_files(&dir)?;
            }
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            std::fs::write(
                dir.join(HEADER),
                serde_json::to_string_pretty(&header)? + "\n",
            )
            .with_context(|| format!("cannot write {}", dir.display()))?;
        }
        Ok(Journal { dir, header })
    }

    /// The file of the chunk that starts at grid index `start`.
    fn chunk_path(&self, start: usize) -> PathBuf {
        self.dir.join(chunk_name(start / self.header.chunk))
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Completed chunks in the journal.
    pub fn completed(&self) -> usize {
        (0..self.header.total.div_ceil(self.header.chunk.max(1)))
            .filter(|&k| self.dir.join(chunk_name(k)).is_file())
            .count()
    }

    /// The records of the chunk starting at grid index `start`, if it is journaled.
    pub fn get(&self, start: usize, len: usize) -> Result<Option<Vec<SummaryRecord>>> {
        let path = self.chunk_path(start);
        if !path.is_file() {
            return Ok(None);
        }
        let mut records = Vec::with_capacity(len);
        let reader = BufReader::new(
            File::open(&path).with_context(|| format!("cannot read {}", path.display()))?,
        );
        for line in reader.lines() {
            let line = line.with_context(|| format!("cannot read {}", path.display()))?;
            records.push(
                serde_json::from_str(&line)
                    .with_context(|| format!("{}: not a journaled record", path.display()))?,
            );
        }
        if records.len() != len {
            bail!(
                "{}: {} records where the chunk has {len}; run without --resume to start over",
                path.display(),
                records.len()
            );
        }
        Ok(Some(records))
    }

    /// Journals the chunk starting at `start` (unless it is already).
    pub fn put(&self, start: usize, records: &[SummaryRecord]) -> Result<()> {
        let path = self.chunk_path(start);
        if path.is_file() {
            return Ok(());
        }
        let tmp = path.with_extension("tmp");
        let mut out = std::io::BufWriter::new(
            File::create(&tmp).with_context(|| format!("cannot write {}", tmp.display()))?,
        );
        for r in records {
            serde_json::to_writer(&mut out, r)?;
            out.write_all(b"\n")?;
        }
        out.flush()
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        drop(out);
        std::fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }

    /// Removes the journal: the sweep finished.
    pub fn remove(self) -> Result<()> {
        remove_journal_files(&self.dir)?;
        std::fs::remove_dir(&self.dir)
            .with_context(|| format!("cannot remove {}", self.dir.display()))
    }
}

/// Removes the files a journal writes from `dir` (and no other).
fn remove_journal_files(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e?;
        if is_journal_file(&e.file_name().to_string_lossy()) {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove {}", e.path().display()))?;
        }
    }
    Ok(())
}
