//! A points file for `fre eval`: a table whose columns are parameters and whose rows are the
//! points to run (a SALib or pyDOE sample, an optimiser's batch), as CSV (a header line of
//! parameter names, then one line of numbers per point) or Parquet (one numeric column per
//! parameter: doubles, floats or integers, no nulls). Which it is comes from the file's first
//! bytes (Parquet's `PAR1`), not its name. A bad cell is refused naming its column and row
//! (from 0, the records' `index`; for a CSV also its line in the file). The file is read once,
//! from any readable stream ([`read_table`]), then checked ([`PointsTable::check`]). Parquet
//! of every codec pyarrow and polars write (snappy, zstd, gzip, lz4, brotli) is read, and
//! float16 columns as floats.

use std::path::Path;

use anyhow::{bail, Context, Result};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

use fre_explore::horizon::HorizonSpec;
use fre_explore::points::{PointSet, PointsError};
use fre_model::Params;

/// The columns and rows of a points file, before they are checked as parameters.
pub struct PointsTable {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// The line of the file each row starts on, for a CSV (blank lines and quoted newlines
    /// counted as the file has them).
    pub lines: Option<Vec<u64>>,
}

impl PointsTable {
    /// The table (read from `path`, named so in messages) checked as points on `base`
    /// (`PointSet::new`); a bad value's error gives its CSV line too.
    pub fn check(
        self,
        path: &Path,
        base: Params,
        horizon: Option<HorizonSpec>,
    ) -> Result<PointSet> {
        let shown = path.display().to_string();
        let lines = self.lines;
        PointSet::new(&shown, base, &self.names, self.rows, horizon).map_err(|e| match (e, lines) {
            (
                PointsError::Value {
                    origin,
                    row,
                    column,
                    message,
                },
                Some(lines),
            ) => anyhow::anyhow!(
                "{origin}: row {row} (line {}), column `{column}`: {message}",
                lines[row]
            ),
            (e, _) => e.into(),
        })
    }
}

/// The raw table of `path` (module docs). The file is read once, whole, so that a pipe, a
/// FIFO or standard input (`/dev/stdin`, `<(…)`) is read as a file is: its first bytes tell
/// Parquet from CSV in memory, never by a second open.
pub fn read_table(path: &Path) -> Result<PointsTable> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {shown}"))?;
    if bytes.starts_with(b"PAR1") {
        read_parquet(&shown, bytes)
    } else {
        read_csv(&shown, &bytes)
    }
}

/// Checks a header: an unnamed column is most often a DataFrame's index, written by default.
fn check_names(shown: &str, names: &[String]) -> Result<()> {
    if let Some(k) = names.iter().position(|n| n.trim().is_empty()) {
        bail!(
            "{shown}: column {k} has no name (a DataFrame's index? write it with index=False); \
             each column names a parameter (`fre params` lists them)"
        );
    }
    Ok(())
}

/// The lines of a file's records as an editor counts them, for records met in file order:
/// each call counts only the newlines since the last (a file of a million rows is read once,
/// not once a row).
struct LineCounter<'a> {
    bytes: &'a [u8],
    /// A byte offset and the newlines before it.
    at: usize,
    newlines: usize,
}

impl<'a> LineCounter<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        LineCounter {
            bytes,
            at: 0,
            newlines: 0,
        }
    }

    /// The line (from 1) of the record at `position` (row `row`'s, for a reader that gives
    /// none): the newlines before it, and the blank lines it starts with (the reader's
    /// position of a record is the end of the one before it).
    fn line(&mut self, position: Option<&csv::Position>, row: usize) -> u64 {
        let Some(p) = position else {
            return row as u64 + 2;
        };
        let to = (p.byte() as usize).clamp(self.at, self.bytes.len());
        self.newlines += self.bytes[self.at..to]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.at = to;
        let blank = self.bytes[to..]
            .iter()
            .take_while(|&&b| b == b'\n' || b == b'\r')
            .filter(|&&b| b == b'\n')
            .count();
        (1 + self.newlines + blank) as u64
    }
}

fn read_csv(shown: &str, bytes: &[u8]) -> Result<PointsTable> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let names: Vec<String> = reader
        .headers()
        .with_context(|| format!("{shown}: cannot read the header line"))?
        .iter()
        .map(String::from)
        .collect();
    check_names(shown, &names)?;
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    let mut counter = LineCounter::new(bytes);
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| {
            let line = counter.line(e.position(), row);
            anyhow::anyhow!("{shown}: row {row} (line {line}): {e}")
        })?;
        let line = counter.line(record.position(), row);
        let values = names
            .iter()
            .zip(record.iter())
            .map(|(name, cell)| {
                cell.parse::<f64>().map_err(|_| {
                    anyhow::anyhow!(
                        "{shown}: row {row} (line {line}), column `{name}`: `{cell}` is not a number"
                    )
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(values);
        lines.push(line);
    }
    Ok(PointsTable {
        names,
        rows,
        lines: Some(lines),
    })
}

fn read_parquet(shown: &str, bytes: Vec<u8>) -> Result<PointsTable> {
    let reader = SerializedFileReader::new(bytes::Bytes::from(bytes))
        .with_context(|| format!("{shown}: not a readable Parquet file"))?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    check_names(shown, &names)?;
    let mut rows = Vec::new();
    let iter = reader
        .get_row_iter(None)
        .with_context(|| format!("{shown}: cannot read its rows"))?;
    for (row, r) in iter.enumerate() {
        let r = r.with_context(|| format!("{shown}: row {row}"))?;
        let values = r
            .get_column_iter()
            .map(|(name, field)| {
                let v = match field {
                    Field::Double(v) => *v,
                    Field::Float(v) => *v as f64,
                    Field::Float16(v) => v.to_f64(),
                    Field::Byte(v) => *v as f64,
                    Field::Short(v) => *v as f64,
                    Field::Int(v) => *v as f64,
                    Field::Long(v) => *v as f64,
                    Field::UByte(v) => *v as f64,
                    Field::UShort(v) => *v as f64,
                    Field::UInt(v) => *v as f64,
                    Field::ULong(v) => *v as f64,
                    Field::Null => bail!("{shown}: row {row}, column `{name}`: null (no value)"),
                    other => bail!(
                        "{shown}: row {row}, column `{name}`: `{other}` is not a number (a \
                         parameter column holds numbers)"
                    ),
                };
                Ok(v)
            })
            .collect::<Result<Vec<f64>>>()?;
        rows.push(values);
    }
    Ok(PointsTable {
        names,
        rows,
        lines: None,
    })
}
