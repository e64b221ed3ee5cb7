//! One record as one JSON line, the form of a sweep's journal chunks and a shard's part: the
//! record itself (exact: f64s round-trip), or, for a sweep with a per-instance horizon, the
//! record with its horizon and stop reason (`{"t_end_s": …, "stop_reason": …, "record": {…}}`).
//! A sweep without a horizon keeps the plain form it always had.

use serde::{Deserialize, Serialize};

use fre_explore::horizon::Horizon;
use fre_explore::horizon::StopReason;
use fre_model::SummaryRecord;

#[derive(Serialize)]
struct WithHorizonRef<'a> {
    t_end_s: f64,
    stop_reason: StopReason,
    record: &'a SummaryRecord,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WithHorizon {
    t_end_s: f64,
    stop_reason: StopReason,
    record: SummaryRecord,
}

/// The JSON line of record `r` (its horizon `h` where the sweep has one), newline included.
pub fn line(r: &SummaryRecord, h: Option<Horizon>) -> serde_json::Result<Vec<u8>> {
    let mut out = match h {
        None => serde_json::to_vec(r)?,
        Some((t_end_s, stop_reason)) => serde_json::to_vec(&WithHorizonRef {
            t_end_s,
            stop_reason,
            record: r,
        })?,
    };
    out.push(b'\n');
    Ok(out)
}

/// The record of one line (without its newline), and its horizon when `with_horizon`.
pub fn parse(
    bytes: &[u8],
    with_horizon: bool,
) -> serde_json::Result<(SummaryRecord, Option<Horizon>)> {
    if with_horizon {
        let w: WithHorizon = serde_json::from_slice(bytes)?;
        Ok((w.record, Some((w.t_end_s, w.stop_reason))))
    } else {
        Ok((serde_json::from_slice(bytes)?, None))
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
