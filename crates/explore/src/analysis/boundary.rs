//! Regime boundaries: located between neighbouring grid cells of different regime, then refined
//! by bisection, every bracket's midpoint of one iteration evaluated in one batched ensemble.

use serde::Serialize;

/// An interval of one parameter on whose ends a predicate differs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bracket {
    pub lo: f64,
    pub hi: f64,
    /// The predicate's value at `lo` (the value at `hi` is its negation).
    pub at_lo: bool,
}

impl Bracket {
    pub fn width(&self) -> f64 {
        (self.hi - self.lo).abs()
    }

    pub fn mid(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// The most halvings [`bisect_batched`] does: a bracket of any finite width is down to the
/// spacing of f64 well before (2^−1100 of the largest span), so this bounds the work whatever
/// the tolerance.
pub const MAX_BISECTIONS: usize = 1100;

/// Halves every bracket until each is at most `tol` wide, or its midpoint no longer falls
/// strictly inside it (the bracket is as narrow as f64 can make it), or after
/// [`MAX_BISECTIONS`] halvings: it ends for any `tol`, zero, negative and NaN included. `eval`
/// receives (bracket index, midpoint) for every open bracket of one iteration and returns the
/// predicate at each. Returns the number of iterations (batches).
pub fn bisect_batched<E>(
    brackets: &mut [Bracket],
    tol: f64,
    mut eval: impl FnMut(&[(usize, f64)]) -> Result<Vec<bool>, E>,
) -> Result<usize, E> {
    let mut iterations = 0;
    loop {
        let open: Vec<(usize, f64)> = (0..brackets.len())
            .filter(|&i| {
                let b = &brackets[i];
                let (lo, hi) = (b.lo.min(b.hi), b.lo.max(b.hi));
                // NaN tolerance: never narrow enough, so the midpoint test ends it.
                let narrow = b.width() <= tol;
                !narrow && lo < b.mid() && b.mid() < hi
            })
            .map(|i| (i, brackets[i].mid()))
            .collect();
        if open.is_empty() || iterations >= MAX_BISECTIONS {
            return Ok(iterations);
        }
        let results = eval(&open)?;
        for (&(i, m), r) in open.iter().zip(results) {
            let b = &mut brackets[i];
            if r == b.at_lo {
                b.lo = m;
            } else {
                b.hi = m;
            }
        }
        iterations += 1;
    }
}

/// Every place along `values` (increasing) where `flags` changes, from the low end: the
/// bracketing pairs of neighbouring values, each with the flag at its low end.
pub fn transitions(values: &[f64], flags: &[bool]) -> Vec<Bracket> {
    values
        .windows(2)
        .zip(flags.windows(2))
        .filter(|(_, f)| f[0] != f[1])
        .map(|(v, f)| Bracket {
            lo: v[0],
            hi: v[1],
            at_lo: f[0],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_finds_a_synthetic_boundary_in_batches() {
        // Three independent thresholds, refined together.
        let truth = [0.3, 7.77, -2.5];
        let mut brackets = [
            Bracket {
                lo: 0.0,
                hi: 1.0,
                at_lo: false,
            },
            Bracket {
                lo: 5.0,
                hi: 10.0,
                at_lo: false,
            },
            Bracket {
                lo: -5.0,
                hi: 0.0,
                at_lo: false,
            },
        ];
        let mut batches = Vec::new();
        let iterations = bisect_batched(&mut brackets, 1e-6, |open| {
            batches.push(open.len());
            Ok::<_, ()>(open.iter().map(|&(i, x)| x >= truth[i]).collect())
        })
        .unwrap();
        for (b, t) in brackets.iter().zip(truth) {
            assert!(b.lo <= t && t <= b.hi && b.width() <= 1e-6, "{b:?} vs {t}");
        }
        // log2(5/1e-6) ≈ 22.3: the widest bracket needs 23 halvings; each batch evaluates
        // every bracket still open.
        assert_eq!(iterations, 23);
        assert_eq!(batches[0], 3);
    }

    #[test]
    fn bisection_ends_for_a_zero_negative_tiny_or_nan_tolerance() {
        for tol in [0.0, -1.0, 1e-300, 1e-20, f64::NAN] {
            let mut brackets = [Bracket {
                lo: 0.5,
                hi: 20.0,
                at_lo: false,
            }];
            let iterations = bisect_batched(&mut brackets, tol, |open| {
                Ok::<_, ()>(open.iter().map(|&(_, x)| x >= 7.3).collect())
            })
            .unwrap();
            // Down to adjacent f64s around the threshold: about 52 halvings, far below the cap.
            assert!(iterations < 64, "tol {tol}: {iterations} iterations");
            let b = brackets[0];
            assert!(b.lo <= 7.3 && 7.3 <= b.hi, "{b:?}");
            assert!(b.width() <= 2.0 * f64::EPSILON * 7.3, "{b:?}");
        }
    }

    #[test]
    fn transitions_bracket_every_change() {
        let v = [1.0, 2.0, 3.0, 4.0];
        let b = |lo: f64, hi: f64, at_lo: bool| Bracket { lo, hi, at_lo };
        assert_eq!(
            transitions(&v, &[false, false, true, true]),
            vec![b(2.0, 3.0, false)]
        );
        assert_eq!(transitions(&v, &[true, true, true, true]), vec![]);
        assert_eq!(
            transitions(&v, &[true, false, true, false]),
            vec![b(1.0, 2.0, true), b(2.0, 3.0, false), b(3.0, 4.0, true)]
        );
    }

    #[test]
    fn a_refined_boundary_is_the_midpoint_of_its_final_bracket() {
        // The threshold sits at 0.7; the reported boundary is the bracket's midpoint, so it
        // is within half the final width of the truth, not at one end of the bracket.
        let truth = 0.7;
        let mut brackets = [Bracket {
            lo: 0.0,
            hi: 1.0,
            at_lo: false,
        }];
        bisect_batched(&mut brackets, 1e-3, |open| {
            Ok::<_, ()>(open.iter().map(|&(_, x)| x >= truth).collect())
        })
        .unwrap();
        let b = brackets[0];
        assert!(b.width() <= 1e-3);
        assert!((b.mid() - truth).abs() <= 0.5 * b.width() + 1e-15, "{b:?}");
    }
}
