//! The files of a sharded sweep in its shared output folder, and their check before a merge.
//!
//! Shard I of N writes `part-IIIII-of-NNNNN.jsonl` (its records, one JSON object per line in
//! grid order: exact, since f64s round-trip through JSON) and then
//! `part-IIIII-of-NNNNN.manifest.json` ([`Manifest`]: the grid hash, the shard, its index
//! range, its row count and the part's checksum). Both are written into a hidden staging folder
//! of the shard's own and renamed into place, the manifest last, so a shard that is retried or
//! preempted leaves either its complete pair or nothing new. With `--format parquet|both` the
//! shard also writes `part-IIIII-of-NNNNN.parquet`, the records with typed columns: a folder
//! of such parts reads as one table in pyarrow, pandas, polars or DuckDB
//! (`read_parquet('DIR/part-*.parquet')`). `fre merge` reads the manifests
//! ([`check_shards`]) and refuses any set that is not exactly shards 0..N−1 of one grid with
//! intact parts.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::debris;
use crate::output_dir::remember_unfinished;
use crate::record_lines;
use fre_explore::fingerprint::{fnv1a_update, FNV_OFFSET};
use fre_explore::horizon::Horizon;
use fre_explore::identity::StudyIdentity;
use fre_explore::run::ChunkRecords;
use fre_explore::shard::{array_ranges, missing_ranges, Shard};
use fre_model::SummaryRecord;

/// A shard's manifest: what `fre merge` needs to check the part and rebuild the sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub fre_version: String,
    /// The study the shard belongs to: everything that changes a record or a product
    /// (`explore::identity`). Every shard of one sweep has the same.
    pub study: StudyIdentity,
    /// Its hash.
    pub study_hash: String,
    pub shard: Shard,
    /// Grid indices [start, end) and the grid's size.
    pub start: u64,
    pub end: u64,
    pub total: u64,
    pub rows: u64,
    /// FNV-1a 64 of the part file's bytes, hex.
    pub checksum: String,
    pub part: String,
    /// With `--format parquet|both`: the records again as a Parquet part (typed columns, as
    /// `records.parquet`), which pandas, polars and DuckDB read as one dataset with the other
    /// shards' (`part-*.parquet`), and its checksum.
    #[serde(default)]
    pub parquet: Option<(String, String)>,
    /// The shard's run time, s (the merged summary's `seconds` is their sum: the compute time).
    pub seconds: f64,
    /// How the shards were run, to rebuild the same sweep: the scenario file as given (read
    /// when it exists from where `fre merge` runs, so the products name it the same way) and
    /// its absolute path, the `--set` overrides, `--feasible` and `--slice`.
    pub scenario: String,
    pub scenario_abs: String,
    pub set: Vec<String>,
    pub feasible: Option<String>,
    pub slice: Option<String>,
    /// `--search`: the merge runs the decision's pattern search as the sweep would have (keyed
    /// `refine`, its older name, so that parts written before read the same).
    #[serde(default, rename = "refine")]
    pub search: bool,
    /// For a refined map's shard (`store::refine_shard_files`): the round its points are of;
    /// `start..end` then index that round's points, `total` their number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round: Option<RoundPart>,
    /// For a shard of `fre eval`: the points file as given and its absolute path (the
    /// scenario is then the one the points start from, "" for the default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<(String, String)>,
    pub backend: String,
    pub started_utc: String,
    pub finished_utc: String,
}

/// How a study was asked for, as its shards' manifests record it to rebuild it: the scenario
/// file (none: the default), the `--set` overrides, a sweep's `--feasible`, `--slice` and
/// `--search`, and for `fre eval` its points file.
pub struct Origin<'a> {
    pub scenario: Option<&'a Path>,
    pub set: &'a [String],
    pub feasible: Option<&'a str>,
    pub slice: Option<&'a str>,
    pub search: bool,
    pub points: Option<&'a Path>,
}

impl Manifest {
    /// A shard's manifest of `study`, asked for as `origin`, run on `backend` (described): the
    /// fields of the shard's own part (its range, rows, checksum, times) left empty.
    pub fn template(study: StudyIdentity, origin: &Origin<'_>, backend: String) -> Manifest {
        let given = |p: &Path| p.display().to_string();
        let absolute = |p: &Path| std::fs::canonicalize(p).map_or(given(p), |a| given(&a));
        Manifest {
            fre_version: env!("CARGO_PKG_VERSION").into(),
            study_hash: study.hash(),
            study,
            shard: Shard { index: 0, count: 1 },
            start: 0,
            end: 0,
            total: 0,
            rows: 0,
            checksum: String::new(),
            part: String::new(),
            parquet: None,
            seconds: 0.0,
            scenario: origin.scenario.map_or(String::new(), given),
            scenario_abs: origin.scenario.map_or(String::new(), absolute),
            set: origin.set.to_vec(),
            feasible: origin.feasible.map(str::to_string),
            slice: origin.slice.map(str::to_string),
            search: origin.search,
            round: None,
            points: origin.points.map(|p| (given(p), absolute(p))),
            backend,
            started_utc: String::new(),
            finished_utc: String::new(),
        }
    }
}

/// The name every file of `shard`'s part starts with.
fn stem(shard: Shard) -> String {
    format!("part-{:05}-of-{:05}", shard.index, shard.count)
}

/// A refined map's part: which round, of which points, and what computing it cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundPart {
    pub round: usize,
    /// FNV-1a 64 of the round's points (their indices in the finest grid), hex: every shard's
    /// replay of the refinement must have given the same points.
    pub points_hash: String,
    /// Instance runs and instance-steps of the part (with a per-instance horizon, every
    /// doubling's).
    pub runs: usize,
    pub instance_steps: u64,
    /// The process that computed it (`HOST-PID`, as staging folders name it).
    pub by: String,
}

/// The part file's name for `shard`.
pub fn part_name(shard: Shard) -> String {
    stem(shard) + PART
}

/// The manifest's name for `shard`.
pub fn manifest_name(shard: Shard) -> String {
    stem(shard) + MANIFEST_SUFFIX
}

/// The Parquet part's name for `shard`.
pub fn parquet_part_name(shard: Shard) -> String {
    stem(shard) + ".parquet"
}

/// What the names of a refined map's round parts start with.
pub const ROUND_PART_PREFIX: &str = "refine-r";

/// What the files of round `round`'s part of `shard` of a refined map start with
/// (`refine_shard_files`).
pub fn round_stem(round: usize, shard: Shard) -> String {
    format!(
        "{ROUND_PART_PREFIX}{round:04}-{:05}-of-{:05}",
        shard.index, shard.count
    )
}

/// The name of the claim on that part, held while a process computes it.
pub fn claim_name(round: usize, shard: Shard) -> String {
    format!(".{}.claim", round_stem(round, shard))
}

/// Whether `name` is a claim of a refined map's part.
pub fn is_claim(name: &str) -> bool {
    name.starts_with(&format!(".{ROUND_PART_PREFIX}")) && name.ends_with(".claim")
}

/// How a part's records file and its manifest end.
pub const PART: &str = ".jsonl";
pub const MANIFEST_SUFFIX: &str = ".manifest.json";

/// Whether `name` in `dir` is fre's: a part or a manifest (a plain file), a claim of a refined
/// map's part, a staging folder of fre's (a shard's, or a merge's for `merged/`), or a folder
/// fre wrote (`fre merge`'s `merged/`, which carries its `.fre-files`). A name listed but gone
/// when looked at counts as fre's: other shards write into the folder meanwhile, and their
/// claims and staging folders come and go (a user's file does not vanish under a shard).
fn is_shard_file(dir: &Path, name: &str) -> bool {
    let meta = match std::fs::symlink_metadata(dir.join(name)) {
        Ok(meta) => meta,
        Err(e) => return e.kind() == std::io::ErrorKind::NotFound,
    };
    let part = is_part_name(name)
        && [PART, MANIFEST_SUFFIX, ".parquet"]
            .iter()
            .any(|e| name.ends_with(e));
    ((part || is_claim(name)) && meta.is_file())
        || (meta.is_dir()
            && (debris::parse_staging(name).is_some()
                || dir.join(name).join(crate::output_dir::MANIFEST).is_file()))
}

/// Whether `name` is of a shard's part (a grid's or a point list's `part-…`, a refined map's
/// round part), whatever its suffix.
fn is_part_name(name: &str) -> bool {
    name.starts_with("part-") || name.starts_with(ROUND_PART_PREFIX)
}

/// The first shard part (a grid's, a point list's or a refined map's round part) in `dir`, if
/// it holds one: such a folder is for its shards and `fre merge`, not a whole run's products.
pub fn shard_part_in(dir: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| is_part_name(n) && n.ends_with(MANIFEST_SUFFIX))
        .collect();
    names.sort();
    names.into_iter().next()
}

/// Refuses a whole run's products into `dir` when it holds shard parts, saying what to do.
pub fn refuse_shard_folder(dir: &Path) -> Result<()> {
    if let Some(part) = shard_part_in(dir) {
        bail!(
            "{} holds shard parts (such as {part}): a folder of shards is for its shards and \
             `fre merge {}` (whose products go to its merged/), not a whole run's products: \
             merge it, or give --out another folder",
            dir.display(),
            dir.display()
        );
    }
    Ok(())
}

/// FNV-1a 64 of a file's bytes, hex.
fn file_checksum(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(format!("{:016x}", fnv1a_update(FNV_OFFSET, &bytes)))
}

/// Whether shards may write into `dir`: it does not exist, or holds only shard files.
pub fn check_shard_folder(dir: &Path) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        bail!(
            "{} is not a folder: give --out a folder for the shards",
            dir.display()
        );
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let name = e?.file_name().to_string_lossy().into_owned();
        if !is_shard_file(dir, &name) {
            bail!(
                "{} holds `{name}`, which no shard of fre wrote, and fre never deletes or \
                 edits such files: give the shards a new folder, or one only shards wrote",
                dir.display()
            );
        }
    }
    Ok(())
}

/// A shard's part being written: records go to a staging folder until [`PartWriter::finish`].
pub struct PartWriter {
    dir: PathBuf,
    staging: PathBuf,
    /// What its files' names start with ([`stem`] for a grid's shard).
    stem: String,
    out: BufWriter<File>,
    hash: u64,
    rows: u64,
}

impl PartWriter {
    pub fn create(dir: &Path, shard: Shard) -> Result<Self> {
        Self::create_as(dir, &stem(shard))
    }

    /// A part whose files' names start with `stem` (a refined map's round part).
    pub fn create_as(dir: &Path, stem: &str) -> Result<Self> {
        check_shard_folder(dir)?;
        // Staging folders of fre runs on this machine that were killed: a shard's, a merge's.
        debris::remove_dead_staging(dir, |_| true);
        let staging = dir.join(debris::staging_name(stem));
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("cannot create {}", staging.display()))?;
        remember_unfinished(&staging);
        let path = staging.join(stem.to_string() + PART);
        let out = BufWriter::new(
            File::create(&path).with_context(|| format!("cannot create {}", path.display()))?,
        );
        Ok(PartWriter {
            dir: dir.to_path_buf(),
            staging,
            stem: stem.to_string(),
            out,
            hash: FNV_OFFSET,
            rows: 0,
        })
    }

    /// Where a further file of this shard is written until [`PartWriter::finish`].
    pub fn staged(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Appends records, in grid order (with their horizons where the sweep has them).
    pub fn write(&mut self, records: &[SummaryRecord], horizons: Option<&[Horizon]>) -> Result<()> {
        for (k, r) in records.iter().enumerate() {
            let line = record_lines::line(r, horizons.map(|h| h[k]))?;
            self.hash = fnv1a_update(self.hash, &line);
            self.out
                .write_all(&line)
                .with_context(|| format!("cannot write {}{PART}", self.stem))?;
            self.rows += 1;
        }
        Ok(())
    }

    /// Renames the part (and the Parquet part, when `parquet`, written at
    /// [`staged`](Self::staged)`(parquet_part_name)`) into place, then writes the manifest
    /// (filled in with the row count and checksums) and renames it in last.
    pub fn finish(mut self, mut manifest: Manifest, parquet: bool) -> Result<PathBuf> {
        self.out.flush()?;
        manifest.rows = self.rows;
        manifest.checksum = format!("{:016x}", self.hash);
        manifest.part = self.stem.clone() + PART;
        let mut names = vec![manifest.part.clone()];
        if parquet {
            let name = self.stem.clone() + ".parquet";
            manifest.parquet = Some((name.clone(), file_checksum(&self.staged(&name))?));
            names.push(name);
        }
        for name in names {
            let part = self.dir.join(&name);
            std::fs::rename(self.staging.join(&name), &part)
                .with_context(|| format!("cannot write {}", part.display()))?;
        }
        let name = self.stem.clone() + MANIFEST_SUFFIX;
        let staged = self.staging.join(&name);
        std::fs::write(&staged, serde_json::to_string_pretty(&manifest)? + "\n")
            .with_context(|| format!("cannot write {}", staged.display()))?;
        let path = self.dir.join(name);
        std::fs::rename(&staged, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let _ = std::fs::remove_dir(&self.staging);
        Ok(path)
    }
}

/// The manifests of a complete, consistent shard set, in shard order.
pub fn check_shards(dir: &Path) -> Result<Vec<Manifest>> {
    let mut manifests: Vec<(String, Manifest)> = Vec::new();
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    for e in entries {
        let name = e?.file_name().to_string_lossy().into_owned();
        // A refined map's round parts are merged by `refine_shard_files`.
        if !name.ends_with(MANIFEST_SUFFIX) || !name.starts_with("part-") {
            continue;
        }
        let path = dir.join(&name);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let m: Manifest = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a shard manifest of fre", path.display()))?;
        manifests.push((name, m));
    }
    manifests.sort_by(|a, b| a.0.cmp(&b.0));
    let Some((first_name, first)) = manifests.first().cloned() else {
        bail!(
            "{}: no shard manifests (part-*.manifest.json) to merge",
            dir.display()
        );
    };
    let mut by_index: BTreeMap<u64, Vec<&str>> = BTreeMap::new();
    for (name, m) in &manifests {
        by_index.entry(m.shard.index).or_default().push(name);
    }
    if let Some((i, names)) = by_index.iter().find(|(_, n)| n.len() > 1) {
        bail!("shard {i} appears twice: {}", names.join(" and "));
    }
    for (name, m) in &manifests {
        Shard::new(m.shard.index, m.shard.count).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        // Each manifest names its own files, by its own shard.
        let own = [
            ("manifest", name.clone(), manifest_name(m.shard)),
            ("part", m.part.clone(), part_name(m.shard)),
        ]
        .into_iter()
        .chain(
            m.parquet
                .iter()
                .map(|(p, _)| ("Parquet part", p.clone(), parquet_part_name(m.shard))),
        );
        for (what, given, want) in own {
            if given != want {
                bail!(
                    "{name}: shard {} of {} names its {what} `{given}`, but that shard's {what} is \
                     `{want}`: the manifest was edited or copied; rerun shard {} with --array={}",
                    m.shard.index,
                    m.shard.count,
                    m.shard.index,
                    m.shard.index
                );
            }
        }
        let why = first.study.differences(&m.study);
        if !why.is_empty() || m.study_hash != m.study.hash() || m.total != first.total {
            bail!(
                "{name} is a shard of another study than {first_name}: they differ in {} \
                 ({first_name} vs {name}); one folder holds one sweep's shards",
                if why.is_empty() {
                    format!(
                        "the grid's size or hash ({} vs {} points)",
                        first.total, m.total
                    )
                } else {
                    why.join("; ")
                }
            );
        }
        if m.shard.count != first.shard.count {
            bail!(
                "{name} is shard {} of {}, but {first_name} is of {}: the shards of one merge \
                 share one count",
                m.shard.index,
                m.shard.count,
                first.shard.count
            );
        }
    }
    let count = first.shard.count;
    if count > first.total.max(1) {
        bail!(
            "{first_name}: {count} shards of a grid of {} instances: a shard count may not exceed \
             the instances",
            first.total
        );
    }
    // Ranges between the shards present: memory follows the manifests, never the count.
    let missing = missing_ranges(by_index.keys().copied(), count);
    if !missing.is_empty() {
        let n: u64 = missing.iter().map(|(a, b)| b - a + 1).sum();
        bail!(
            "{n} of {count} shards are missing; rerun them with --array={}",
            array_ranges(&missing, 64)
        );
    }
    let manifests: Vec<Manifest> = manifests.into_iter().map(|(_, m)| m).collect();
    for m in &manifests {
        let want = m.shard.range(m.total);
        if (m.start, m.end) != (want.start, want.end) || m.rows != m.end - m.start {
            bail!(
                "{}: shard {} of {} covers [{}, {}) with {} rows, but its range is [{}, {})",
                manifest_name(m.shard),
                m.shard.index,
                count,
                m.start,
                m.end,
                m.rows,
                want.start,
                want.end
            );
        }
        if let Some((name, checksum)) = &m.parquet {
            let path = dir.join(name);
            if !path.is_file() || &file_checksum(&path)? != checksum {
                bail!(
                    "{name}: the Parquet part is missing or corrupted (its manifest says checksum \
                     {checksum}): rerun shard {} with --array={}",
                    m.shard.index,
                    m.shard.index
                );
            }
        }
        let PartScan {
            rows,
            hash,
            unreadable,
        } = scan_part(&dir.join(&m.part), m.study.has_horizons(), |_| Ok(()))?;
        if rows != m.rows || format!("{hash:016x}") != m.checksum {
            bail!(
                "{}: the part is corrupted or incomplete ({rows} rows, checksum {hash:016x}; \
                 its manifest says {} rows, checksum {}): rerun shard {} with --array={}",
                m.part,
                m.rows,
                m.checksum,
                m.shard.index,
                m.shard.index
            );
        }
        // Intact, yet a line is not a record of this fre (a part written by a version that
        // stored its records otherwise).
        if let Some((line, why)) = unreadable {
            bail!(
                "{} line {line}: not a record ({why}): rerun shard {} with --array={}",
                m.part,
                m.shard.index,
                m.shard.index
            );
        }
    }
    Ok(manifests)
}

/// What reading a part found.
struct PartScan {
    rows: u64,
    /// FNV-1a 64 of its bytes.
    hash: u64,
    /// The first line that is not a record (1-based), and why.
    unreadable: Option<(u64, String)>,
}

/// Reads a part line by line, handing each record (and its horizon, `with_horizon`) to `each`.
fn scan_part(
    path: &Path,
    with_horizon: bool,
    mut each: impl FnMut((SummaryRecord, Option<Horizon>)) -> Result<()>,
) -> Result<PartScan> {
    let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut reader = BufReader::new(file);
    let (mut rows, mut hash, mut unreadable) = (0u64, FNV_OFFSET, None);
    let mut line = Vec::new();
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if n == 0 {
            break;
        }
        hash = fnv1a_update(hash, &line);
        rows += 1;
        let text = line.strip_suffix(b"\n").unwrap_or(&line);
        match record_lines::parse(text, with_horizon) {
            Ok(r) => each(r)?,
            // The checksum names a corrupted part; parsing goes on to count what is there.
            Err(why) => {
                unreadable.get_or_insert((rows, why));
            }
        }
    }
    Ok(PartScan {
        rows,
        hash,
        unreadable,
    })
}

/// Reads a checked part's records (and horizons, where its study has them), handing them to
/// `each` in chunks of at most `chunk`.
pub fn read_part(
    dir: &Path,
    m: &Manifest,
    chunk: usize,
    mut each: impl FnMut(ChunkRecords) -> Result<()>,
) -> Result<()> {
    let mut buf = Vec::with_capacity(chunk.min(m.rows as usize));
    let path = dir.join(&m.part);
    let mut delivered = 0u64;
    let mut hand = |buf: &mut Vec<_>| {
        let n = buf.len() as u64;
        let (records, horizons) = record_lines::split(std::mem::take(buf));
        delivered += n;
        each(ChunkRecords { records, horizons })
    };
    let PartScan { hash, .. } = scan_part(&path, m.study.has_horizons(), |r| {
        buf.push(r);
        if buf.len() == chunk {
            hand(&mut buf)?;
        }
        Ok(())
    })?;
    if !buf.is_empty() {
        hand(&mut buf)?;
    }
    if delivered != m.rows || format!("{hash:016x}") != m.checksum {
        bail!("{}: changed while it was merged", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_refined_part_s_claim_is_a_claim() {
        let s = Shard { index: 2, count: 4 };
        assert!(is_claim(&claim_name(1, s)));
        assert_eq!(claim_name(1, s), ".refine-r0001-00002-of-00004.claim");
        for name in [
            "notes.claim",
            ".notes.claim",
            ".refine-r0001-00002-of-00004.jsonl",
            "refine-r0001-00002-of-00004.claim",
        ] {
            assert!(!is_claim(name), "{name}");
        }
    }

    #[test]
    fn a_listed_name_gone_when_looked_at_is_another_shard_s_and_a_user_s_file_is_not() {
        let dir = std::env::temp_dir().join(format!("fre-shard-files-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // A claim that another shard removed between the listing and the look.
        assert!(is_shard_file(&dir, ".refine-r0001-00002-of-00004.claim"));
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        assert!(!is_shard_file(&dir, "notes.txt"));
        std::fs::write(dir.join(".refine-r0001-00002-of-00004.claim"), "00000000-1").unwrap();
        assert!(is_shard_file(&dir, ".refine-r0001-00002-of-00004.claim"));
        // A folder named like a claim is not one.
        std::fs::create_dir(dir.join(".refine-r0002-00000-of-00004.claim")).unwrap();
        assert!(!is_shard_file(&dir, ".refine-r0002-00000-of-00004.claim"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
