//! The columns of a sweep's records table, listed once: `records.csv`, `records.parquet` and a
//! shard's Parquet part hold exactly these, in this order, under these names. The index; each
//! swept parameter; every column of the record (`model::record::COLUMNS`) but those whose
//! name a predicate takes (the record's 0/1 `non_finite` is the `non_finite` predicate: one
//! fact, one column); the predicates; the regime; and, for a sweep with a per-instance
//! horizon, each record's horizon and why it stopped there.

use fre_explore::instances::Instances;
use fre_explore::run::Chunk;
use fre_model::columns::Column;
use fre_model::params::param_spec;
use fre_model::record::COLUMNS;
use fre_model::Predicates;
use fre_model::SummaryRecord;

/// What a column holds, as a typed file stores it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// A grid index (u64).
    Index,
    Number,
    /// A predicate (0/1 in CSV).
    Flag,
    Text,
}

/// Where a column's values come from.
#[derive(Clone, Copy, Debug)]
pub enum Source {
    Index,
    /// The value of the `k`th varied parameter (`Instances::varied`: a grid's axis, a point
    /// list's column).
    Param(usize),
    Record(&'static Column<SummaryRecord>),
    /// Predicate `k` of `Predicates::columns`.
    Predicate(usize),
    Regime,
    /// The record's horizon, s, and its stop reason (a sweep with `horizon`).
    Horizon,
    StopReason,
}

/// One column of the records table.
#[derive(Clone, Debug)]
pub struct RecordsColumn {
    pub name: String,
    pub kind: ColumnKind,
    pub source: Source,
    /// Its unit ("" for none).
    pub unit: &'static str,
    /// Whether a number column's values are all whole (a count of steps, a chamber count):
    /// Python's Arrow records hold it as an integer. The records files keep every number a
    /// float64, as a shard's parts and the journal read them back.
    pub whole: bool,
}

/// One value of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldValue<'a> {
    Index(u64),
    Number(f64),
    Flag(bool),
    Text(&'a str),
}

/// The columns of the records of `instances` (a sweep's grid, a point list), in order (module
/// docs).
pub fn records_columns(instances: &(impl Instances + ?Sized)) -> Vec<RecordsColumn> {
    let col = |name: String, kind, source, unit| RecordsColumn {
        name,
        kind,
        source,
        unit,
        whole: false,
    };
    let predicates = Predicates::default().columns().map(|(name, _)| name);
    let mut out = vec![col("index".into(), ColumnKind::Index, Source::Index, "")];
    out.extend(
        instances
            .varied()
            .into_iter()
            .enumerate()
            .map(|(k, (name, unit))| RecordsColumn {
                whole: param_spec(name).is_some_and(|s| s.bound.is_whole()),
                ..col(name.into(), ColumnKind::Number, Source::Param(k), unit)
            }),
    );
    out.extend(
        COLUMNS
            .iter()
            .filter(|c| !predicates.contains(&c.name))
            .map(|c| RecordsColumn {
                whole: c.whole,
                ..col(c.header(), ColumnKind::Number, Source::Record(c), c.unit)
            }),
    );
    out.extend(
        predicates
            .iter()
            .enumerate()
            .map(|(k, name)| col(name.to_string(), ColumnKind::Flag, Source::Predicate(k), "")),
    );
    out.push(col("regime".into(), ColumnKind::Text, Source::Regime, ""));
    if instances.horizon().is_some() {
        out.push(col(
            "t_end_s".into(),
            ColumnKind::Number,
            Source::Horizon,
            "s",
        ));
        out.push(col(
            "stop_reason".into(),
            ColumnKind::Text,
            Source::StopReason,
            "",
        ));
    }
    out
}

impl RecordsColumn {
    /// Its value in row `k` of `chunk`, whose varied parameters' values are `values`.
    pub fn cell<'a>(&self, chunk: &Chunk<'a>, k: usize, values: &[f64]) -> FieldValue<'a> {
        let horizon = || {
            chunk
                .horizons
                .expect("a sweep with a horizon gives every chunk its horizons")[k]
        };
        match self.source {
            Source::Index => FieldValue::Index(chunk.index(k) as u64),
            Source::Param(a) => FieldValue::Number(values[a]),
            Source::Record(c) => FieldValue::Number((c.value)(&chunk.records[k])),
            Source::Predicate(p) => FieldValue::Flag(chunk.predicates[k].columns()[p].1),
            Source::Regime => FieldValue::Text(chunk.predicates[k].regime().name()),
            Source::Horizon => FieldValue::Number(horizon().0),
            Source::StopReason => FieldValue::Text(horizon().1.name()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fre_explore::axis::Axis;
    use fre_explore::horizon::HorizonSpec;
    use fre_explore::sweep::Sweep;
    use fre_model::Scenario;

    #[test]
    fn every_column_name_is_written_once() {
        let base = Scenario::builtin_baseline(&[]).unwrap().params;
        let axis = Axis {
            param: "kp".into(),
            unit: "",
            values: vec![0.5, 1.0],
        };
        let mut sweep = Sweep::new(base, vec![axis]);
        sweep.horizon = Some(HorizonSpec {
            until: "settled",
            min_s: 1.0,
            max_s: 2.0,
        });
        let cols = records_columns(&sweep);
        let mut names: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names.iter().filter(|n| **n == "non_finite").count(), 1);
        assert_eq!(names[..2], ["index", "kp"]);
        assert_eq!(
            names[names.len() - 3..],
            ["regime", "t_end_s", "stop_reason"]
        );
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a column name repeats");
    }
}
