//! A sweep's journal of completed chunks, so that `fre sweep … --resume` after an interrupt
//! (SIGINT, SIGTERM at a batch system's time limit, or `kill -9`) recomputes only the chunks
//! that did not finish.
//!
//! The journal is the visible folder `<out>.journal/` beside the output folder: `journal.json`
//! (the study's identity, the chunk size and the process writing it) and one
//! `chunk-KKKKKKK.jsonl` per completed chunk: its records, one JSON object per line (`record_lines`: by column, exact),
//! then a last line that names the study's hash, the chunk's index and first grid index, its
//! row count and the FNV-1a checksum of the record lines. Each chunk file is written under a
//! temporary name and renamed, so a chunk file that exists is complete, whatever killed the
//! process; a resume takes a chunk only when its last line matches (an edited value, a chunk
//! copied over another, or another study's chunk is computed again, and fre says so). A sweep
//! that finishes removes its journal; one that is interrupted keeps it and says how to resume.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::debris;
use crate::record_lines;
use fre_explore::fingerprint::{fnv1a_update, FNV_OFFSET};
use fre_explore::horizon::Horizon;
use fre_explore::identity::StudyIdentity;
use fre_explore::run::ChunkRecords;
use fre_model::SummaryRecord;

/// What identifies the sweep a journal belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalHeader {
    /// Everything that changes a record or a product (`explore::identity`).
    pub study: StudyIdentity,
    /// Instances per chunk: chunk k holds grid indices [k·chunk, (k+1)·chunk).
    pub chunk: usize,
    pub total: usize,
}

/// `journal.json`: the header, and the process that writes the journal.
#[derive(Serialize, Deserialize)]
struct HeaderFile {
    #[serde(flatten)]
    header: JournalHeader,
    /// `HOST-PID` of the writing process (`store::debris`).
    owner: String,
}

/// The last line of a chunk file.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct ChunkSeal {
    study_hash: String,
    index: usize,
    start: usize,
    rows: usize,
    /// FNV-1a 64 of the record lines' bytes, hex.
    checksum: String,
}

impl ChunkSeal {
    /// The seal of the chunk `index` of `study_hash`, from grid index `start`, of `rows`
    /// records whose lines are `body`: the one form a seal is written in and checked against.
    fn of(study_hash: &str, (index, start, rows): (usize, usize, usize), body: &[u8]) -> Self {
        ChunkSeal {
            study_hash: study_hash.to_string(),
            index,
            start,
            rows,
            checksum: body_checksum(body),
        }
    }
}

/// FNV-1a 64 of a chunk's record lines, as 16 hex digits (leading zeros kept).
fn body_checksum(body: &[u8]) -> String {
    format!("{:016x}", fnv1a_update(FNV_OFFSET, body))
}

#[derive(Serialize, Deserialize)]
struct SealLine {
    fre_journal_chunk: ChunkSeal,
}

/// An open journal.
pub struct Journal {
    dir: PathBuf,
    header: JournalHeader,
    study_hash: String,
    /// Chunks taken from the journal after their seal was checked: not written again.
    taken: RefCell<BTreeSet<usize>>,
}

const HEADER: &str = "journal.json";

fn chunk_name(k: usize) -> String {
    format!("chunk-{k:07}.jsonl")
}

/// Whether `name` is a file a journal writes.
fn is_journal_file(name: &str) -> bool {
    name == HEADER
        || name == "journal.tmp"
        || (name.starts_with("chunk-") && (name.ends_with(".jsonl") || name.ends_with(".tmp")))
}

/// Whether `path` is a journal folder of fre's: a folder (not a symlink) named `*.journal`
/// holding only the files a journal writes.
pub fn is_journal_folder(path: &Path) -> bool {
    let named = path
        .file_name()
        .is_some_and(|n| n.to_string_lossy().ends_with(".journal"));
    let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir());
    named
        && is_dir
        && std::fs::read_dir(path).is_ok_and(|d| {
            d.flatten()
                .all(|e| is_journal_file(&e.file_name().to_string_lossy()))
        })
}

/// The journal folder of output folder `out`.
pub fn journal_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(debris::journal_name(&name))
}

/// Whether (and why) the journal folder `dir` may not be used: a symlink, a file, a folder
/// holding a file a journal does not write, or a journal another live fre process writes.
fn check_folder(dir: &Path) -> Result<Option<HeaderFile>> {
    let meta = match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", dir.display())),
        Ok(m) => m,
    };
    if !meta.is_dir() {
        bail!(
            "{} is a {}, not the journal folder fre writes there; fre never deletes or follows \
             it: move it, or give --out another folder",
            dir.display(),
            if meta.file_type().is_symlink() {
                "symlink"
            } else {
                "file"
            }
        );
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let plain = std::fs::symlink_metadata(e.path()).is_ok_and(|m| m.is_file());
        if !is_journal_file(&name) || !plain {
            bail!(
                "{} holds `{name}`, which fre's journal does not write, and fre never \
                 deletes such files: move it, or give --out another folder",
                dir.display()
            );
        }
    }
    let path = dir.join(HEADER);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let Ok(file) = serde_json::from_str::<HeaderFile>(&text) else {
        return Ok(None);
    };
    if debris::runs_here(&file.owner) {
        bail!(
            "{} is being written by another fre process ({}) on this machine: wait for it, or \
             give --out another folder",
            dir.display(),
            file.owner
        );
    }
    Ok(Some(file))
}

impl Journal {
    /// Opens the journal of the sweep `header` writing into `out`. With `resume`, the journal
    /// must exist and belong to the same study (a difference is refused, naming the field);
    /// without, any earlier journal of `out` is cleared (its files are fre's) and a new one
    /// started. Every check happens here, before any instance runs.
    pub fn open(out: &Path, header: JournalHeader, resume: bool) -> Result<Self> {
        let dir = journal_dir(out);
        let old = check_folder(&dir)?;
        let study_hash = header.study.hash();
        if resume {
            let Some(old) = old else {
                bail!(
                    "--resume: no journal at {} (a sweep keeps one only when it was interrupted)",
                    dir.display()
                );
            };
            let old = old.header;
            let mut why = old.study.differences(&header.study);
            for (field, a, b) in [
                ("chunk size", old.chunk, header.chunk),
                ("instances", old.total, header.total),
            ] {
                if a != b {
                    why.push(format!("{field}: {a} vs {b}"));
                }
            }
            if !why.is_empty() {
                bail!(
                    "--resume: {} is the journal of another sweep; it differs from this one in \
                     {} (journaled vs now): run without --resume to start over",
                    dir.display(),
                    why.join("; ")
                );
            }
            // A temporary file is a chunk a killed process did not finish.
            for e in std::fs::read_dir(&dir)?.flatten() {
                if e.path().extension().is_some_and(|x| x == "tmp") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        } else if std::fs::symlink_metadata(&dir).is_ok() {
            remove_journal_files(&dir)?;
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let file = HeaderFile {
            header: header.clone(),
            owner: debris::owner_tag(),
        };
        let path = dir.join(HEADER);
        write_atomically(&path, |w| {
            serde_json::to_writer_pretty(&mut *w, &file)?;
            Ok(w.write_all(b"\n")?)
        })?;
        Ok(Journal {
            dir,
            header,
            study_hash,
            taken: RefCell::new(BTreeSet::new()),
        })
    }

    fn index_of(&self, start: usize) -> usize {
        start / self.header.chunk.max(1)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Chunk files in the journal (each is checked when it is read).
    pub fn completed(&self) -> usize {
        (0..self.header.total.div_ceil(self.header.chunk.max(1)))
            .filter(|&k| self.dir.join(chunk_name(k)).is_file())
            .count()
    }

    /// The records of the chunk starting at grid index `start`, if it is journaled and its
    /// seal holds; a chunk that fails its check is computed again (`None`), saying why.
    pub fn get(&self, start: usize, len: usize) -> Result<Option<ChunkRecords>> {
        let index = self.index_of(start);
        let path = self.dir.join(chunk_name(index));
        if !path.is_file() {
            return Ok(None);
        }
        match self.read_chunk(&path, index, start, len) {
            Ok(records) => {
                self.taken.borrow_mut().insert(index);
                Ok(Some(records))
            }
            Err(why) => {
                eprintln!(
                    "fre: journal chunk {index} ({}) {why}: computing it again",
                    path.display()
                );
                Ok(None)
            }
        }
    }

    /// The records of a chunk file whose seal matches this study, `index`, `start` and `len`.
    fn read_chunk(
        &self,
        path: &Path,
        index: usize,
        start: usize,
        len: usize,
    ) -> std::result::Result<ChunkRecords, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot be read ({e})"))?;
        let body_end = bytes[..bytes.len().saturating_sub(1)]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let (body, last) = bytes.split_at(body_end);
        let seal: SealLine =
            serde_json::from_slice(last).map_err(|_| "has no seal (its last line)".to_string())?;
        let want = ChunkSeal::of(&self.study_hash, (index, start, len), body);
        let got = seal.fre_journal_chunk;
        if got.study_hash != want.study_hash {
            return Err(format!(
                "belongs to another study (hash {}, this one {})",
                got.study_hash, want.study_hash
            ));
        }
        if (got.index, got.start, got.rows) != (want.index, want.start, want.rows) {
            return Err(format!(
                "is sealed as chunk {} (grid indices from {}, {} rows), not chunk {index} (from \
                 {start}, {len} rows)",
                got.index, got.start, got.rows
            ));
        }
        if got.checksum != want.checksum {
            return Err(format!(
                "fails its checksum (sealed {}, reads {}): it was changed after it was written",
                got.checksum, want.checksum
            ));
        }
        let with_horizon = self.header.study.has_horizons();
        let lines: Vec<_> = body
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .map(|l| record_lines::parse(l, with_horizon))
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| format!("holds a line that is not a record ({e})"))?;
        if lines.len() != len {
            return Err(format!("holds {} records, not {len}", lines.len()));
        }
        let (records, horizons) = record_lines::split(lines);
        Ok(ChunkRecords { records, horizons })
    }

    /// Journals the chunk starting at `start` (with its records' horizons where the sweep has
    /// them), unless it was taken from the journal.
    pub fn put(
        &self,
        start: usize,
        records: &[SummaryRecord],
        horizons: Option<&[Horizon]>,
    ) -> Result<()> {
        let index = self.index_of(start);
        if self.taken.borrow().contains(&index) {
            return Ok(());
        }
        let mut body = Vec::new();
        for (k, r) in records.iter().enumerate() {
            body.extend(record_lines::line(r, horizons.map(|h| h[k]))?);
        }
        let seal = SealLine {
            fre_journal_chunk: ChunkSeal::of(
                &self.study_hash,
                (index, start, records.len()),
                &body,
            ),
        };
        write_atomically(&self.dir.join(chunk_name(index)), |w| {
            w.write_all(&body)?;
            serde_json::to_writer(&mut *w, &seal)?;
            Ok(w.write_all(b"\n")?)
        })
    }

    /// Removes the journal: the sweep finished.
    pub fn remove(self) -> Result<()> {
        remove_journal_files(&self.dir)?;
        std::fs::remove_dir(&self.dir)
            .with_context(|| format!("cannot remove {}", self.dir.display()))
    }
}

/// Writes `path` through a temporary file beside it (`.tmp`), renamed in when complete: a
/// failure (a full disk) names the path and leaves no temporary file.
fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let result = (|| {
        let mut w = BufWriter::new(std::fs::File::create(&tmp)?);
        fill(&mut w)?;
        w.into_inner().map_err(|e| e.into_error())?.sync_data()?;
        std::fs::rename(&tmp, path)?;
        Ok::<(), anyhow::Error>(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Removes the files a journal writes from `dir` (and no other).
fn remove_journal_files(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e?;
        let plain = std::fs::symlink_metadata(e.path()).is_ok_and(|m| m.is_file());
        if plain && is_journal_file(&e.file_name().to_string_lossy()) {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove {}", e.path().display()))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seal written for `body` and read back from its line is the seal the check builds for
    /// the same body, whatever its checksum: among them checksums with leading zero digits,
    /// which a second, unpadded form of it would write or read differently.
    #[test]
    fn a_seal_reads_back_as_the_check_builds_it_for_any_checksum() {
        let mut leading_zeros = 0;
        for n in 0..4000u32 {
            let body = format!("{{\"line\": {n}}}\n").repeat(1 + n as usize % 3);
            let sealed = ChunkSeal::of("0123456789abcdef", (n as usize, 7, 3), body.as_bytes());
            let line = serde_json::to_vec(&SealLine {
                fre_journal_chunk: ChunkSeal::of(
                    "0123456789abcdef",
                    (n as usize, 7, 3),
                    body.as_bytes(),
                ),
            })
            .unwrap();
            let read: SealLine = serde_json::from_slice(&line).unwrap();
            assert_eq!(read.fre_journal_chunk, sealed, "{body:?}");
            assert_eq!(sealed.checksum.len(), 16);
            leading_zeros += usize::from(sealed.checksum.starts_with('0'));
            // Any other body has another checksum (FNV-1a 64 over these few thousand).
            let other = ChunkSeal::of("0123456789abcdef", (n as usize, 7, 3), b"x\n");
            assert_ne!(other.checksum, sealed.checksum);
        }
        assert!(
            leading_zeros > 100,
            "checksums with a leading zero were tried: {leading_zeros}"
        );
    }
}
