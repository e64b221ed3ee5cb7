//! A points file for `fre eval`: a table whose columns are parameters and whose rows are the
//! points to run (a SALib or pyDOE sample, an optimiser's batch), as CSV (a header line of
//! parameter names, then one line of numbers per point) or Parquet (one numeric column per
//! parameter: doubles, floats or integers, no nulls). Which it is comes from the file's first
//! bytes (Parquet's `PAR1`), not its name. A bad cell is refused naming its column and row
//! (from 0, the records' `index`; for a CSV also its line). The file is read once
//! ([`read_table`]), then checked ([`PointsTable::check`]).

use std::fs::File;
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
    /// The line of the file row 0 is on, for a CSV (rows follow one a line).
    pub first_line: Option<usize>,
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
        let first_line = self.first_line;
        PointSet::new(&shown, base, &self.names, self.rows, horizon).map_err(|e| {
            match (e, first_line) {
                (
                    PointsError::Value {
                        origin,
                        row,
                        column,
                        message,
                    },
                    Some(line),
                ) => anyhow::anyhow!(
                    "{origin}: row {row} (line {}), column `{column}`: {message}",
                    line + row
                ),
                (e, _) => e.into(),
            }
        })
    }
}

/// The raw table of `path` (module docs).
pub fn read_table(path: &Path) -> Result<PointsTable> {
    let shown = path.display();
    let mut magic = [0u8; 4];
    {
        use std::io::Read;
        let mut f = File::open(path).with_context(|| format!("cannot read {shown}"))?;
        let n = f
            .read(&mut magic)
            .with_context(|| format!("cannot read {shown}"))?;
        if n < 4 {
            magic = [0; 4];
        }
    }
    if &magic == b"PAR1" {
        read_parquet(path)
    } else {
        read_csv(path)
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

fn read_csv(path: &Path) -> Result<PointsTable> {
    let shown = path.display().to_string();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("cannot read {shown}"))?;
    let names: Vec<String> = reader
        .headers()
        .with_context(|| format!("{shown}: cannot read the header line"))?
        .iter()
        .map(String::from)
        .collect();
    check_names(&shown, &names)?;
    let mut rows = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.with_context(|| format!("{shown}: row {row} (line {line})"))?;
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
    }
    Ok(PointsTable {
        names,
        rows,
        first_line: Some(2),
    })
}

fn read_parquet(path: &Path) -> Result<PointsTable> {
    let shown = path.display().to_string();
    let file = File::open(path).with_context(|| format!("cannot read {shown}"))?;
    let reader = SerializedFileReader::new(file)
        .with_context(|| format!("{shown}: not a readable Parquet file"))?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    check_names(&shown, &names)?;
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
        first_line: None,
    })
}
