//! `records.parquet`: the rows of `records.csv` as typed Parquet columns, streamed one row group
//! per chunk of the sweep, so memory stays bounded by the chunk. The columns are those of the
//! CSV, in its order and under its names: the index (u64), each swept parameter (f64), every
//! column of the record's table (f64), the predicates (booleans) and the regime (a string,
//! dictionary-encoded). One CSV column is left out: the record's 0/1 `non_finite`, which shares
//! its name with the predicate (the same fact), which Parquet readers require to be unique. The file's key-value metadata carries the provenance (fre version,
//! scenario, overrides, resolved base parameters), the axes and each column's unit.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result};
use parquet::basic::{Compression, IntType, LogicalType, Repetition, Type as PhysicalType};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use super::provenance::Provenance;
use crate::explore::run::Chunk;
use crate::explore::sweep::Sweep;
use crate::model::columns::{Column, COLUMNS};
use crate::model::Predicates;

/// The record's columns as the file holds them: those whose name no predicate takes.
fn record_columns() -> impl Iterator<Item = &'static Column> {
    let predicates = Predicates::default().columns().map(|(name, _)| name);
    COLUMNS
        .iter()
        .filter(move |c| !predicates.contains(&c.name))
}

/// The two columns a sweep with a per-instance horizon adds, after the regime (as in
/// `records.csv`): each record's horizon and why it stopped there.
pub const HORIZON_COLUMNS: [&str; 2] = ["t_end_s", "stop_reason"];

/// A chunk's horizons, which a sweep with a horizon always has.
fn horizons<'a>(chunk: &Chunk<'a>) -> Result<&'a [crate::explore::run::Horizon]> {
    chunk
        .horizons
        .ok_or_else(|| anyhow::anyhow!("a chunk of a sweep with a horizon has no horizons"))
}

/// A `records.parquet` being written.
pub struct ParquetRecords {
    writer: SerializedFileWriter<BufWriter<File>>,
    path: String,
}

fn column(name: &str, physical: PhysicalType, logical: Option<LogicalType>) -> Result<Arc<Type>> {
    Ok(Arc::new(
        Type::primitive_type_builder(name, physical)
            .with_repetition(Repetition::REQUIRED)
            .with_logical_type(logical)
            .build()?,
    ))
}

/// The file's schema: the columns of `records.csv`, typed.
fn schema(sweep: &Sweep) -> Result<Type> {
    let mut fields = vec![column(
        "index",
        PhysicalType::INT64,
        Some(LogicalType::Integer(IntType {
            bit_width: 64,
            is_signed: false,
        })),
    )?];
    for a in &sweep.axes {
        fields.push(column(&a.param, PhysicalType::DOUBLE, None)?);
    }
    for c in record_columns() {
        fields.push(column(&c.header(), PhysicalType::DOUBLE, None)?);
    }
    for (name, _) in Predicates::default().columns() {
        fields.push(column(name, PhysicalType::BOOLEAN, None)?);
    }
    fields.push(column(
        "regime",
        PhysicalType::BYTE_ARRAY,
        Some(LogicalType::String),
    )?);
    if sweep.horizon.is_some() {
        fields.push(column(HORIZON_COLUMNS[0], PhysicalType::DOUBLE, None)?);
        fields.push(column(
            HORIZON_COLUMNS[1],
            PhysicalType::BYTE_ARRAY,
            Some(LogicalType::String),
        )?);
    }
    Ok(Type::group_type_builder("records")
        .with_fields(fields)
        .build()?)
}

/// The key-value metadata: provenance, axes and units, each as JSON.
fn metadata(sweep: &Sweep, provenance: &Provenance) -> Result<Vec<KeyValue>> {
    let axes: Vec<(&str, &str)> = sweep
        .axes
        .iter()
        .map(|a| (a.param.as_str(), a.unit))
        .collect();
    let units: serde_json::Map<String, serde_json::Value> = record_columns()
        .map(|c| (c.header(), c.unit.into()))
        .collect();
    Ok(vec![
        KeyValue::new("fre.provenance".into(), serde_json::to_string(provenance)?),
        KeyValue::new("fre.axes".into(), serde_json::to_string(&axes)?),
        KeyValue::new("fre.units".into(), serde_json::to_string(&units)?),
    ])
}

impl ParquetRecords {
    /// Creates `path` for the records of `sweep`.
    pub fn create(path: &Path, sweep: &Sweep, provenance: &Provenance) -> Result<Self> {
        let shown = path.display().to_string();
        let file = File::create(path).with_context(|| format!("cannot create {shown}"))?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(false)
            .set_column_dictionary_enabled("regime".into(), true)
            .set_key_value_metadata(Some(metadata(sweep, provenance)?))
            .build();
        let writer = SerializedFileWriter::new(
            BufWriter::new(file),
            Arc::new(schema(sweep)?),
            Arc::new(props),
        )
        .with_context(|| format!("cannot write {shown}"))?;
        Ok(ParquetRecords {
            writer,
            path: shown,
        })
    }

    /// Writes one chunk's rows as a row group.
    pub fn write_chunk(&mut self, sweep: &Sweep, chunk: &Chunk<'_>) -> Result<()> {
        let (records, predicates) = (chunk.records, chunk.predicates);
        let path = self.path.clone();
        let failed = |e: parquet::errors::ParquetError| anyhow::anyhow!("cannot write {path}: {e}");
        let rows: Vec<usize> = (0..records.len()).map(|k| chunk.index(k)).collect();
        let n_axes = sweep.axes.len();
        let columns: Vec<&Column> = record_columns().collect();
        // Each row's axis values, derived once for all the axis columns.
        let points: Vec<Vec<f64>> = rows.iter().map(|&i| sweep.values(i)).collect();
        let n_predicates = Predicates::default().columns().len();
        let mut group = self.writer.next_row_group().map_err(&failed)?;
        let mut k = 0;
        while let Some(mut col) = group.next_column().map_err(&failed)? {
            match col.untyped() {
                ColumnWriter::Int64ColumnWriter(w) => {
                    let index: Vec<i64> = rows.iter().map(|&i| i as i64).collect();
                    w.write_batch(&index, None, None).map_err(&failed)?;
                }
                ColumnWriter::DoubleColumnWriter(w) => {
                    let values: Vec<f64> = if k <= n_axes {
                        points.iter().map(|v| v[k - 1]).collect()
                    } else if k <= n_axes + columns.len() {
                        let c = columns[k - 1 - n_axes];
                        records.iter().map(|r| (c.value)(r)).collect()
                    } else {
                        horizons(chunk)?.iter().map(|h| h.0).collect()
                    };
                    w.write_batch(&values, None, None).map_err(&failed)?;
                }
                ColumnWriter::BoolColumnWriter(w) => {
                    let p = k - 1 - n_axes - columns.len();
                    let values: Vec<bool> = predicates.iter().map(|q| q.columns()[p].1).collect();
                    w.write_batch(&values, None, None).map_err(&failed)?;
                }
                ColumnWriter::ByteArrayColumnWriter(w) => {
                    let values: Vec<ByteArray> = if k == 1 + n_axes + columns.len() + n_predicates {
                        predicates
                            .iter()
                            .map(|q| ByteArray::from(q.regime().name()))
                            .collect()
                    } else {
                        horizons(chunk)?
                            .iter()
                            .map(|h| ByteArray::from(h.1.name()))
                            .collect()
                    };
                    w.write_batch(&values, None, None).map_err(&failed)?;
                }
                _ => unreachable!("the schema has no other column type"),
            }
            col.close().map_err(&failed)?;
            k += 1;
        }
        group.close().map_err(&failed)?;
        Ok(())
    }

    /// Adds `key` = `value` to the file's metadata (a shard's place in its sweep).
    pub fn add_metadata(&mut self, key: &str, value: String) {
        self.writer
            .append_key_value_metadata(KeyValue::new(key.into(), value));
    }

    /// Writes the footer, with the time the records were complete.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path;
        self.writer.append_key_value_metadata(KeyValue::new(
            "fre.finished_utc".into(),
            super::provenance::utc(std::time::SystemTime::now()),
        ));
        self.writer
            .close()
            .with_context(|| format!("cannot write {path}"))?;
        Ok(())
    }
}
