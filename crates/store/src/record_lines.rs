//! One record as one JSON line, the form of a sweep's journal chunks and a shard's part: the
//! record's stored columns by name, in the order and under the names of `records.csv` and
//! `records.parquet` (`model::record::stored_columns`: every column of the record but the
//! derived ones; exact, f64s round-trip, a non-finite value as a string), or, for a sweep with
//! a per-instance horizon, that record with its horizon and stop reason
//! (`{"t_end_s": …, "stop_reason": …, "record": {…}}`).

use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};
use serde_json::{Map, Value};

use fre_explore::horizon::Horizon;
use fre_explore::horizon::StopReason;
use fre_model::record::stored_columns;
use fre_model::SummaryRecord;

#[derive(Serialize)]
struct WithHorizonRef<'a> {
    t_end_s: f64,
    stop_reason: StopReason,
    record: Stored<'a>,
}

/// A record as its stored columns, by name, in the records' column order: serialised straight
/// from the record, without building a map.
struct Stored<'a>(&'a SummaryRecord);

impl Serialize for Stored<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(None)?;
        for c in stored_columns() {
            map.serialize_entry(c.name, &value((c.value)(self.0)))?;
        }
        map.end()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WithHorizon {
    t_end_s: f64,
    stop_reason: StopReason,
    record: Map<String, Value>,
}

/// A stored value as JSON: the number (exact: shortest round-trip), or, for a value JSON has
/// no number for, the string `"NaN"`, `"inf"` or `"-inf"` (a non-finite run's record).
fn value(x: f64) -> Value {
    match serde_json::Number::from_f64(x) {
        Some(n) => Value::Number(n),
        None if x.is_nan() => Value::from("NaN"),
        None if x > 0.0 => Value::from("inf"),
        None => Value::from("-inf"),
    }
}

/// The inverse of [`value`].
fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => match s.as_str() {
            "NaN" => Some(f64::NAN),
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            _ => None,
        },
        _ => None,
    }
}

/// The record of a map of stored columns: every stored column, each once, and nothing else.
fn record_of(map: &Map<String, Value>) -> Result<SummaryRecord, String> {
    let values = stored_columns()
        .map(|c| match map.get(c.name) {
            Some(v) => number(v).ok_or_else(|| format!("column `{}` is not a number: {v}", c.name)),
            None => Err(format!("no column `{}`", c.name)),
        })
        .collect::<Result<Vec<f64>, String>>()?;
    // Every stored column is there and a map's keys are distinct: any other key is one more.
    if map.len() != values.len() {
        let extra = map
            .keys()
            .find(|k| stored_columns().all(|c| c.name != k.as_str()))
            .expect("a key beyond the stored columns");
        return Err(format!("unknown column `{extra}`"));
    }
    SummaryRecord::from_stored(&values).ok_or_else(|| "not a whole record".to_string())
}

/// The JSON line of record `r` (its horizon `h` where the sweep has one), newline included.
pub fn line(r: &SummaryRecord, h: Option<Horizon>) -> serde_json::Result<Vec<u8>> {
    let record = Stored(r);
    let mut out = match h {
        None => serde_json::to_vec(&record)?,
        Some((t_end_s, stop_reason)) => serde_json::to_vec(&WithHorizonRef {
            t_end_s,
            stop_reason,
            record,
        })?,
    };
    out.push(b'\n');
    Ok(out)
}

/// The record of one line (without its newline), and its horizon when `with_horizon`; Err
/// says what is wrong with the line (a line of fre before the records were stored by column
/// reads as "no column …").
pub fn parse(bytes: &[u8], with_horizon: bool) -> Result<(SummaryRecord, Option<Horizon>), String> {
    let json = |e: serde_json::Error| e.to_string();
    if with_horizon {
        let w: WithHorizon = serde_json::from_slice(bytes).map_err(json)?;
        Ok((record_of(&w.record)?, Some((w.t_end_s, w.stop_reason))))
    } else {
        let map: Map<String, Value> = serde_json::from_slice(bytes).map_err(json)?;
        Ok((record_of(&map)?, None))
    }
}

/// Splits parsed lines into the records and, where any line has one, their horizons.
pub fn split(
    lines: Vec<(SummaryRecord, Option<Horizon>)>,
) -> (Vec<SummaryRecord>, Option<Vec<Horizon>>) {
    let with = lines.first().is_some_and(|l| l.1.is_some());
    let horizons = with.then(|| {
        lines
            .iter()
            .map(|l| l.1.expect("every line has one"))
            .collect()
    });
    (lines.into_iter().map(|l| l.0).collect(), horizons)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record with every stored column distinct, some of them not finite.
    fn record() -> SummaryRecord {
        let mut r = SummaryRecord::default();
        for (k, c) in stored_columns().enumerate().skip(2) {
            (c.set.unwrap())(&mut r, 0.1 + k as f64 / 7.0);
        }
        r.steps_run = 4000;
        r.status = fre_model::RunStatus::NonFinite { step: 3999 };
        (r.e_th, r.omega_min, r.omega_max) = (f64::NAN, f64::INFINITY, f64::NEG_INFINITY);
        r
    }

    fn same_bits(a: &SummaryRecord, b: &SummaryRecord) -> bool {
        stored_columns().all(|c| (c.value)(a).to_bits() == (c.value)(b).to_bits())
    }

    /// Record `r` as a map of its stored columns, to edit.
    fn columns_of(r: &SummaryRecord) -> Map<String, Value> {
        match serde_json::to_value(Stored(r)).unwrap() {
            Value::Object(map) => map,
            other => panic!("not a map: {other}"),
        }
    }

    #[test]
    fn a_record_comes_back_bit_for_bit_with_or_without_its_horizon() {
        let r = record();
        for h in [None, Some((12.5, StopReason::Settled))] {
            let bytes = line(&r, h).unwrap();
            assert!(bytes.ends_with(b"\n"));
            let (back, back_h) = parse(&bytes[..bytes.len() - 1], h.is_some()).unwrap();
            assert!(same_bits(&r, &back), "{}", String::from_utf8_lossy(&bytes));
            assert_eq!(back.status, r.status);
            assert_eq!(back_h, h);
        }
        // The columns by name, in the records' order.
        let text = String::from_utf8(line(&r, None).unwrap()).unwrap();
        assert!(text.starts_with("{\"non_finite\":1.0,\"steps_run\":4000.0,\"e_th\":\"NaN\""));
    }

    #[test]
    fn parsed_lines_split_into_their_records_and_horizons() {
        let (a, mut b) = (record(), record());
        b.e_em = 2.5;
        let h = [(10.0, StopReason::Settled), (20.0, StopReason::Horizon)];
        let (records, horizons) = split(vec![(a.clone(), Some(h[0])), (b.clone(), Some(h[1]))]);
        assert_eq!(records.len(), 2);
        assert!(same_bits(&records[0], &a) && same_bits(&records[1], &b));
        assert_eq!(horizons, Some(h.to_vec()));
        let (records, horizons) = split(vec![(b.clone(), None)]);
        assert_eq!((records.len(), records[0].e_em, horizons), (1, 2.5, None));
    }

    #[test]
    fn a_line_that_is_not_a_whole_record_is_refused_naming_why() {
        let r = record();
        let mut map = columns_of(&r);
        map.remove("e_em");
        let text = serde_json::to_vec(&map).unwrap();
        assert_eq!(parse(&text, false).unwrap_err(), "no column `e_em`");
        let mut map = columns_of(&r);
        map.insert("e_em_window".into(), Value::from(1.0));
        let text = serde_json::to_vec(&map).unwrap();
        assert_eq!(
            parse(&text, false).unwrap_err(),
            "unknown column `e_em_window`"
        );
        let mut map = columns_of(&r);
        map.insert("e_em".into(), Value::from("lots"));
        let text = serde_json::to_vec(&map).unwrap();
        assert!(parse(&text, false)
            .unwrap_err()
            .contains("`e_em` is not a number"));
        // A line of the record's own serde form (how fre stored records before) is refused.
        let old = serde_json::to_vec(&SummaryRecord::default()).unwrap();
        assert!(parse(&old, false).is_err());
    }
}
