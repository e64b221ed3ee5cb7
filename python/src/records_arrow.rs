//! The records of a run as Arrow record batches, one a chunk, in `store::records_layout`'s
//! columns (the records files' columns, typed as `records.parquet` types them: the index
//! u64, numbers f64, predicates booleans, the regime and stop reason strings; each field's unit
//! in its metadata, and a record column's name in the record), handed to Python through the Arrow C stream interface
//! (`__arrow_c_stream__`), which pyarrow imports without copying a buffer.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, RecordBatchIterator,
    StringArray, UInt64Array,
};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

use fre::explore::instances::Instances;
use fre::explore::run::Chunk;
use fre::store::records_layout::{records_columns, ColumnKind, FieldValue, RecordsColumn, Source};

/// A records table being filled, chunk by chunk.
pub struct RecordsTable {
    columns: Vec<RecordsColumn>,
    schema: SchemaRef,
    batches: Vec<RecordBatch>,
}

/// Err, naming the sizes, when the table of all the records of `instances` would not fit in
/// the memory a study may use (`explore::limits`): checked before anything runs, so that a
/// too large ensemble is an error, never an allocation abort.
pub fn check_fits(instances: &(impl Instances + ?Sized)) -> anyhow::Result<()> {
    check_fits_rows(instances.len(), records_columns(instances).len())
}

/// `check_fits` of `rows` records of `columns` columns.
pub fn check_fits_rows(rows: usize, columns: usize) -> anyhow::Result<()> {
    // Eight bytes a cell, and a text column's offsets and a few characters.
    let bytes = rows as f64 * (columns as f64 * 8.0 + 32.0);
    match fre::explore::limits::memory_limit().exceeded_by(bytes) {
        None => Ok(()),
        Some(why) => anyhow::bail!(
            "{rows} instances' records of {columns} columns would take {why}: run it with \
             `fre sweep` or `fre eval`, which stream their records to disk, and read the files"
        ),
    }
}

impl RecordsTable {
    /// An empty table of the records of `instances`.
    pub fn new(instances: &(impl Instances + ?Sized)) -> Self {
        let columns = records_columns(instances);
        let fields: Vec<Field> = columns
            .iter()
            .map(|c| {
                let t = match c.kind {
                    ColumnKind::Index => DataType::UInt64,
                    ColumnKind::Number if c.whole => DataType::Int64,
                    ColumnKind::Number => DataType::Float64,
                    ColumnKind::Flag => DataType::Boolean,
                    ColumnKind::Text => DataType::Utf8,
                };
                let mut metadata = HashMap::from([("unit".to_string(), c.unit.to_string())]);
                // A record column's name in the record (`e_th_w0` of `e_th_window`), for
                // matching the record's own form (`summary.json` of `fre run`).
                if let Source::Record(col) = c.source {
                    metadata.insert("column".into(), col.name.into());
                }
                Field::new(&c.name, t, false).with_metadata(metadata)
            })
            .collect();
        RecordsTable {
            columns,
            schema: Arc::new(Schema::new(fields)),
            batches: Vec::new(),
        }
    }

    /// Appends one chunk's rows as a record batch.
    pub fn push(
        &mut self,
        instances: &(impl Instances + ?Sized),
        chunk: &Chunk<'_>,
    ) -> anyhow::Result<()> {
        let rows = 0..chunk.records.len();
        let values: Vec<Vec<f64>> = rows
            .clone()
            .map(|k| instances.values(chunk.index(k)))
            .collect();
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter()
            .map(|c| {
                let cells = rows.clone().map(|k| c.cell(chunk, k, &values[k]));
                let array: ArrayRef = match c.kind {
                    ColumnKind::Index => {
                        Arc::new(UInt64Array::from_iter_values(cells.map(|x| match x {
                            FieldValue::Index(i) => i,
                            _ => unreachable!("an index column"),
                        })))
                    }
                    // A whole number (a step count, a chamber count) is exact in both.
                    ColumnKind::Number if c.whole => {
                        Arc::new(Int64Array::from_iter_values(cells.map(|x| match x {
                            FieldValue::Number(v) => v as i64,
                            _ => unreachable!("a number column"),
                        })))
                    }
                    ColumnKind::Number => {
                        Arc::new(Float64Array::from_iter_values(cells.map(|x| match x {
                            FieldValue::Number(v) => v,
                            _ => unreachable!("a number column"),
                        })))
                    }
                    ColumnKind::Flag => Arc::new(BooleanArray::from(
                        cells
                            .map(|x| matches!(x, FieldValue::Flag(true)))
                            .collect::<Vec<bool>>(),
                    )),
                    ColumnKind::Text => {
                        Arc::new(StringArray::from_iter_values(cells.map(|x| match x {
                            FieldValue::Text(t) => t,
                            _ => unreachable!("a text column"),
                        })))
                    }
                };
                array
            })
            .collect();
        self.batches
            .push(RecordBatch::try_new(self.schema.clone(), arrays)?);
        Ok(())
    }

    /// The finished table, as a stream Python can import, its schema carrying `provenance`
    /// (where the records came from: `crate::provenance`).
    pub fn finish(self, provenance: HashMap<String, String>) -> RecordStream {
        let schema = Arc::new(self.schema.as_ref().clone().with_metadata(provenance));
        let batches: Vec<RecordBatch> = self
            .batches
            .into_iter()
            .map(|b| b.with_schema(schema.clone()))
            .collect::<Result<_, _>>()
            .expect("the same fields");
        let reader = RecordBatchIterator::new(batches.into_iter().map(Ok::<_, ArrowError>), schema);
        RecordStream {
            stream: Mutex::new(Some(FFI_ArrowArrayStream::new(Box::new(reader)))),
        }
    }
}

/// An Arrow C stream of records, consumed once by `pyarrow.table(stream)` (or any reader of
/// the Arrow PyCapsule interface).
#[pyclass(module = "fre._fre")]
pub struct RecordStream {
    // A Python object may be reached from several threads; the stream is taken under the lock.
    stream: Mutex<Option<FFI_ArrowArrayStream>>,
}

#[pymethods]
impl RecordStream {
    /// The Arrow PyCapsule interface: the stream, once; the requested schema is ignored (the
    /// records have one).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let stream = self
            .stream
            .lock()
            .map_err(|_| PyRuntimeError::new_err("fre: the record stream's lock is poisoned"))?
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("fre: this record stream was consumed"))?;
        // The capsule holds the stream; pyarrow moves it out (leaving it released), and a
        // stream never imported is released when the capsule is dropped.
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }
}
