//! A list of points of the design space, each its own instance: a design-of-experiments sample
//! (Latin hypercube, Sobol), an optimiser's batch, any table whose columns are parameters. It
//! runs as a grid does (`explore::run`), chunk by chunk, journaled, sharded, with the same
//! records table; what it lacks is the grid's neighbours, so it has no maps, boundaries or
//! decision, only the records and what follows from each one (its regime, its predicates).
//!
//! Every row is checked before anything runs: each column must name a numeric parameter
//! (`fre params`), once; each value must be a finite number the parameter takes; each row's
//! parameters must validate. The error names the column and the row (from 0, the records'
//! `index`).

use super::horizon::HorizonSpec;
use super::instances::Instances;
use super::limits::memory_limit;
use super::outcome::BYTES_PER_INSTANCE;
use super::run::Chunk;
use super::sweep::DEFAULT_FEASIBLE;
use crate::analysis::pareto::{Effort, FrontPoint, RunningFront};
use fre_model::regime::parse_regimes;
use fre_model::validate::validate;
use fre_model::{Params, Predicates, Regime, Scenario};

/// Why a table of points cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointsError {
    /// The table has no column or no row.
    #[error("{origin}: {message}")]
    Empty {
        /// The table's source, for messages.
        origin: String,
        /// What is missing.
        message: String,
    },
    /// A column is not a parameter fre can set from a number, or is given twice.
    #[error("{origin}: column `{column}`: {message}")]
    Column {
        /// The table's source, for messages.
        origin: String,
        /// The column's name.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// One value is not a number the parameter takes, or its row's point does not validate.
    #[error("{origin}: row {row}, column `{column}`: {message}")]
    Value {
        /// The table's source, for messages.
        origin: String,
        /// The row, from 0 (the records' `index`).
        row: usize,
        /// The column (the parameter that fails, for a row that does not validate).
        column: String,
        /// What is wrong.
        message: String,
    },
    /// The caller was interrupted while the points were checked (`fre_model::interrupt`).
    #[error("{origin}: interrupted while its points were checked")]
    Interrupted {
        /// The table's source, for messages.
        origin: String,
    },
    /// The points' bookkeeping would not fit the memory a study may use.
    #[error("{origin}: {message}")]
    TooLarge {
        /// The table's source, for messages.
        origin: String,
        /// What is wrong.
        message: String,
    },
}

/// One parameter column of a point list.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PointColumn {
    /// The parameter, by its scenario name.
    pub param: String,
    /// Its unit ("" for none).
    pub unit: &'static str,
}

/// A checked list of points (module docs): the base parameters and, per row, the values of the
/// columns that replace them.
#[derive(Clone, Debug)]
pub struct PointSet {
    /// The parameters every point starts from.
    pub base: Params,
    /// The columns, in the table's order.
    pub columns: Vec<PointColumn>,
    /// Row-major values: row `i`'s are `values[i * columns.len()..][..columns.len()]`.
    values: Vec<f64>,
    /// The per-instance horizon, when the points run by one (a scenario's `sweep.horizon`).
    pub horizon: Option<HorizonSpec>,
}

impl PointSet {
    /// The points of the table whose columns are `names` and whose rows are `rows` (each one
    /// value per column), on `base`, from `origin` (a file's name, for messages). Every row
    /// is checked (module docs).
    pub fn new(
        origin: &str,
        base: Params,
        names: &[String],
        rows: Vec<Vec<f64>>,
        horizon: Option<HorizonSpec>,
    ) -> Result<PointSet, PointsError> {
        let n = names.len();
        let flat_len = rows.len().saturating_mul(n);
        let mut values = Vec::new();
        values
            .try_reserve_exact(flat_len)
            .map_err(|_| PointsError::TooLarge {
                origin: origin.into(),
                message: format!("{} rows of {n} columns do not fit in memory", rows.len()),
            })?;
        for (row, r) in rows.into_iter().enumerate() {
            if r.len() != n {
                return Err(PointsError::Value {
                    origin: origin.into(),
                    row,
                    column: names.get(r.len()).cloned().unwrap_or_default(),
                    message: format!("has {} values for {n} columns", r.len()),
                });
            }
            values.extend(r);
        }
        Self::from_flat(origin, base, names, values, horizon)
    }

    /// As [`new`](Self::new), from row-major `values` (`names.len()` per row).
    pub fn from_flat(
        origin: &str,
        base: Params,
        names: &[String],
        values: Vec<f64>,
        horizon: Option<HorizonSpec>,
    ) -> Result<PointSet, PointsError> {
        let empty = |message: &str| PointsError::Empty {
            origin: origin.into(),
            message: message.into(),
        };
        if names.is_empty() {
            return Err(empty(
                "no parameter column: each column names a parameter (`fre params` lists them)",
            ));
        }
        let mut columns: Vec<PointColumn> = Vec::with_capacity(names.len());
        for name in names {
            let column_err = |message: String| PointsError::Column {
                origin: origin.into(),
                column: name.clone(),
                message,
            };
            if columns.iter().any(|c| &c.param == name) {
                return Err(column_err("given twice".into()));
            }
            // The base's own value probes that the name is a numeric parameter.
            let mut probe = base.clone();
            let numeric = base
                .numeric_fields()
                .into_iter()
                .find(|(n, _)| n == name)
                .map(|(_, v)| v);
            let known = match numeric {
                Some(v) => probe.set_numeric(name, v),
                None => probe.set_numeric(name, 1.0),
            };
            if let Err(m) = known {
                return Err(column_err(format!(
                    "{m}: each column names a numeric parameter (`fre params` lists them)"
                )));
            }
            if horizon.is_some() && name == "t_end" {
                return Err(column_err(
                    "the points run by the scenario's per-instance horizon, which replaces t_end: \
                     drop the column, or the horizon"
                        .into(),
                ));
            }
            columns.push(PointColumn {
                param: name.clone(),
                unit: Params::unit_of(name),
            });
        }
        if !values.len().is_multiple_of(columns.len()) {
            return Err(empty("the values do not fill whole rows"));
        }
        let set = PointSet {
            base,
            columns,
            values,
            horizon,
        };
        if set.is_empty() {
            return Err(empty("no row: the table has its header only"));
        }
        if let Some(why) = memory_limit().exceeded_by(set.len() as f64 * BYTES_PER_INSTANCE as f64)
        {
            return Err(PointsError::TooLarge {
                origin: origin.into(),
                message: format!(
                    "{} points; a run keeps {BYTES_PER_INSTANCE} bytes per point, {why}",
                    set.len()
                ),
            });
        }
        for row in 0..set.len() {
            // Millions of points take seconds to check: an interrupted caller stops here too.
            if fre_model::interrupt::requested_at(row) {
                return Err(PointsError::Interrupted {
                    origin: origin.into(),
                });
            }
            set.checked_point(row)
                .map_err(|(column, message)| PointsError::Value {
                    origin: origin.into(),
                    row,
                    column,
                    message,
                })?;
        }
        Ok(set)
    }

    /// Row `row`'s parameters, validated, or the column that fails and why.
    fn checked_point(&self, row: usize) -> Result<Params, (String, String)> {
        let p = self.with_row(row)?;
        validate(&p).map_err(|e| (self.culprit(&e.field), e.to_string()))?;
        if let Some(h) = &self.horizon {
            h.check(&p)
                .map_err(|e| (self.culprit("dt"), e.to_string()))?;
        }
        Ok(p)
    }

    /// The column to name for a check that failed on `field`: the field itself where the
    /// points set it, else the columns they set (a check relating fields, such as the steps
    /// of `t_end`/`dt` or the Euler stability of `dt` against `inertia`, fails on a field the
    /// row may not hold), else the field (it is the base's).
    fn culprit(&self, field: &str) -> String {
        if self.columns.iter().any(|c| c.param == field) || self.columns.is_empty() {
            return field.to_string();
        }
        let set: Vec<&str> = self.columns.iter().map(|c| c.param.as_str()).collect();
        format!("{} (with the base's {field})", set.join(", "))
    }

    /// The base with row `row`'s values set, or the column whose value it cannot take.
    fn with_row(&self, row: usize) -> Result<Params, (String, String)> {
        let mut p = self.base.clone();
        for (c, &v) in self.columns.iter().zip(self.row(row)) {
            if !v.is_finite() {
                return Err((c.param.clone(), format!("{v} is not a finite number")));
            }
            p.set_numeric(&c.param, v)
                .map_err(|m| (c.param.clone(), m))?;
        }
        Ok(p)
    }

    /// Row `i`'s values, one per column.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// The row-major values, for an identity's fingerprint.
    pub fn flat_values(&self) -> &[f64] {
        &self.values
    }
}

impl Instances for PointSet {
    fn len(&self) -> usize {
        self.values.len() / self.columns.len()
    }

    fn varied(&self) -> Vec<(&str, &'static str)> {
        self.columns
            .iter()
            .map(|c| (c.param.as_str(), c.unit))
            .collect()
    }

    fn values(&self, i: usize) -> Vec<f64> {
        self.row(i).to_vec()
    }

    fn point(&self, i: usize) -> Params {
        self.with_row(i)
            .expect("every row was checked when the set was made")
    }

    fn horizon(&self) -> Option<&HorizonSpec> {
        self.horizon.as_ref()
    }
}

/// The horizon and the feasible regimes that a scenario's `sweep` section gives a point list
/// run on it (none, and steady, without one), each checked as the sweep checks it; `t_end_varied`
/// when a column of the points sets `t_end` (then a horizon is refused). Err names the field.
pub fn point_settings(
    scenario: &Scenario,
    t_end_varied: bool,
) -> Result<(Option<HorizonSpec>, Vec<Regime>), String> {
    let field = |name: &str| {
        scenario
            .sweep
            .as_ref()
            .and_then(|s| s.get(name))
            .filter(|v| !v.is_null())
    };
    let origin = &scenario.origin;
    let horizon = field("horizon")
        .map(|v| HorizonSpec::parse(v, scenario.params.dt, t_end_varied))
        .transpose()
        .map_err(|m| format!("{origin}: sweep: {m}"))?;
    let feasible = match field("feasible") {
        None => DEFAULT_FEASIBLE.to_vec(),
        Some(v) => {
            let names: Vec<String> = serde_json::from_value(v.clone())
                .map_err(|e| format!("{origin}: sweep.feasible: {e}"))?;
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            parse_regimes(&names).map_err(|m| format!("{origin}: sweep.feasible: {m}"))?
        }
    };
    Ok((horizon, feasible))
}

/// What a run of points keeps as its records stream by (module docs: no grid, so no maps): each
/// one's regime, how many landed in each, and the Pareto front of (effort, ε_ω) over the feasible
/// ones ([`Instances::effort`]).
#[derive(Clone, Debug)]
pub struct PointsOutcome {
    /// The regimes that count as feasible (the scenario's `sweep.feasible`, else steady).
    pub feasible: Vec<Regime>,
    /// Instances per regime, in `Regime::ALL`'s order.
    pub counts: [usize; Regime::ALL.len()],
    /// Each instance's regime, in index order.
    pub regimes: Vec<Regime>,
    /// What the front's effort is.
    pub effort: Effort,
    front: RunningFront,
}

impl PointsOutcome {
    /// An empty outcome counting `feasible` as designs that work, its front by `effort`.
    pub fn new(feasible: Vec<Regime>, effort: Effort) -> Self {
        PointsOutcome {
            feasible,
            effort,
            counts: [0; Regime::ALL.len()],
            regimes: Vec::new(),
            front: RunningFront::default(),
        }
    }

    /// Adds one chunk's records.
    pub fn add(&mut self, chunk: &Chunk<'_>) {
        let regimes: Vec<Regime> = chunk.predicates.iter().map(Predicates::regime).collect();
        for r in &regimes {
            let k = Regime::ALL
                .iter()
                .position(|x| x == r)
                .expect("every regime is listed");
            self.counts[k] += 1;
        }
        let feasible: Vec<FrontPoint> = FrontPoint::of_records(chunk.records, 0, self.effort)
            .into_iter()
            .filter(|q| self.feasible.contains(&regimes[q.index]))
            .map(|q| FrontPoint {
                index: chunk.index(q.index),
                ..q
            })
            .collect();
        self.front.add(&feasible);
        self.regimes.extend(regimes);
    }

    /// The instances counted.
    pub fn len(&self) -> usize {
        self.counts.iter().sum()
    }

    /// Whether none was counted.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// How many landed in a feasible regime.
    pub fn feasible_count(&self) -> usize {
        Regime::ALL
            .iter()
            .zip(self.counts)
            .filter(|(r, _)| self.feasible.contains(r))
            .map(|(_, n)| n)
            .sum()
    }

    /// The front over the feasible instances, by increasing effort.
    pub fn front(&self) -> &[FrontPoint] {
        self.front.front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fre_model::Scenario;

    fn base() -> Params {
        Scenario::builtin_baseline(&[]).unwrap().params
    }

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn each_row_is_the_base_with_its_columns_set() {
        let set = PointSet::new(
            "t",
            base(),
            &names(&["kp", "t_source"]),
            vec![vec![0.5, 400.0], vec![1.5, 600.0]],
            None,
        )
        .unwrap();
        assert_eq!(set.len(), 2);
        let p = set.point(1);
        assert_eq!((p.kp, p.t_source, p.kd), (1.5, 600.0, base().kd));
        assert_eq!(set.values(0), vec![0.5, 400.0]);
        assert_eq!(
            set.varied(),
            vec![("kp", Params::unit_of("kp")), ("t_source", "°C")]
        );
    }

    #[test]
    fn bad_tables_are_refused_naming_the_column_and_the_row() {
        let err = |n: &[&str], rows: Vec<Vec<f64>>| {
            PointSet::new("pts.csv", base(), &names(n), rows, None)
                .unwrap_err()
                .to_string()
        };
        let e = err(&["kq"], vec![vec![1.0]]);
        assert!(
            e.contains("column `kq`") && e.contains("not a numeric parameter"),
            "{e}"
        );
        let e = err(&["kp", "kp"], vec![vec![1.0, 1.0]]);
        assert!(e.contains("column `kp`: given twice"), "{e}");
        let e = err(&["kp", "kd"], vec![vec![1.0, 0.1], vec![1.0, f64::NAN]]);
        assert!(e.contains("row 1, column `kd`") && e.contains("NaN"), "{e}");
        let e = err(&["n_chambers"], vec![vec![2.0], vec![2.5]]);
        assert!(
            e.contains("row 1, column `n_chambers`") && e.contains("whole"),
            "{e}"
        );
        // A row whose point does not validate names the parameter that fails.
        let e = err(&["kp", "dt"], vec![vec![1.0, 0.001], vec![1.0, 50.0]]);
        assert!(e.contains("row 1, column `dt`"), "{e}");
        let e = err(&["kp"], vec![]);
        assert!(e.contains("no row"), "{e}");
        let e = err(&[], vec![vec![]]);
        assert!(e.contains("no parameter column"), "{e}");
        // A t_end column is a point's own horizon, unless a per-instance horizon replaces it.
        let horizon = HorizonSpec {
            until: "settled",
            min_s: 1.0,
            max_s: 2.0,
        };
        let names = names(&["kp", "t_end"]);
        let rows = || vec![vec![1.0, 4.0]];
        assert!(PointSet::new("p", base(), &names, rows(), None).is_ok());
        let e = PointSet::new("p", base(), &names, rows(), Some(horizon.clone())).unwrap_err();
        assert!(
            e.to_string().contains("column `t_end`: the points run by"),
            "{e}"
        );
        // Without a t_end column a horizon is taken.
        let kp = PointSet::new("p", base(), &names[..1], vec![vec![1.0]], Some(horizon)).unwrap();
        assert_eq!(Instances::horizon(&kp).map(|h| h.max_s), Some(2.0));
    }

    #[test]
    fn a_scenario_s_sweep_section_gives_the_points_their_horizon_and_feasible_regimes() {
        let mut scenario = Scenario::builtin_baseline(&[]).unwrap();
        assert_eq!(
            point_settings(&scenario, false).unwrap(),
            (None, DEFAULT_FEASIBLE.to_vec())
        );
        scenario.sweep = Some(serde_json::json!({
            "axes": [],
            "horizon": {"until": "settled", "min_s": 2.0, "max_s": 8.0},
            "feasible": ["steady", "transient"],
        }));
        let (horizon, feasible) = point_settings(&scenario, false).unwrap();
        let h = horizon.unwrap();
        assert_eq!((h.until, h.min_s, h.max_s), ("settled", 2.0, 8.0));
        assert_eq!(feasible, vec![Regime::Steady, Regime::Transient]);
        // A column setting t_end would fight the horizon; a bad regime is named.
        let e = point_settings(&scenario, true).unwrap_err();
        assert!(e.contains("sweep: horizon"), "{e}");
        scenario.sweep = Some(serde_json::json!({"feasible": ["steady", "wobbly"]}));
        let e = point_settings(&scenario, false).unwrap_err();
        assert!(e.contains("sweep.feasible") && e.contains("wobbly"), "{e}");
    }

    #[test]
    fn the_outcome_counts_regimes_and_keeps_the_feasible_front_by_index() {
        use crate::horizon::HorizonCost;
        use fre_model::SummaryRecord;
        let rec = |e_em: f64, eps_omega: f64| SummaryRecord {
            e_em,
            eps_omega,
            ..SummaryRecord::default()
        };
        let records = [rec(1.0, 3.0), rec(2.0, 2.0), rec(0.5, 0.5), rec(3.0, 1.0)];
        // No predicate holds: steady.
        let steady = Predicates::default();
        let stalled = Predicates {
            stalled: true,
            ..Predicates::default()
        };
        let predicates = [steady, steady, stalled, steady];
        assert_eq!(
            predicates.map(|p| p.regime())[..3],
            [Regime::Steady, Regime::Steady, Regime::Stall]
        );
        let params = vec![base(); 4];
        let indices = [10, 11, 12, 13];
        let mut outcome = PointsOutcome::new(vec![Regime::Steady], Effort::Energy);
        assert!(outcome.is_empty() && outcome.front().is_empty());
        outcome.add(&Chunk {
            start: 10,
            indices: Some(&indices),
            params: &params,
            records: &records,
            predicates: &predicates,
            horizons: None,
            cost: HorizonCost::default(),
            continued: None,
        });
        assert_eq!(outcome.len(), 4);
        assert!(!outcome.is_empty());
        assert_eq!(outcome.feasible_count(), 3);
        let k = |r: Regime| Regime::ALL.iter().position(|x| *x == r).unwrap();
        assert_eq!(
            (
                outcome.counts[k(Regime::Steady)],
                outcome.counts[k(Regime::Stall)]
            ),
            (3, 1)
        );
        assert_eq!(outcome.regimes, predicates.map(|p| p.regime()).to_vec());
        // The stalled point dominates every other but is not feasible: the front is the three
        // steady ones, by their own indices.
        let front: Vec<usize> = outcome.front().iter().map(|q| q.index).collect();
        assert_eq!(front, vec![10, 11, 13]);
    }
}
