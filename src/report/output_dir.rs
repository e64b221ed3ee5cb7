//! A results folder that appears complete or not at all, and that never loses a file fre did
//! not write.
//!
//! Every folder fre writes carries [`MANIFEST`], the list of the files it wrote there. A later
//! run into the same folder replaces exactly those files and leaves any other (a user's
//! `notes.txt`) in place. A folder that exists, is not empty and has no manifest is refused up
//! front, before any work: fre cannot tell its files from the user's.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::ReportError;

/// The file in each output folder that lists what fre wrote there, one name a line.
pub const MANIFEST: &str = ".fre-files";

/// Files are written into a hidden staging folder beside `target`; [`StagedDir::commit`]
/// moves them into `target`. Dropped without commit (an error, a panic, or an interrupt, see
/// [`remove_unfinished`]), the staging folder is removed and any earlier `target` is left
/// untouched.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The staging folders of this process not yet committed: what an interrupt must remove.
static UNFINISHED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Removes every staging folder of this process that was not committed. Called on SIGINT and
/// SIGTERM (see `cli`), where destructors do not run.
pub fn remove_unfinished() {
    if let Ok(list) = UNFINISHED.lock() {
        for dir in list.iter() {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// What an interrupt should tell the user beside the cleanup: how to resume a journaled sweep.
static INTERRUPT_NOTE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Sets what an interrupt says (see [`interrupt_note`]).
pub fn set_interrupt_note(note: String) {
    if let Ok(mut n) = INTERRUPT_NOTE.lock() {
        *n = Some(note);
    }
}

/// What an interrupt says, when a command set it.
pub fn interrupt_note() -> Option<String> {
    INTERRUPT_NOTE.lock().ok().and_then(|n| n.clone())
}

/// Adds `dir` to the staging folders an interrupt removes (a shard's staging folder).
pub fn remember_unfinished(dir: &Path) {
    if let Ok(mut list) = UNFINISHED.lock() {
        list.push(dir.to_path_buf());
    }
}

/// The names in `dir`'s manifest; `None` when it has none.
fn manifest_of(dir: &Path) -> Result<Option<BTreeSet<String>>, ReportError> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    Ok(Some(
        text.lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(String::from)
            .collect(),
    ))
}

/// The names of the entries of `dir`.
fn entries(dir: &Path) -> Result<BTreeSet<String>, ReportError> {
    let mut out = BTreeSet::new();
    for e in std::fs::read_dir(dir).map_err(io_err(dir))? {
        let e = e.map_err(io_err(dir))?;
        out.insert(e.file_name().to_string_lossy().into_owned());
    }
    Ok(out)
}

/// Whether fre may write into `target`: it does not exist, is empty, or carries a manifest.
pub fn check_writable(target: &Path) -> Result<(), ReportError> {
    if !target.exists() {
        return Ok(());
    }
    if !target.is_dir() {
        return Err(ReportError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    if manifest_of(target)?.is_some() {
        return Ok(());
    }
    match entries(target)?.into_iter().next() {
        None => Ok(()),
        Some(example) => Err(ReportError::Foreign {
            path: target.to_path_buf(),
            example,
        }),
    }
}

/// Removes the staging folders of `name` left by fre processes that no longer run (a
/// `kill -9`, a node lost mid-run): fre's own, recognised by name and by a process id that
/// `/proc` no longer lists. Where there is no `/proc` nothing is removed.
fn remove_stale_staging(parent: &Path, name: &str) {
    let prefix = format!(".{name}.partial-");
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = file
            .strip_prefix(&prefix)
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

impl StagedDir {
    pub fn new(target: &Path) -> Result<Self, ReportError> {
        check_writable(target)?;
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        remove_stale_staging(parent, &name);
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        // A staging folder of this name is this process's own (the name carries its id).
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
        }
        std::fs::create_dir_all(&staging).map_err(io_err(&staging))?;
        remember_unfinished(&staging);
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where a file named `name` is to be written now.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes `bytes` to the staged file `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), ReportError> {
        let path = self.file(name);
        std::fs::write(&path, bytes).map_err(io_err(&path))
    }

    /// Moves the staged files into the target folder, replacing the files an earlier fre run
    /// wrote there and nothing else. When the target holds only fre's files the folder is
    /// swapped whole (one rename); otherwise file by file, the manifest last.
    pub fn commit(mut self) -> Result<PathBuf, ReportError> {
        let mut written = entries(&self.staging)?;
        written.remove(MANIFEST);
        let mut manifest = format!(
            "# fre {} wrote these files here; a later fre run replaces only them\n",
            env!("CARGO_PKG_VERSION")
        );
        for name in &written {
            manifest.push_str(name);
            manifest.push('\n');
        }
        self.write(MANIFEST, manifest.as_bytes())?;
        // Checked again: the folder may have appeared or changed while the work ran.
        check_writable(&self.target)?;
        if self.target.exists() {
            let old = manifest_of(&self.target)?.unwrap_or_default();
            let present = entries(&self.target)?;
            let foreign: Vec<&String> = present
                .iter()
                .filter(|n| *n != MANIFEST && !old.contains(*n))
                .collect();
            if foreign.is_empty() {
                for name in &present {
                    let path = self.target.join(name);
                    std::fs::remove_file(&path).map_err(io_err(&path))?;
                }
                std::fs::remove_dir(&self.target).map_err(io_err(&self.target))?;
                std::fs::rename(&self.staging, &self.target).map_err(io_err(&self.target))?;
            } else {
                for name in old.iter().filter(|n| !written.contains(*n)) {
                    let path = self.target.join(name);
                    if path.is_file() {
                        std::fs::remove_file(&path).map_err(io_err(&path))?;
                    }
                }
                for name in written.iter().map(String::as_str).chain([MANIFEST]) {
                    let to = self.target.join(name);
                    std::fs::rename(self.file(name), &to).map_err(io_err(&to))?;
                }
                std::fs::remove_dir(&self.staging).map_err(io_err(&self.staging))?;
            }
        } else {
            std::fs::rename(&self.staging, &self.target).map_err(io_err(&self.target))?;
        }
        self.committed = true;
        self.forget();
        Ok(self.target.clone())
    }

    fn forget(&self) {
        if let Ok(mut list) = UNFINISHED.lock() {
            list.retain(|d| d != &self.staging);
        }
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            self.forget();
        }
    }
}
