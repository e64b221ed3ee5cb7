//! A refined map's shards (`sweep.refine` with `--shard I/N` or a batch system's array): every
//! round's points are shared out among the N shards of one job array, which meet in their
//! shared output folder.
//!
//! Each round of a refinement depends on the records of the rounds before it, so the shards
//! cannot each run a slice of a grid known in advance. Instead every shard replays the whole
//! refinement (`explore::refine::run_refined`) with this module's runner: for round R, whose
//! points every shard's replay gives alike, shard J's part is the contiguous slice J of N of
//! them (`Shard::range`), written as `refine-rRRRR-JJJJJ-of-NNNNN.jsonl` with its manifest
//! (`shard_files::Manifest`, its `round` naming the round and the hash of its points), the
//! manifest renamed in last as a grid's shard writes it. A shard computes its own part of the
//! round first, then any other part nobody has claimed, then waits for the parts other shards
//! are computing; then it reads all N and goes on to the next round. So the N tasks share each
//! round when they run together, and a task that runs alone (the others queued, or run one
//! after another) computes every part itself: no array can wait on a task that has not
//! started. A later task finds the parts there and computes nothing.
//!
//! A part being computed is claimed by `.refine-rRRRR-JJJJJ-of-NNNNN.claim` (created
//! exclusively; it holds its process's `HOST-PID`), which the computing process touches every
//! [`HEARTBEAT`]; a claim whose process is gone from this host, or untouched for [`STALE`] (a
//! process killed on another node), or dated more than [`STALE`] in the future (a clock skewed
//! between nodes), or unreadable, is taken over; a shard waiting on a claim says so, naming the
//! part, the claim and its holder, every few seconds. Two processes that both take a part over
//! compute the same records (a record depends only on its point), and the manifest renamed in
//! last is whole either way. Rerunning a killed shard (or any shard) goes on from the parts
//! present, so a refinement interrupted anywhere costs only its unfinished parts.
//!
//! `fre merge DIR` replays the refinement once more, reading every round's parts
//! ([`RoundParts::reader`]): its products are byte for byte a whole run's, except
//! `summary.json`'s `seconds`, the parts' summed compute time.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use anyhow::{bail, Context, Result};

use crate::debris;
use crate::provenance::utc;
use crate::shard_files::{
    claim_name, read_part, round_stem, Manifest, PartWriter, RoundPart, MANIFEST_SUFFIX,
    ROUND_PART_PREFIX,
};
use fre_explore::backend::Backend;
use fre_explore::fingerprint::{fnv1a_update, FNV_OFFSET};
use fre_explore::horizon::HorizonCost;
use fre_explore::refine::{RefineError, RoundRecords};
use fre_explore::shard::{array_ranges, Shard};
use fre_explore::sweep::{PointRun, Sweep};
use fre_model::{Params, RegimeThresholds};

/// How often a computing process touches its claim.
pub const HEARTBEAT: Duration = Duration::from_secs(2);

/// How long a claim may go untouched before another process takes its part over.
pub const STALE: Duration = Duration::from_secs(30);

/// How often a shard waiting for other shards' parts says which it waits for.
const SAY_WAITING: Duration = Duration::from_secs(5);

/// How often a shard waiting for other shards' parts looks for them.
const POLL: Duration = Duration::from_millis(200);

/// FNV-1a 64 of a round's points, hex.
fn points_hash(indices: &[usize]) -> String {
    let h = indices.iter().fold(FNV_OFFSET, |h, &i| {
        fnv1a_update(h, &(i as u64).to_le_bytes())
    });
    format!("{h:016x}")
}

/// The shard count of the refined parts in `dir`, if it holds any; Err where it holds parts of
/// two counts, or a grid's shards beside them.
pub fn parts_count(dir: &Path) -> Result<Option<u64>> {
    let mut count: Option<(u64, String)> = None;
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(None);
    };
    let mut grid_part = None;
    for e in entries {
        let name = e?.file_name().to_string_lossy().into_owned();
        if !name.ends_with(MANIFEST_SUFFIX) {
            continue;
        }
        if name.starts_with("part-") {
            grid_part = Some(name);
            continue;
        }
        let Some(n) = name
            .strip_prefix(ROUND_PART_PREFIX)
            .and_then(|r| r.split("-of-").nth(1))
            .and_then(|r| r.strip_suffix(MANIFEST_SUFFIX))
            .and_then(|n| n.parse::<u64>().ok())
        else {
            continue;
        };
        match &count {
            Some((c, first)) if *c != n => bail!(
                "{} holds a refined map's parts of {c} shards ({first}) and of {n} ({name}): \
                 one folder holds one array's parts; give the shards the count they started \
                 with, or a new folder",
                dir.display()
            ),
            Some(_) => {}
            None => count = Some((n, name)),
        }
    }
    if let (Some((_, refined)), Some(grid)) = (&count, &grid_part) {
        bail!(
            "{} holds a refined map's parts ({refined}) and a grid's shards ({grid}): one folder \
             holds one study's shards",
            dir.display()
        );
    }
    Ok(count.map(|c| c.0))
}

/// What a shard needs to compute a part.
struct Compute<'a> {
    shard: Shard,
    sweep: &'a Sweep,
    thresholds: &'a RegimeThresholds,
    backend: &'a Backend,
}

/// The runner of a refinement whose rounds are shared among shards (module docs): a shard's,
/// which computes parts, or a merge's, which only reads them.
pub struct RoundParts<'a> {
    dir: PathBuf,
    count: u64,
    /// Every part's manifest but its own fields: the study and how the shards were run.
    template: Manifest,
    compute: Option<Compute<'a>>,
    quiet: bool,
    /// The parts this process computed, as (round, shard index).
    pub computed: Vec<(usize, u64)>,
    /// The parts' compute time, summed, s.
    pub seconds: f64,
}

impl<'a> RoundParts<'a> {
    /// The runner of shard `shard` writing into `dir`; `template` is its manifest but the
    /// fields of each part.
    pub fn shard(
        dir: &Path,
        shard: Shard,
        template: Manifest,
        sweep: &'a Sweep,
        thresholds: &'a RegimeThresholds,
        backend: &'a Backend,
        quiet: bool,
    ) -> Result<Self> {
        crate::shard_files::check_shard_folder(dir)?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        if let Some(n) = parts_count(dir)? {
            if n != shard.count {
                bail!(
                    "--shard {}/{}: {} holds a refined map's parts of {n} shards: one folder holds \
                     one array's parts; run the shards as 0..{n}, or give a new folder",
                    shard.index,
                    shard.count,
                    dir.display()
                );
            }
        }
        Ok(RoundParts {
            dir: dir.to_path_buf(),
            count: shard.count,
            template,
            compute: Some(Compute {
                shard,
                sweep,
                thresholds,
                backend,
            }),
            quiet,
            computed: Vec::new(),
            seconds: 0.0,
        })
    }

    /// The runner of a merge of `dir`'s parts of `count` shards, each of the study
    /// `template.study`.
    pub fn reader(dir: &Path, count: u64, template: Manifest) -> Self {
        RoundParts {
            dir: dir.to_path_buf(),
            count,
            template,
            compute: None,
            quiet: true,
            computed: Vec::new(),
            seconds: 0.0,
        }
    }

    /// Runs round `round`'s points (`indices` in the finest grid, `params`): the runner handed
    /// to `run_refined`.
    pub fn round(
        &mut self,
        round: usize,
        indices: &[usize],
        params: &[Params],
    ) -> Result<RoundRecords, RefineError> {
        self.round_parts(round, indices, params)
            .map_err(|e| RefineError::Round {
                round,
                message: format!("{e:#}"),
            })
    }

    fn round_parts(
        &mut self,
        round: usize,
        indices: &[usize],
        params: &[Params],
    ) -> Result<RoundRecords> {
        let hash = points_hash(indices);
        let shards: Vec<Shard> = (0..self.count)
            .map(|j| Shard {
                index: j,
                count: self.count,
            })
            .collect();
        let mut parts: Vec<Option<(Vec<PointRun>, Manifest)>> = vec![None; shards.len()];
        for (j, &s) in shards.iter().enumerate() {
            parts[j] = self.load(round, s, indices.len(), &hash)?;
        }
        if let Some(own) = self.compute.as_ref().map(|c| c.shard.index) {
            if !self.quiet {
                eprintln!(
                    "fre: refine round {round}: {} points in {} parts",
                    indices.len(),
                    self.count
                );
            }
            // Its own part first, then the others' from the next one on: shards that start
            // together begin on different parts.
            let order: Vec<usize> = (0..self.count)
                .map(|k| ((own + k) % self.count) as usize)
                .collect();
            let mut last_said = std::time::Instant::now();
            loop {
                let mut waiting = Vec::new();
                for &j in &order {
                    if parts[j].is_some() {
                        continue;
                    }
                    match Claim::take(&self.dir, round, shards[j])? {
                        Some(claim) => {
                            // Another process may have finished it since it was looked for.
                            parts[j] = match self.load(round, shards[j], indices.len(), &hash)? {
                                Some(p) => Some(p),
                                None => Some(self.compute_part(
                                    round, shards[j], indices, params, &hash, &claim,
                                )?),
                            };
                        }
                        None => waiting.push(j),
                    }
                }
                if waiting.is_empty() {
                    break;
                }
                // A shard that waits says on what, every few seconds: a part that never comes
                // is then a claim a user can see (and its holder).
                if !self.quiet && last_said.elapsed() >= SAY_WAITING {
                    for &j in &waiting {
                        let claim = self.dir.join(claim_name(round, shards[j]));
                        eprintln!(
                            "fre: refine round {round}: waiting for part {j} of {} ({}, {})",
                            self.count,
                            claim.display(),
                            ClaimState::of(&claim).describe()
                        );
                    }
                    last_said = std::time::Instant::now();
                }
                std::thread::sleep(POLL);
                for j in waiting {
                    parts[j] = self.load(round, shards[j], indices.len(), &hash)?;
                }
            }
        }
        let present: Vec<u64> = (0..self.count)
            .filter(|&j| parts[j as usize].is_some())
            .collect();
        if present.len() as u64 != self.count {
            let ranges = fre_explore::shard::missing_ranges(present.iter().copied(), self.count);
            bail!(
                "{} of its {} parts are missing from {}: the array did not finish; run those \
                 shards again with --array={} (or any one shard: it computes what is missing), \
                 then merge",
                self.count - present.len() as u64,
                self.count,
                self.dir.display(),
                array_ranges(&ranges, 64)
            );
        }
        let mut records = Vec::with_capacity(indices.len());
        // The runs and instance-steps of the round (`run_refined` counts the rounds).
        let mut cost = HorizonCost::default();
        for (runs, m) in parts.into_iter().flatten() {
            let part = m.round.as_ref().expect("a round part");
            cost.runs += part.runs;
            cost.instance_steps += part.instance_steps;
            self.seconds += m.seconds;
            records.extend(runs);
        }
        Ok((records, cost))
    }

    /// The part of `shard` in round `round` when it is present and whole: its records and
    /// manifest. `None` when it is absent, or (for a shard, which computes it again) broken;
    /// Err when it is another study's, or broken and this is a merge.
    fn load(
        &self,
        round: usize,
        shard: Shard,
        points: usize,
        hash: &str,
    ) -> Result<Option<(Vec<PointRun>, Manifest)>> {
        let stem = round_stem(round, shard);
        let path = self.dir.join(stem.clone() + MANIFEST_SUFFIX);
        let Ok(text) = std::fs::read_to_string(&path) else {
            return Ok(None);
        };
        let broken = |why: String| -> Result<Option<(Vec<PointRun>, Manifest)>> {
            if self.compute.is_some() {
                eprintln!("fre: {}: {why}; computing it again", path.display());
                Ok(None)
            } else {
                bail!(
                    "{}: {why}: run shard {} again (--array={}), then merge",
                    path.display(),
                    shard.index,
                    shard.index
                )
            }
        };
        let m: Manifest = match serde_json::from_str(&text) {
            Ok(m) => m,
            Err(e) => return broken(format!("not a part's manifest of fre ({e})")),
        };
        let why = self.template.study.differences(&m.study);
        if !why.is_empty() || m.study_hash != self.template.study_hash {
            bail!(
                "{} is a part of another study: it differs in {} (this run vs the part); one \
                 folder holds one study's shards: give these a new folder",
                path.display(),
                if why.is_empty() {
                    "its hash".into()
                } else {
                    why.join("; ")
                }
            );
        }
        let range = shard.range(points as u64);
        let want = Some(round);
        match &m.round {
            Some(p)
                if Some(p.round) == want
                    && p.points_hash == hash
                    && m.shard == shard
                    && (m.start, m.end, m.total) == (range.start, range.end, points as u64)
                    && m.part == stem.clone() + crate::shard_files::PART => {}
            _ => {
                return broken(format!(
                    "it is not the part of round {round}'s {points} points (hash {hash}) it is \
                     named for"
                ))
            }
        }
        let mut runs = Vec::with_capacity(m.rows as usize);
        let read = read_part(&self.dir, &m, usize::MAX, |chunk| {
            let horizons = chunk.horizons.map(|h| h.into_iter().map(Some).collect());
            let horizons: Vec<_> = horizons.unwrap_or_else(|| vec![None; chunk.records.len()]);
            runs.extend(chunk.records.into_iter().zip(horizons));
            Ok(())
        });
        match read {
            Ok(()) if runs.len() as u64 == m.end - m.start => Ok(Some((runs, m))),
            Ok(()) => broken(format!(
                "{} records for {} points",
                runs.len(),
                m.end - m.start
            )),
            Err(e) => broken(format!("{e:#}")),
        }
    }

    /// Computes and writes `shard`'s part of round `round`, its claim held.
    fn compute_part(
        &mut self,
        round: usize,
        shard: Shard,
        indices: &[usize],
        params: &[Params],
        hash: &str,
        claim: &Claim,
    ) -> Result<(Vec<PointRun>, Manifest)> {
        let c = self.compute.as_ref().expect("a shard computes");
        let range = shard.range(indices.len() as u64);
        let (a, b) = (range.start as usize, range.end as usize);
        let started = utc(SystemTime::now());
        let t0 = std::time::Instant::now();
        let (runs, cost) =
            claim.beating(|| c.sweep.run_points(&params[a..b], c.thresholds, c.backend))?;
        let stem = round_stem(round, shard);
        let mut part = PartWriter::create_as(&self.dir, &stem)?;
        let records: Vec<_> = runs.iter().map(|r| r.0.clone()).collect();
        let horizons: Option<Vec<_>> = runs.iter().map(|r| r.1).collect();
        part.write(&records, horizons.as_deref())?;
        let manifest = Manifest {
            shard,
            start: range.start,
            end: range.end,
            total: indices.len() as u64,
            round: Some(RoundPart {
                round,
                points_hash: hash.to_string(),
                runs: cost.runs,
                instance_steps: cost.instance_steps,
                by: debris::owner_tag(),
            }),
            seconds: t0.elapsed().as_secs_f64(),
            started_utc: started,
            finished_utc: utc(SystemTime::now()),
            ..self.template.clone()
        };
        part.finish(manifest.clone(), false)?;
        self.computed.push((round, shard.index));
        // The caller reads the round and the seconds: the rest is the file's.
        Ok((runs, manifest))
    }
}

/// What a claim file says of the process that holds it.
struct ClaimState {
    /// Its `HOST-PID`, when the file could be read.
    tag: Option<String>,
    /// How far its last touch is from now, either way (a clock ahead of this one on a node
    /// sharing the folder dates it in the future), and whether it is ahead, when its time
    /// could be read.
    skew: Option<(Duration, bool)>,
}

impl ClaimState {
    fn of(path: &Path) -> ClaimState {
        let now = SystemTime::now();
        ClaimState {
            tag: std::fs::read_to_string(path)
                .ok()
                .map(|t| t.trim().to_string()),
            skew: std::fs::metadata(path)
                .and_then(|m| m.modified())
                .ok()
                .map(|t| match now.duration_since(t) {
                    Ok(past) => (past, false),
                    Err(future) => (future.duration(), true),
                }),
        }
    }

    /// Whether the claim may be taken over: its process is gone from this host (or is this
    /// one), or it was last touched more than [`STALE`] away from now in either direction, or
    /// it cannot be read. A live holder touches it every [`HEARTBEAT`], so a claim dated far
    /// in the future (a skewed clock, a `touch -d`) is one no heartbeat here will ever age:
    /// waiting on it would be forever. Two processes computing one part write the same
    /// records, so taking over a live claim costs only time.
    fn is_stale(&self) -> bool {
        match (&self.tag, self.skew) {
            (Some(tag), Some((skew, _))) => {
                debris::is_dead(tag) || debris::is_self(tag) || skew > STALE
            }
            _ => true,
        }
    }

    /// "held by HOST-PID, touched 3 s ago", for a waiting shard's message.
    fn describe(&self) -> String {
        format!(
            "held by {}, touched {}",
            self.tag.as_deref().unwrap_or("(unreadable)"),
            match self.skew {
                None => "at an unreadable time".to_string(),
                Some((d, false)) => format!("{:.0} s ago", d.as_secs_f64()),
                Some((d, true)) => format!("{:.0} s ahead of this clock", d.as_secs_f64()),
            }
        )
    }
}

/// A part claimed by this process: its claim file, removed when dropped.
struct Claim {
    path: PathBuf,
}

impl Claim {
    /// Claims `shard`'s part of `round` in `dir`, taking over a stale claim (module docs);
    /// `None` while another process holds it.
    fn take(dir: &Path, round: usize, shard: Shard) -> Result<Option<Claim>> {
        let path = dir.join(claim_name(round, shard));
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    f.write_all(debris::owner_tag().as_bytes())
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    return Ok(Some(Claim { path }));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    if !ClaimState::of(&path).is_stale() {
                        return Ok(None);
                    }
                    // Gone already (its part finished) is as good as removed.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot create {}", path.display()))
                }
            }
        }
        Ok(None)
    }

    /// Runs `work`, touching the claim every [`HEARTBEAT`] meanwhile.
    fn beating<T>(&self, work: impl FnOnce() -> T) -> T {
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let path = self.path.clone();
        std::thread::scope(|s| {
            s.spawn(move || {
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    stopped.recv_timeout(HEARTBEAT)
                {
                    if let Ok(f) = std::fs::OpenOptions::new().write(true).open(&path) {
                        let _ = f.set_modified(SystemTime::now());
                    }
                }
            });
            let out = work();
            drop(stop);
            out
        })
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_round_s_points_hash_tells_every_other_list_apart() {
        let h = points_hash(&[3, 5, 8]);
        for other in [&[3, 5][..], &[5, 3, 8], &[3, 5, 9], &[], &[3, 5, 8, 0]] {
            assert_ne!(points_hash(other), h, "{other:?}");
        }
        assert_eq!(points_hash(&[3, 5, 8]), h);
        assert_eq!(h.len(), 16);
    }
}
