//! `records.parquet`: the rows of `records.csv` as typed Parquet columns, streamed one row group
//! per chunk of the sweep, so memory stays bounded by the chunk. The columns are
//! `records_layout`'s, as in the CSV, typed: the index (u64), numbers (f64), the predicates
//! (booleans) and the texts (the regime and the stop reason: strings, the regime
//! dictionary-encoded). The file's key-value metadata carries the provenance (fre version,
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

use crate::provenance::Provenance;
use crate::records_layout::{records_columns, ColumnKind, FieldValue, Source};
use fre_explore::instances::Instances;
use fre_explore::run::Chunk;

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

/// The file's schema: `records_layout`'s columns, typed.
fn schema(instances: &(impl Instances + ?Sized)) -> Result<Type> {
    let fields = records_columns(instances)
        .iter()
        .map(|c| match c.kind {
            ColumnKind::Index => column(
                &c.name,
                PhysicalType::INT64,
                Some(LogicalType::Integer(IntType {
                    bit_width: 64,
                    is_signed: false,
                })),
            ),
            ColumnKind::Number => column(&c.name, PhysicalType::DOUBLE, None),
            ColumnKind::Flag => column(&c.name, PhysicalType::BOOLEAN, None),
            ColumnKind::Text => {
                column(&c.name, PhysicalType::BYTE_ARRAY, Some(LogicalType::String))
            }
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Type::group_type_builder("records")
        .with_fields(fields)
        .build()?)
}

/// The key-value metadata: provenance, the varied parameters (under `fre.axes`, a grid's axes or
/// a point list's columns) and units, each as JSON.
fn metadata(
    instances: &(impl Instances + ?Sized),
    provenance: &Provenance,
) -> Result<Vec<KeyValue>> {
    let axes = instances.varied();
    let units: serde_json::Map<String, serde_json::Value> = records_columns(instances)
        .into_iter()
        .filter(|c| matches!(c.source, Source::Record(_)))
        .map(|c| (c.name, c.unit.into()))
        .collect();
    Ok(vec![
        KeyValue::new("fre.provenance".into(), serde_json::to_string(provenance)?),
        KeyValue::new("fre.axes".into(), serde_json::to_string(&axes)?),
        KeyValue::new("fre.units".into(), serde_json::to_string(&units)?),
    ])
}

impl ParquetRecords {
    /// Creates `path` for the records of `instances`.
    pub fn create(
        path: &Path,
        instances: &(impl Instances + ?Sized),
        provenance: &Provenance,
    ) -> Result<Self> {
        let shown = path.display().to_string();
        let file = File::create(path).with_context(|| format!("cannot create {shown}"))?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(false)
            .set_column_dictionary_enabled("regime".into(), true)
            .set_key_value_metadata(Some(metadata(instances, provenance)?))
            .build();
        let writer = SerializedFileWriter::new(
            BufWriter::new(file),
            Arc::new(schema(instances)?),
            Arc::new(props),
        )
        .with_context(|| format!("cannot write {shown}"))?;
        Ok(ParquetRecords {
            writer,
            path: shown,
        })
    }

    /// Writes one chunk's rows as a row group.
    pub fn write_chunk(
        &mut self,
        instances: &(impl Instances + ?Sized),
        chunk: &Chunk<'_>,
    ) -> Result<()> {
        let path = self.path.clone();
        let failed = |e: parquet::errors::ParquetError| anyhow::anyhow!("cannot write {path}: {e}");
        let rows = 0..chunk.records.len();
        // Each row's varied values, derived once for all the parameter columns.
        let values: Vec<Vec<f64>> = rows
            .clone()
            .map(|k| instances.values(chunk.index(k)))
            .collect();
        let columns = records_columns(instances);
        let mut group = self.writer.next_row_group().map_err(&failed)?;
        for c in &columns {
            let mut col = group
                .next_column()
                .map_err(&failed)?
                .expect("the schema has a column for each of the layout's");
            let cells: Vec<FieldValue> =
                rows.clone().map(|k| c.cell(chunk, k, &values[k])).collect();
            match (col.untyped(), c.kind) {
                (ColumnWriter::Int64ColumnWriter(w), ColumnKind::Index) => {
                    let v: Vec<i64> = cells
                        .iter()
                        .map(|x| match x {
                            FieldValue::Index(i) => *i as i64,
                            _ => unreachable!("an index column"),
                        })
                        .collect();
                    w.write_batch(&v, None, None).map_err(&failed)?;
                }
                (ColumnWriter::DoubleColumnWriter(w), ColumnKind::Number) => {
                    let v: Vec<f64> = cells
                        .iter()
                        .map(|x| match x {
                            FieldValue::Number(v) => *v,
                            _ => unreachable!("a number column"),
                        })
                        .collect();
                    w.write_batch(&v, None, None).map_err(&failed)?;
                }
                (ColumnWriter::BoolColumnWriter(w), ColumnKind::Flag) => {
                    let v: Vec<bool> = cells
                        .iter()
                        .map(|x| matches!(x, FieldValue::Flag(true)))
                        .collect();
                    w.write_batch(&v, None, None).map_err(&failed)?;
                }
                (ColumnWriter::ByteArrayColumnWriter(w), ColumnKind::Text) => {
                    let v: Vec<ByteArray> = cells
                        .iter()
                        .map(|x| match x {
                            FieldValue::Text(t) => ByteArray::from(*t),
                            _ => unreachable!("a text column"),
                        })
                        .collect();
                    w.write_batch(&v, None, None).map_err(&failed)?;
                }
                _ => unreachable!("the schema types each column by its kind"),
            }
            col.close().map_err(&failed)?;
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
            crate::provenance::utc(std::time::SystemTime::now()),
        ));
        self.writer
            .close()
            .with_context(|| format!("cannot write {path}"))?;
        Ok(())
    }
}
