//! The effort/accuracy Pareto front (Section 8.4) and its knee.
//!
//! Both objectives are minimised: x = the control effort ([`Effort`]: E_ctrl = E_EM where every
//! record ran the same horizon, the settled window's mean EM power P_ctrl where they did not)
//! and y = ε_ω. A point is dominated when
//! another is no worse in both and strictly better in one. The front is exact (no sampling):
//! sort by (x, y), sweep with the best y so far. Ties: among points with equal x only those at
//! the group's least y survive, and only if that y beats every smaller x; duplicates (equal x
//! and y) dominate none of each other, so every copy stays on the front. Non-finite points are
//! never on it.

use serde::Serialize;

use fre_model::SummaryRecord;

/// What the front's x measures. Energy counts the horizon a record ran (E_EM over [0, T]), so
/// records of different horizons compare by power: a study whose horizons differ (a
/// per-instance `sweep.horizon` until settled, an axis or a points column over `t_end`:
/// `instances::effort_of`) ranks by P_ctrl, the mean EM power over the record's settled
/// window [5T/8, T] (`p_em_w2`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, fre_model::Variants)]
#[serde(rename_all = "snake_case")]
pub enum Effort {
    /// E_ctrl = E_EM, J: the paper's (Section 8.4), for records of one horizon.
    Energy,
    /// P_ctrl = `p_em_w2`, W: for records of different horizons.
    Power,
}

impl Effort {
    /// Energy where every record runs one horizon, power where they may differ.
    pub fn for_horizons(one_horizon: bool) -> Self {
        if one_horizon {
            Effort::Energy
        } else {
            Effort::Power
        }
    }

    /// The effort of a record.
    pub fn of(self, r: &SummaryRecord) -> f64 {
        match self {
            Effort::Energy => r.e_em,
            Effort::Power => r.p_em_w2,
        }
    }

    /// The record column it is (`e_em` or `p_em_w2`): what a table of records shows first.
    pub fn record_column(self) -> &'static str {
        match self {
            Effort::Energy => "e_em",
            Effort::Power => "p_em_w2",
        }
    }

    /// Its name in files' keys: `e_ctrl` or `p_ctrl` (`mean_e_ctrl`, `knee_e_ctrl_J`, …).
    pub fn key(self) -> &'static str {
        match self {
            Effort::Energy => "e_ctrl",
            Effort::Power => "p_ctrl",
        }
    }

    /// Its unit: J or W.
    pub fn unit(self) -> &'static str {
        match self {
            Effort::Energy => "J",
            Effort::Power => "W",
        }
    }

    /// Its symbol in text and on plots: E_ctrl or P_ctrl.
    pub fn symbol(self) -> &'static str {
        match self {
            Effort::Energy => "E_ctrl",
            Effort::Power => "P_ctrl",
        }
    }

    /// What it is, for an axis: "E_ctrl = E_EM" or "P_ctrl = mean EM power over [5T/8, T]".
    pub fn definition(self) -> &'static str {
        match self {
            Effort::Energy => "E_ctrl = E_EM",
            Effort::Power => "P_ctrl = mean EM power over [5T/8, T]",
        }
    }

    /// Its column in CSV files: `e_ctrl_J` or `p_ctrl_W`.
    pub fn column(self) -> String {
        format!("{}_{}", self.key(), self.unit())
    }

    /// An axis label: "E_ctrl (J)" or "P_ctrl (W)".
    pub fn label(self) -> String {
        format!("{} ({})", self.symbol(), self.unit())
    }

    /// `json` with every object key that names the energy (`e_ctrl` in it) renamed to name
    /// this effort: the one rule by which a power study's summary names its effort.
    pub fn rename_keys(self, json: &mut serde_json::Value) {
        if self == Effort::Energy {
            return;
        }
        match json {
            serde_json::Value::Object(map) => {
                let entries = std::mem::take(map);
                for (k, mut v) in entries {
                    self.rename_keys(&mut v);
                    map.insert(k.replace(Effort::Energy.key(), self.key()), v);
                }
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(|v| self.rename_keys(v)),
            _ => {}
        }
    }
}

/// A candidate: its two objectives and its index in the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrontPoint {
    pub index: usize,
    /// The control effort ([`Effort`]): E_ctrl, J, or P_ctrl, W. Written as `e_ctrl`, renamed
    /// by [`Effort::rename_keys`] in a power study.
    #[serde(rename = "e_ctrl")]
    pub effort: f64,
    /// ε_ω, rad/s.
    pub eps_omega: f64,
}

impl FrontPoint {
    /// The objectives of every record that ran to the end, indexed from `first_index`.
    pub fn of_records(
        records: &[SummaryRecord],
        first_index: usize,
        effort: Effort,
    ) -> Vec<FrontPoint> {
        records
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_ok())
            .map(|(k, r)| FrontPoint {
                index: first_index + k,
                effort: effort.of(r),
                eps_omega: r.eps_omega,
            })
            .collect()
    }
}

/// The non-dominated subset of `points`, sorted by increasing effort (then ε_ω, then index).
pub fn pareto_front(points: &[FrontPoint]) -> Vec<FrontPoint> {
    let mut sorted: Vec<FrontPoint> = points
        .iter()
        .copied()
        .filter(|p| p.effort.is_finite() && p.eps_omega.is_finite())
        .collect();
    sorted.sort_by(|a, b| {
        a.effort
            .total_cmp(&b.effort)
            .then(a.eps_omega.total_cmp(&b.eps_omega))
            .then(a.index.cmp(&b.index))
    });
    let mut front = Vec::new();
    let mut best_y = f64::INFINITY;
    let mut i = 0;
    while i < sorted.len() {
        let x = sorted[i].effort;
        let group_end = sorted[i..]
            .iter()
            .position(|p| p.effort != x)
            .map_or(sorted.len(), |k| i + k);
        let y = sorted[i].eps_omega;
        if y < best_y {
            front.extend(sorted[i..group_end].iter().take_while(|p| p.eps_omega == y));
            best_y = y;
        }
        i = group_end;
    }
    front
}

/// A front kept up to date over a sweep that arrives chunk by chunk:
/// front(A ∪ B) = front(front(A) ∪ B), so memory stays bounded by the front.
#[derive(Clone, Debug, Default)]
pub struct RunningFront {
    front: Vec<FrontPoint>,
}

impl RunningFront {
    pub fn add(&mut self, chunk: &[FrontPoint]) {
        let mut all = std::mem::take(&mut self.front);
        all.extend_from_slice(chunk);
        self.front = pareto_front(&all);
    }

    pub fn front(&self) -> &[FrontPoint] {
        &self.front
    }
}

/// The knee of a front sorted by E_ctrl: the point farthest from the chord between the front's
/// two ends, with both objectives normalised to [0, 1] by the front's own ranges (so that the
/// units of energy and speed do not decide the knee). A front of fewer than three distinct
/// points has no interior: its knee is its first point (the least effort).
pub fn knee(front: &[FrontPoint]) -> Option<FrontPoint> {
    let first = *front.first()?;
    let last = *front.last()?;
    let (x0, x1) = (first.effort, last.effort);
    let (y0, y1) = (last.eps_omega, first.eps_omega);
    if !(x1 > x0 && y1 > y0) {
        return Some(first);
    }
    let norm = |p: &FrontPoint| ((p.effort - x0) / (x1 - x0), (p.eps_omega - y0) / (y1 - y0));
    // The chord runs from (0, 1) to (1, 0): distance ∝ 1 − X − Y for points below it.
    let mut best = first;
    let mut best_d = f64::NEG_INFINITY;
    for p in front {
        let (x, y) = norm(p);
        let d = (1.0 - x - y) / std::f64::consts::SQRT_2;
        if d > best_d {
            best_d = d;
            best = *p;
        }
    }
    Some(best)
}

/// The fewest points a front must have for its knee to mean anything.
pub const KNEE_MIN_POINTS: usize = 4;
/// How far from the chord (in the front's normalised units, where a sharp L gives 0.707) the
/// knee must stand to be distinct.
pub const KNEE_MARGIN: f64 = 0.1;

/// Two points whose distances from the chord differ by less than this tie (the rounding of the
/// normalisation, not a difference a designer could see).
pub const KNEE_TIE: f64 = 1e-9;

/// A knee with its standing: whether it is distinct, how far it stands out, and every point
/// that ties with it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KneeVerdict {
    /// The front's points farthest from its chord (more than one when they tie).
    pub farthest: Vec<FrontPoint>,
    /// Their normalised distance from the chord (0 for a front of one or two points).
    pub distance: f64,
    /// At least [`KNEE_MIN_POINTS`] points, one farthest point, standing at least
    /// [`KNEE_MARGIN`] from the chord.
    pub distinct: bool,
    /// Why not, when it is not: "no distinct knee: …".
    pub reason: Option<String>,
}

/// The verdict on the knee of `front` (sorted by E_ctrl, as `pareto_front` gives it).
pub fn knee_verdict(front: &[FrontPoint]) -> Option<KneeVerdict> {
    let first = *front.first()?;
    let last = *front.last()?;
    let (x0, x1) = (first.effort, last.effort);
    let (y0, y1) = (last.eps_omega, first.eps_omega);
    let distances: Vec<f64> = if x1 > x0 && y1 > y0 {
        front
            .iter()
            .map(|p| {
                let (x, y) = ((p.effort - x0) / (x1 - x0), (p.eps_omega - y0) / (y1 - y0));
                (1.0 - x - y) / std::f64::consts::SQRT_2
            })
            .collect()
    } else {
        vec![0.0; front.len()]
    };
    let best = distances.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let farthest: Vec<FrontPoint> = front
        .iter()
        .zip(&distances)
        .filter(|(_, &d)| d >= best - KNEE_TIE)
        .map(|(p, _)| *p)
        .collect();
    let reason = if front.len() < KNEE_MIN_POINTS {
        Some(format!(
            "no distinct knee: the front has {} point{} (a knee needs {KNEE_MIN_POINTS})",
            front.len(),
            if front.len() == 1 { "" } else { "s" }
        ))
    } else if best < KNEE_MARGIN {
        Some(format!(
            "no distinct knee: no point stands {KNEE_MARGIN} from the front's chord (the \
             farthest {best:.3}, in the front's normalised units)"
        ))
    } else if farthest.len() > 1 {
        Some(format!(
            "no distinct knee: {} points tie as the farthest from the chord",
            farthest.len()
        ))
    } else {
        None
    };
    Some(KneeVerdict {
        farthest,
        distance: best.max(0.0),
        distinct: reason.is_none(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(index: usize, e: f64, w: f64) -> FrontPoint {
        FrontPoint {
            index,
            effort: e,
            eps_omega: w,
        }
    }

    #[test]
    fn a_sharp_front_has_a_distinct_knee_a_flat_or_short_one_does_not() {
        let l = [
            pt(0, 0.0, 1.0),
            pt(1, 0.1, 0.1),
            pt(2, 0.5, 0.05),
            pt(3, 1.0, 0.0),
        ];
        let v = knee_verdict(&l).unwrap();
        assert!(v.distinct, "{v:?}");
        assert_eq!(v.farthest, vec![l[1]]);
        // Nearly straight: every point within 0.05 of the chord.
        let flat = [
            pt(0, 0.0, 1.0),
            pt(1, 0.3, 0.68),
            pt(2, 0.6, 0.38),
            pt(3, 1.0, 0.0),
        ];
        let v = knee_verdict(&flat).unwrap();
        assert!(!v.distinct && v.reason.unwrap().contains("no distinct knee"));
        let short = [pt(0, 0.0, 1.0), pt(1, 0.1, 0.1), pt(2, 1.0, 0.0)];
        assert!(!knee_verdict(&short).unwrap().distinct);
        // Two points tie as the farthest: both named, not distinct.
        let tie = [
            pt(0, 0.0, 1.0),
            pt(1, 0.1, 0.3),
            pt(2, 0.3, 0.1),
            pt(3, 1.0, 0.0),
        ];
        let v = knee_verdict(&tie).unwrap();
        assert_eq!(v.farthest.len(), 2);
        assert!(!v.distinct);
        assert!(knee_verdict(&[]).is_none());
        // No spread on one objective (repeated designs, or equal ε_ω): no chord to stand off,
        // distance 0, never NaN.
        for degenerate in [
            [pt(0, 1.0, 0.5); 4],
            [
                pt(0, 0.0, 0.5),
                pt(1, 0.2, 0.5),
                pt(2, 0.6, 0.5),
                pt(3, 1.0, 0.5),
            ],
            [
                pt(0, 1.0, 0.9),
                pt(1, 1.0, 0.5),
                pt(2, 1.0, 0.2),
                pt(3, 1.0, 0.0),
            ],
        ] {
            let v = knee_verdict(&degenerate).unwrap();
            assert_eq!(v.distance, 0.0, "{degenerate:?}");
            assert_eq!(v.farthest.len(), 4, "every point ties at 0: {degenerate:?}");
            assert!(!v.distinct);
        }
    }

    #[test]
    fn each_effort_is_a_record_column_of_its_unit_and_names_its_keys() {
        for effort in Effort::VARIANTS {
            let column = fre_model::record::COLUMNS
                .iter()
                .find(|c| c.name == effort.record_column())
                .expect("a record column");
            assert_eq!(column.unit, effort.unit(), "{effort:?}");
            let r = SummaryRecord {
                e_em: 1.0,
                p_em_w2: 2.0,
                ..SummaryRecord::default()
            };
            assert_eq!(effort.of(&r), (column.value)(&r));
        }
        let mut json = serde_json::json!({
            "knee": {"e_ctrl": 1.0, "values": {"kp": 0.6}},
            "scores": [{"mean_e_ctrl": 2.0, "share": 1.0}],
            "e_em": 3.0,
        });
        let kept = json.clone();
        Effort::Energy.rename_keys(&mut json);
        assert_eq!(json, kept);
        Effort::Power.rename_keys(&mut json);
        assert_eq!(
            json,
            serde_json::json!({
                "knee": {"p_ctrl": 1.0, "values": {"kp": 0.6}},
                "scores": [{"mean_p_ctrl": 2.0, "share": 1.0}],
                "e_em": 3.0,
            })
        );
        // The key order is kept (summaries are read by people).
        let order: Vec<&String> = json["knee"].as_object().unwrap().keys().collect();
        assert_eq!(order, ["p_ctrl", "values"]);
    }
    use proptest::prelude::*;

    fn pts(xy: &[(f64, f64)]) -> Vec<FrontPoint> {
        xy.iter()
            .enumerate()
            .map(|(index, &(e_ctrl, eps_omega))| FrontPoint {
                index,
                effort: e_ctrl,
                eps_omega,
            })
            .collect()
    }

    fn indices(front: &[FrontPoint]) -> Vec<usize> {
        let mut v: Vec<usize> = front.iter().map(|p| p.index).collect();
        v.sort();
        v
    }

    /// The definition, checked pairwise: O(n²), for comparison.
    fn brute_force(points: &[FrontPoint]) -> Vec<usize> {
        let finite = |p: &FrontPoint| p.effort.is_finite() && p.eps_omega.is_finite();
        points
            .iter()
            .filter(|p| finite(p))
            .filter(|p| {
                !points.iter().any(|q| {
                    finite(q)
                        && q.effort <= p.effort
                        && q.eps_omega <= p.eps_omega
                        && (q.effort < p.effort || q.eps_omega < p.eps_omega)
                })
            })
            .map(|p| p.index)
            .collect()
    }

    #[test]
    fn known_fronts() {
        // A dominated point, a tie in x (only the lower y survives), a tie in y (only the
        // smaller x survives), and a duplicate pair (both stay).
        let p = pts(&[
            (1.0, 5.0),
            (2.0, 3.0),
            (2.0, 4.0),
            (3.0, 3.0),
            (4.0, 1.0),
            (4.0, 1.0),
            (5.0, 5.0),
        ]);
        assert_eq!(indices(&pareto_front(&p)), vec![0, 1, 4, 5]);
        // A single point is its own front.
        assert_eq!(indices(&pareto_front(&pts(&[(7.0, 7.0)]))), vec![0]);
        // All points on a strictly decreasing curve are on the front.
        let all = pts(&[(1.0, 4.0), (2.0, 3.0), (3.0, 2.0), (4.0, 1.0)]);
        assert_eq!(indices(&pareto_front(&all)), vec![0, 1, 2, 3]);
        // Non-finite points are never on it.
        let nan = pts(&[(f64::NAN, 0.0), (1.0, 1.0), (0.5, f64::INFINITY)]);
        assert_eq!(indices(&pareto_front(&nan)), vec![1]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn running_front_equals_the_front_of_everything() {
        let all = pts(&[
            (3.0, 1.0),
            (1.0, 3.0),
            (2.0, 2.0),
            (2.5, 2.5),
            (0.5, 9.0),
            (4.0, 0.5),
        ]);
        let mut running = RunningFront::default();
        for chunk in all.chunks(2) {
            running.add(chunk);
        }
        assert_eq!(indices(running.front()), indices(&pareto_front(&all)));
    }

    #[test]
    fn knee_of_a_hyperbola_is_at_the_geometric_mean() {
        // On y = 1/x for x in [a, b], with both axes normalised to the front's ranges, the
        // distance to the chord is largest where x = √(ab).
        let (a, b) = (0.5f64, 8.0f64);
        let n = 4001;
        let p = pts(&(0..n)
            .map(|i| {
                let x = a + (b - a) * i as f64 / (n - 1) as f64;
                (x, 1.0 / x)
            })
            .collect::<Vec<_>>());
        let front = pareto_front(&p);
        assert_eq!(front.len(), n);
        let k = knee(&front).unwrap();
        assert!(
            (k.effort - (a * b).sqrt()).abs() < (b - a) / (n - 1) as f64,
            "knee at {}",
            k.effort
        );
        // Fewer than three distinct points: the least-effort one.
        assert_eq!(knee(&pts(&[(1.0, 2.0), (2.0, 1.0)])).unwrap().index, 0);
        assert!(knee(&[]).is_none());
    }

    proptest! {
        #[test]
        fn front_matches_the_definition(xy in prop::collection::vec((0u8..12, 0u8..12), 0..60)) {
            // Small integer coordinates make ties and duplicates common.
            let p = pts(&xy.iter().map(|&(x, y)| (x as f64, y as f64)).collect::<Vec<_>>());
            let mut expected = brute_force(&p);
            expected.sort();
            prop_assert_eq!(indices(&pareto_front(&p)), expected);
        }
    }
}
