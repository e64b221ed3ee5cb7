//! The effort/accuracy Pareto front (Section 8.4) and its knee.
//!
//! Both objectives are minimised: x = E_ctrl = E_EM and y = ε_ω. A point is dominated when
//! another is no worse in both and strictly better in one. The front is exact (no sampling):
//! sort by (x, y), sweep with the best y so far. Ties: among points with equal x only those at
//! the group's least y survive, and only if that y beats every smaller x; duplicates (equal x
//! and y) dominate none of each other, so every copy stays on the front. Non-finite points are
//! never on it.

use serde::Serialize;

use fre_model::SummaryRecord;

/// A candidate: its two objectives and its index in the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrontPoint {
    pub index: usize,
    /// E_ctrl = E_EM, J.
    pub e_ctrl: f64,
    /// ε_ω, rad/s.
    pub eps_omega: f64,
}

impl FrontPoint {
    /// The objectives of every record that ran to the end, indexed from `first_index`.
    pub fn of_records(records: &[SummaryRecord], first_index: usize) -> Vec<FrontPoint> {
        records
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_ok())
            .map(|(k, r)| FrontPoint {
                index: first_index + k,
                e_ctrl: r.e_em,
                eps_omega: r.eps_omega,
            })
            .collect()
    }
}

/// The non-dominated subset of `points`, sorted by increasing E_ctrl (then ε_ω, then index).
pub fn pareto_front(points: &[FrontPoint]) -> Vec<FrontPoint> {
    let mut sorted: Vec<FrontPoint> = points
        .iter()
        .copied()
        .filter(|p| p.e_ctrl.is_finite() && p.eps_omega.is_finite())
        .collect();
    sorted.sort_by(|a, b| {
        a.e_ctrl
            .total_cmp(&b.e_ctrl)
            .then(a.eps_omega.total_cmp(&b.eps_omega))
            .then(a.index.cmp(&b.index))
    });
    let mut front = Vec::new();
    let mut best_y = f64::INFINITY;
    let mut i = 0;
    while i < sorted.len() {
        let x = sorted[i].e_ctrl;
        let group_end = sorted[i..]
            .iter()
            .position(|p| p.e_ctrl != x)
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
    let (x0, x1) = (first.e_ctrl, last.e_ctrl);
    let (y0, y1) = (last.eps_omega, first.eps_omega);
    if !(x1 > x0 && y1 > y0) {
        return Some(first);
    }
    let norm = |p: &FrontPoint| ((p.e_ctrl - x0) / (x1 - x0), (p.eps_omega - y0) / (y1 - y0));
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pts(xy: &[(f64, f64)]) -> Vec<FrontPoint> {
        xy.iter()
            .enumerate()
            .map(|(index, &(e_ctrl, eps_omega))| FrontPoint {
                index,
                e_ctrl,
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
        let finite = |p: &FrontPoint| p.e_ctrl.is_finite() && p.eps_omega.is_finite();
        points
            .iter()
            .filter(|p| finite(p))
            .filter(|p| {
                !points.iter().any(|q| {
                    finite(q)
                        && q.e_ctrl <= p.e_ctrl
                        && q.eps_omega <= p.eps_omega
                        && (q.e_ctrl < p.e_ctrl || q.eps_omega < p.eps_omega)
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
            (k.e_ctrl - (a * b).sqrt()).abs() < (b - a) / (n - 1) as f64,
            "knee at {}",
            k.e_ctrl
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
