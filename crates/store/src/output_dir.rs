//! A results folder that appears complete or not at all, and that never loses a file fre did
//! not write.
//!
//! Every folder fre writes carries [`MANIFEST`], the list of the files it wrote there. A later
//! run into the same folder replaces exactly those files and leaves any other (a user's
//! `notes.txt`) in place. A folder that exists, is not empty and has no manifest is refused up
//! front, before any work: fre cannot tell its files from the user's.
//!
//! A folder belongs to its study: the manifest names the study whose products it holds (a
//! line `# study: …`: the command and what it ran, [`Owner`]), and a run of another study into
//! it is refused up front, naming both, whether the folder came from a default (`fre eval
//! desc.csv` beside a sweep named `desc`) or from `--out`. A manifest written before fre named
//! studies has no such line and is taken as any study's.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::{debris, StoreError};

/// The file in each output folder that lists what fre wrote there, one name a line.
pub const MANIFEST: &str = ".fre-files";

/// The manifest line that names the folder's study.
const STUDY_LINE: &str = "# study: ";

/// Which study a folder's products are of (module docs): the command and what it ran, one
/// line of text. Two runs are the same study when these agree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Owner(String);

impl Owner {
    /// `fre sweep` of the scenario named `name`, whole, refined, or merged from its shards.
    pub fn sweep(name: &str) -> Owner {
        Owner(format!("fre sweep of the scenario `{name}`"))
    }

    /// `fre run` of the scenario named `name`.
    pub fn run(name: &str) -> Owner {
        Owner(format!("fre run of the scenario `{name}`"))
    }

    /// `fre eval` (or its merge) of the points file `points`, by its absolute path where it
    /// has one: two files of one name in two folders are two studies.
    pub fn eval(points: &Path) -> Owner {
        let path = std::fs::canonicalize(points).unwrap_or_else(|_| points.to_path_buf());
        Owner(format!("fre eval of {}", path.display()))
    }

    /// `fre calibrate`'s fit of the model `model` (its folder under the calibration's).
    pub fn calibrate(model: &str) -> Owner {
        Owner(format!("fre calibrate of the model `{model}`"))
    }

    /// `fre reproduce`.
    pub fn reproduce() -> Owner {
        Owner("fre reproduce".into())
    }

    /// `fre bench`.
    pub fn bench() -> Owner {
        Owner("fre bench".into())
    }

    fn text(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for Owner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Files are written into a hidden staging folder beside `target`; [`StagedDir::commit`]
/// moves them into `target`. Dropped without commit (an error, a panic, or an interrupt, see
/// [`remove_unfinished`]), the staging folder is removed and any earlier `target` is left
/// untouched.
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    study: Owner,
    committed: bool,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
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

/// Why a folder's manifest does not make it fre's, if it does not: an entry that is not a plain
/// name of a file in the folder (`../victim.txt`, `/etc/passwd`, `sub/x`), or a listed name that
/// is now a folder or a symlink (a user's, whatever the list says).
fn manifest_problem(dir: &Path, names: &BTreeSet<String>) -> Option<String> {
    for name in names {
        if !is_plain_name(name) {
            return Some(format!(
                "its {MANIFEST} names `{name}`, which is not a file of this folder"
            ));
        }
        match std::fs::symlink_metadata(dir.join(name)) {
            Ok(m) if !m.is_file() => {
                return Some(format!(
                    "`{name}` is listed in its {MANIFEST} but is a {}",
                    if m.is_dir() { "folder" } else { "symlink" }
                ))
            }
            _ => {}
        }
    }
    None
}

/// A name of an entry directly inside a folder: not empty, not `.` or `..`, no separator.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains(['/', '\\', '\0'])
}

/// The names in `dir`'s manifest; `None` when it has none.
fn manifest_of(dir: &Path) -> Result<Option<BTreeSet<String>>, StoreError> {
    let path = dir.join(MANIFEST);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(StoreError::Io { path, source }),
        // A manifest that is a symlink or a folder is not one fre wrote.
        Ok(m) if !m.is_file() => {
            return Err(StoreError::Foreign {
                path: dir.to_path_buf(),
                example: MANIFEST.into(),
            })
        }
        Ok(_) => {}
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

/// The study `dir`'s manifest names, if it names one.
fn study_of(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix(STUDY_LINE))
        .map(|s| s.trim().to_string())
}

/// The names of the entries of `dir`.
fn entries(dir: &Path) -> Result<BTreeSet<String>, StoreError> {
    let mut out = BTreeSet::new();
    for e in std::fs::read_dir(dir).map_err(io_err(dir))? {
        let e = e.map_err(io_err(dir))?;
        out.insert(e.file_name().to_string_lossy().into_owned());
    }
    Ok(out)
}

/// Whether the entry `name` of `dir` is one of fre's own temporary folders (a staging folder
/// or a sweep's journal, of any output folder): never a user's, never removed here.
fn is_fre_debris(dir: &Path, name: &str) -> bool {
    let path = dir.join(name);
    let is_dir = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
    is_dir && (debris::parse_staging(name).is_some() || crate::journal::is_journal_folder(&path))
}

/// The folder fre is to write for `--out target`: `target` itself, or, where `target` is a
/// symlink or ends in `.` or `..`, the folder it resolves to, judged by the same rules as any
/// other (a symlink is followed, never replaced or emptied). A symlink that leads nowhere, or
/// to a file, is refused.
pub fn resolve_out(target: &Path) -> Result<PathBuf, StoreError> {
    let dotted = target.file_name().is_none();
    let link = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    if !dotted && !link {
        return Ok(target.to_path_buf());
    }
    let real = std::fs::canonicalize(target).map_err(|source| StoreError::Io {
        path: target.to_path_buf(),
        source,
    })?;
    if !real.is_dir() {
        return Err(StoreError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    Ok(real)
}

/// Whether fre may write the products of `study` into `target`: it does not exist, is empty,
/// or carries a manifest of plain names of its own files, of the same study (module docs).
/// fre's own temporary folders inside it (a staging folder, a journal) count as nothing.
pub fn check_writable(target: &Path, study: &Owner) -> Result<(), StoreError> {
    let meta = match std::fs::symlink_metadata(target) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(source) => {
            return Err(StoreError::Io {
                path: target.to_path_buf(),
                source,
            })
        }
        Ok(m) => m,
    };
    if !meta.is_dir() {
        return Err(StoreError::NotAFolder {
            path: target.to_path_buf(),
        });
    }
    if let Some(names) = manifest_of(target)? {
        if let Some(theirs) = study_of(target).filter(|t| t != study.text()) {
            return Err(StoreError::OtherStudy {
                path: target.to_path_buf(),
                theirs,
                ours: study.to_string(),
            });
        }
        return match manifest_problem(target, &names) {
            None => Ok(()),
            Some(reason) => Err(StoreError::ForeignManifest {
                path: target.to_path_buf(),
                reason,
            }),
        };
    }
    match entries(target)?
        .into_iter()
        .find(|n| !is_fre_debris(target, n))
    {
        None => Ok(()),
        Some(example) => Err(StoreError::Foreign {
            path: target.to_path_buf(),
            example,
        }),
    }
}

/// Whether `dir` is the current directory or holds it: a folder that must not be swapped for
/// another (the shell standing in it would be left in a removed folder).
fn holds_cwd(dir: &Path) -> bool {
    match (std::env::current_dir(), std::fs::canonicalize(dir)) {
        (Ok(cwd), Ok(dir)) => cwd.starts_with(dir),
        _ => true,
    }
}

impl StagedDir {
    /// Stages a folder for `study`'s products in `target` (resolved as [`resolve_out`] does),
    /// after checking that fre may write there: every check happens here, before any work.
    pub fn new(target: &Path, study: Owner) -> Result<Self, StoreError> {
        let target = &resolve_out(target)?;
        check_writable(target, &study)?;
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(io_err(parent))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        debris::remove_dead_staging(parent, |f| debris::is_staging_of(f, &name));
        let staging = parent.join(debris::staging_name(&name));
        // A staging folder of this name is this process's own (the name carries its id).
        if std::fs::symlink_metadata(&staging).is_ok() {
            std::fs::remove_dir_all(&staging).map_err(io_err(&staging))?;
        }
        std::fs::create_dir_all(&staging).map_err(io_err(&staging))?;
        remember_unfinished(&staging);
        Ok(StagedDir {
            target: target.to_path_buf(),
            staging,
            study,
            committed: false,
        })
    }

    /// Where a file named `name` is to be written now.
    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes `bytes` to the staged file `name`.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), StoreError> {
        let path = self.file(name);
        std::fs::write(&path, bytes).map_err(io_err(&path))
    }

    /// Moves the staged files into the target folder, replacing the files an earlier fre run
    /// wrote there and nothing else. When the target holds only fre's files the folder is
    /// swapped whole (one rename); otherwise file by file, the manifest last.
    pub fn commit(mut self) -> Result<PathBuf, StoreError> {
        let mut written = entries(&self.staging)?;
        written.remove(MANIFEST);
        let mut manifest = format!(
            "# fre {} wrote these files here; a later fre run replaces only them\n\
             {STUDY_LINE}{}\n",
            env!("CARGO_PKG_VERSION"),
            self.study
        );
        for name in &written {
            manifest.push_str(name);
            manifest.push('\n');
        }
        self.write(MANIFEST, manifest.as_bytes())?;
        // Checked again: the folder may have appeared or changed while the work ran.
        check_writable(&self.target, &self.study)?;
        if std::fs::symlink_metadata(&self.target).is_ok() {
            let old = manifest_of(&self.target)?.unwrap_or_default();
            let present = entries(&self.target)?;
            // Whatever is neither fre's listed file nor its manifest stays: a user's file, or
            // fre's staging or journal folder of another output.
            let kept = present.iter().any(|n| n != MANIFEST && !old.contains(n));
            // A file fre is to write whose name is taken by one fre did not write: refused
            // before anything moves.
            if let Some(taken) = written
                .iter()
                .find(|n| present.contains(*n) && !old.contains(*n))
            {
                return Err(StoreError::Foreign {
                    path: self.target.clone(),
                    example: taken.clone(),
                });
            }
            // Listed files only (check_writable made sure each is a plain file name).
            let remove_listed = |names: &mut dyn Iterator<Item = &String>| {
                for name in names {
                    let path = self.target.join(name);
                    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
                        std::fs::remove_file(&path).map_err(io_err(&path))?;
                    }
                }
                Ok::<(), StoreError>(())
            };
            if !kept && !holds_cwd(&self.target) {
                remove_listed(&mut old.iter().chain([&MANIFEST.to_string()]))?;
                std::fs::remove_dir(&self.target).map_err(io_err(&self.target))?;
                std::fs::rename(&self.staging, &self.target).map_err(io_err(&self.target))?;
            } else {
                remove_listed(&mut old.iter().filter(|n| !written.contains(*n)))?;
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
