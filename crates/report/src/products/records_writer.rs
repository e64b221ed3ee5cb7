//! A sweep's records as they stream, chunk by chunk: `records.csv`, `records.parquet` or both,
//! in the staged output folder. `fre sweep` hands every completed chunk to [`RecordsWriter`]
//! and finishes it before the products are written.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result};

use crate::explorer::ExplorerSample;
use crate::products::registry::Product;
use crate::products::sweep_files::{records_header, write_record_rows};
use fre_explore::instances::Instances;
use fre_explore::run::Chunk;
use fre_store::output_dir::StagedDir;
use fre_store::provenance::Provenance;
use fre_store::records_parquet::ParquetRecords;

/// The open records files of one sweep, and the sample of them its explorer page draws.
pub struct RecordsWriter {
    csv: Option<(PathBuf, BufWriter<File>)>,
    parquet: Option<ParquetRecords>,
    explorer: ExplorerSample,
}

/// What a finished [`RecordsWriter`] leaves: the files' names, and the explorer's sample.
pub struct RecordsWritten {
    pub files: Vec<Product>,
    pub sample: ExplorerSample,
}

impl RecordsWriter {
    /// Opens `records.csv` (with its header) when `csv`, `records.parquet` when `parquet`.
    pub fn create(
        staged: &StagedDir,
        instances: &(impl Instances + ?Sized),
        provenance: &Provenance,
        csv: bool,
        parquet: bool,
    ) -> Result<Self> {
        let csv = if csv {
            let path = staged.file(&Product::RecordsCsv.file());
            let mut w = BufWriter::new(
                File::create(&path).with_context(|| format!("cannot create {}", path.display()))?,
            );
            w.write_all(records_header(instances).as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some((path, w))
        } else {
            None
        };
        let parquet = if parquet {
            Some(ParquetRecords::create(
                &staged.file(&Product::RecordsParquet.file()),
                instances,
                provenance,
            )?)
        } else {
            None
        };
        Ok(RecordsWriter {
            csv,
            parquet,
            explorer: ExplorerSample::new(instances),
        })
    }

    /// Samples the explorer's records as `expected` of `instances`' records (0: not known in
    /// advance), before any is written (`ExplorerSample::expecting`).
    pub fn expect_records(&mut self, instances: &(impl Instances + ?Sized), expected: usize) {
        self.explorer = ExplorerSample::expecting(instances, expected);
    }

    /// Appends one completed chunk to every open file.
    pub fn write(
        &mut self,
        instances: &(impl Instances + ?Sized),
        chunk: &Chunk<'_>,
    ) -> Result<()> {
        if let Some((path, w)) = &mut self.csv {
            write_record_rows(w, instances, chunk)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if let Some(p) = &mut self.parquet {
            p.write_chunk(instances, chunk)?;
        }
        self.explorer.push(instances, chunk);
        Ok(())
    }

    /// Flushes and closes the files; their names, for the summary, and the explorer's sample.
    pub fn finish(self) -> Result<RecordsWritten> {
        let mut names = Vec::new();
        if let Some((path, mut w)) = self.csv {
            w.flush()
                .with_context(|| format!("cannot write {}", path.display()))?;
            names.push(Product::RecordsCsv);
        }
        if let Some(p) = self.parquet {
            p.finish()?;
            names.push(Product::RecordsParquet);
        }
        Ok(RecordsWritten {
            files: names,
            sample: self.explorer,
        })
    }
}
