//! One study's identity: everything that changes a record or a product of a sweep, so that a
//! shard set, a merge and a resumed journal never mix two studies.
//!
//! Shard manifests, the journal's header and every journaled chunk carry it (or its hash). A
//! merge or a resume whose identity differs is refused with the field that differs named
//! ([`StudyIdentity::differences`]): the resolved base parameters, the axes, the regime
//! thresholds, the feasible regimes, the condition axes and the robust tolerance, the boundary
//! tolerances, the map's slice, the scenario's name, the precision and backend kind the records
//! were computed on, fre's version and the record's columns.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::fingerprint::{fnv1a_update, FNV_OFFSET};
use super::instances::Instances;
use super::points::PointSet;
use super::sweep::Sweep;
use fre_model::record::COLUMNS;
use fre_model::{Precision, RegimeThresholds};

/// What makes two sweeps the same study (module docs). Serialised into manifests and journals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyIdentity {
    /// fre's version: another version may compute other bits.
    pub fre_version: String,
    /// The scenario's name: it names the products (titles, `summary.json`).
    pub name: String,
    /// `cpu` or `gpu`: the two backends agree only within tolerances, not bit for bit.
    pub backend: String,
    /// `f64` or `f32`.
    pub precision: Precision,
    /// The resolved base parameters (after `extends` and `--set`).
    pub params: Value,
    /// Each axis's parameter and values.
    pub axes: Value,
    /// The regime classifier's thresholds.
    pub regimes: Value,
    /// The regimes that count as feasible.
    pub feasible: Vec<String>,
    /// The condition axes and the robust knee's share tolerance.
    pub conditions: Vec<String>,
    /// The robust answer's share tolerance.
    pub robust_share_tolerance: f64,
    /// The boundary bisection's tolerances as the scenario gives them.
    pub boundary_tolerance: BTreeMap<String, f64>,
    /// The map's slice, as axis indices.
    pub slice: Vec<usize>,
    /// The record's columns, in order.
    pub columns: Vec<String>,
    /// The design decision, resolved (`explore::decision`).
    #[serde(default)]
    pub decision: Value,
    /// The per-instance horizon (`explore::horizon`), or null: with one, every record is of its
    /// own horizon and carries it.
    #[serde(default)]
    pub horizon: Value,
    /// The map's refinement (`explore::refine`), or null (then left out, so that the studies
    /// without one keep the hash they had).
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub refine: Value,
}

impl StudyIdentity {
    /// Whether the study's records carry their horizons (a sweep with `horizon`).
    pub fn has_horizons(&self) -> bool {
        !self.horizon.is_null()
    }

    /// The identity of `sweep` (of the scenario named `name`, with `thresholds` and `slice`) run
    /// in `precision` on the backend of kind `backend` (`cpu` or `gpu`).
    pub fn of(
        name: &str,
        sweep: &Sweep,
        thresholds: &RegimeThresholds,
        slice: &[usize],
        backend: &str,
        precision: Precision,
    ) -> StudyIdentity {
        StudyIdentity {
            fre_version: env!("CARGO_PKG_VERSION").into(),
            name: name.into(),
            backend: backend.into(),
            precision,
            params: json(&sweep.base),
            axes: json(&sweep.axes),
            regimes: json(thresholds),
            feasible: sweep
                .feasible_names()
                .into_iter()
                .map(String::from)
                .collect(),
            conditions: sweep
                .conditions
                .iter()
                .map(|&k| sweep.axes[k].param.clone())
                .collect(),
            robust_share_tolerance: sweep.robust_share_tolerance,
            boundary_tolerance: sweep.boundary_tolerance.clone(),
            slice: slice.to_vec(),
            columns: COLUMNS.iter().map(|c| c.name.to_string()).collect(),
            decision: json(&sweep.decision),
            horizon: json(&sweep.horizon),
            refine: json(&sweep.refine),
        }
    }

    /// The identity of the point list `points` (of the scenario named `name`, with
    /// `thresholds`) run in `precision` on the backend of kind `backend`: as a sweep's, with
    /// `axes` the columns, the number of rows and a fingerprint of every value (bit for bit),
    /// so that a journal or a shard of one table is never taken for another's.
    pub fn of_points(
        name: &str,
        points: &PointSet,
        thresholds: &RegimeThresholds,
        backend: &str,
        precision: Precision,
    ) -> StudyIdentity {
        let values = points.flat_values().iter().fold(FNV_OFFSET, |h, v| {
            fnv1a_update(h, &v.to_bits().to_le_bytes())
        });
        StudyIdentity {
            fre_version: env!("CARGO_PKG_VERSION").into(),
            name: name.into(),
            backend: backend.into(),
            precision,
            params: json(&points.base),
            axes: serde_json::json!({
                "points": {
                    "columns": points.columns,
                    "rows": points.len(),
                    "values_fnv1a": format!("{values:016x}"),
                }
            }),
            regimes: json(thresholds),
            feasible: Vec::new(),
            conditions: Vec::new(),
            robust_share_tolerance: 0.0,
            boundary_tolerance: BTreeMap::new(),
            slice: Vec::new(),
            columns: COLUMNS.iter().map(|c| c.name.to_string()).collect(),
            decision: Value::Null,
            horizon: json(&points.horizon),
            refine: Value::Null,
        }
    }

    /// FNV-1a 64 of the identity as JSON, hex: what a journaled chunk carries.
    pub fn hash(&self) -> String {
        crate::fingerprint::grid_hash(self)
    }

    /// The fields in which `other` differs from `self`, each as "field: this vs other"
    /// (objects named down to the key that differs: `params.kp: 0.8 vs 0.9`). Empty when the
    /// two are the same study.
    pub fn differences(&self, other: &StudyIdentity) -> Vec<String> {
        let (a, b) = (to_object(self), to_object(other));
        let mut out = Vec::new();
        for (key, x) in &a {
            let y = b.get(key).unwrap_or(&Value::Null);
            diff(key, x, y, &mut out);
        }
        out
    }
}

fn to_object(id: &StudyIdentity) -> serde_json::Map<String, Value> {
    match serde_json::to_value(id) {
        Ok(Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    }
}

/// Appends "path: x vs y" for each leaf where `x` and `y` differ; an object is compared key by
/// key, anything else whole.
fn diff(path: &str, x: &Value, y: &Value, out: &mut Vec<String>) {
    if x == y {
        return;
    }
    if let (Value::Object(a), Value::Object(b)) = (x, y) {
        let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
        for k in keys {
            let null = Value::Null;
            diff(
                &format!("{path}.{k}"),
                a.get(k).unwrap_or(&null),
                b.get(k).unwrap_or(&null),
                out,
            );
        }
        return;
    }
    let show = |v: &Value| {
        let s = v.to_string();
        if s.chars().count() > 60 {
            format!("{}…", s.chars().take(57).collect::<String>())
        } else {
            s
        }
    };
    out.push(format!("{path}: {} vs {}", show(x), show(y)));
}

/// `v` as JSON (these types always serialise).
fn json<T: Serialize + ?Sized>(v: &T) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fre_model::Scenario;

    fn identity(overrides: &[&str], precision: Precision) -> StudyIdentity {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let mut s = Scenario::builtin_baseline(&overrides).unwrap();
        s.sweep = Some(serde_json::json!({
            "axes": [{"param": "kp", "values": [0.4, 0.8]}],
            "boundary_tolerance": {"kp": 0.01}
        }));
        let sweep = Sweep::from_scenario(&s).unwrap();
        StudyIdentity::of("t", &sweep, &s.regimes, &[0], "cpu", precision)
    }

    #[test]
    fn the_field_that_differs_is_named_down_to_its_key() {
        let a = identity(&[], Precision::F64);
        assert!(a.differences(&a.clone()).is_empty());
        assert_eq!(a.hash(), a.clone().hash());
        let b = identity(&[], Precision::F32);
        assert_eq!(a.differences(&b), ["precision: \"f64\" vs \"f32\""]);
        assert_ne!(a.hash(), b.hash());
        let c = identity(&["t_end=3"], Precision::F64);
        let d = a.differences(&c);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("params.t_end: "), "{d:?}");
        let mut e = a.clone();
        e.boundary_tolerance.insert("kp".into(), 0.5);
        assert_eq!(a.differences(&e), ["boundary_tolerance.kp: 0.01 vs 0.5"]);
        let mut f = a.clone();
        f.name = "other".into();
        assert_eq!(a.differences(&f), ["name: \"t\" vs \"other\""]);
    }

    #[test]
    fn a_long_value_is_cut_to_sixty_characters_in_a_difference() {
        let text = |n: usize| Value::String("x".repeat(n));
        let mut out = Vec::new();
        // 58 characters and the quotes: 60, shown whole.
        diff("name", &text(58), &text(1), &mut out);
        assert_eq!(out, [format!("name: \"{}\" vs \"x\"", "x".repeat(58))]);
        out.clear();
        // One more: its first 57 characters and an ellipsis.
        diff("name", &text(59), &text(1), &mut out);
        assert_eq!(out, [format!("name: \"{}… vs \"x\"", "x".repeat(56))]);
    }

    #[test]
    fn a_point_list_s_identity_tells_every_value_apart() {
        let s = Scenario::builtin_baseline(&[]).unwrap();
        let names = vec!["kp".to_string(), "kd".to_string()];
        let points = |kd: f64| {
            PointSet::new(
                "p",
                s.params.clone(),
                &names,
                vec![vec![0.8, 0.1], vec![1.0, kd]],
                None,
            )
            .unwrap()
        };
        let id = |p: &PointSet| StudyIdentity::of_points("p", p, &s.regimes, "cpu", Precision::F64);
        let (a, b) = (id(&points(0.2)), id(&points(0.2)));
        assert!(a.differences(&b).is_empty());
        // One value one ulp away is another study, named by its fingerprint.
        let c = id(&points(f64::from_bits(0.2f64.to_bits() + 1)));
        let d = a.differences(&c);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("axes.points.values_fnv1a: "), "{d:?}");
        assert_eq!(a.axes["points"]["rows"], 2);
    }
}
