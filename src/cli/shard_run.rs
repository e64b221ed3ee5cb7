//! One shard of a run (`--shard I/N`): its index range of a sweep's grid or a point list, run
//! and written as a part and a manifest into the shared output folder, for `fre merge`.

use std::path::Path;

use anyhow::Result;

use crate::backend::Backend;
use crate::explore::instances::Instances;
use crate::explore::run::run_range;
use crate::explore::shard::Shard;
use crate::model::RegimeThresholds;
use crate::report::text::progress::progress_bar;
use crate::store::provenance::{utc, Provenance};
use crate::store::records_parquet::ParquetRecords;
use crate::store::shard_files::{parquet_part_name, Manifest, PartWriter};

/// What a shard writes, and where.
pub struct ShardRun<'a> {
    pub shard: Shard,
    /// The shared output folder every shard writes into.
    pub out: &'a Path,
    /// The manifest as the command ran, its part's own fields left empty.
    pub template: Manifest,
    pub provenance: &'a Provenance<'a>,
    /// Also write the records as a Parquet part.
    pub parquet: bool,
    pub quiet: bool,
}

/// Runs `how.shard`'s index range of `instances` and writes its part and manifest.
pub fn run_shard(
    instances: &(impl Instances + ?Sized),
    thresholds: &RegimeThresholds,
    backend: &Backend,
    how: ShardRun<'_>,
) -> Result<()> {
    let ShardRun {
        shard,
        out,
        template,
        provenance,
        parquet,
        quiet,
    } = how;
    let total = instances.len() as u64;
    let range = shard.range(total);
    let started = utc(std::time::SystemTime::now());
    let t0 = std::time::Instant::now();
    let mut part = PartWriter::create(out, shard)?;
    let mut parquet = if parquet {
        Some(ParquetRecords::create(
            &part.staged(&parquet_part_name(shard)),
            instances,
            provenance,
        )?)
    } else {
        None
    };
    let bar = progress_bar((range.end - range.start) as usize, "instances", !quiet);
    run_range(
        instances,
        range.start as usize..range.end as usize,
        thresholds,
        backend,
        |chunk| {
            bar.set_position((chunk.start + chunk.records.len()) as u64 - range.start);
            if let Some(p) = &mut parquet {
                p.write_chunk(instances, &chunk)?;
            }
            part.write(chunk.records, chunk.horizons)
        },
    )?;
    bar.finish_and_clear();
    let with_parquet = parquet.is_some();
    if let Some(mut p) = parquet {
        // The shard's place in its sweep, as its manifest gives it.
        p.add_metadata(
            "fre.shard",
            serde_json::json!({
                "shard": shard,
                "start": range.start,
                "end": range.end,
                "total": total,
                "study_hash": template.study_hash,
            })
            .to_string(),
        );
        p.finish()?;
    }
    let manifest = part.finish(
        Manifest {
            shard,
            start: range.start,
            end: range.end,
            total,
            seconds: t0.elapsed().as_secs_f64(),
            started_utc: started,
            finished_utc: utc(std::time::SystemTime::now()),
            ..template
        },
        with_parquet,
    )?;
    println!(
        "shard {} of {}: indices {}..{} of {total} written to {}; once every shard is done: fre merge {}",
        shard.index,
        shard.count,
        range.start,
        range.end,
        manifest.display(),
        out.display()
    );
    Ok(())
}
