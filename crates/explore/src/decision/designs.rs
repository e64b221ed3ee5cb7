//! The designs a decision answers over: the sweep's grid of design axes, then the designs its
//! structures bring beyond the grid (a governor structure with its own gains, as PI's `ki` on
//! a sweep of Kp × Kd: `decision::spec::Structure`).
//!
//! Design `d < grid` is the grid's design `d` (`Sweep::cell_index`); the others follow, each
//! once, in the order the structures first name them. A design every parameter of which lies
//! on the grid (the base's value for a parameter that is no axis) is the grid's design, never a
//! second copy. Cells are indexed the same way: the grid's by grid index, then those of the
//! designs beyond it, design by design, each over the conditions in the sweep's order.

use std::collections::HashMap;

use super::spec::Structure;
use crate::axis::AxisValues;
use crate::sweep::Sweep;
use fre_model::Params;

/// The designs of a decision and where each one's cells are (module docs).
#[derive(Clone, Debug, Default)]
pub struct Designs {
    /// The parameters a design sets: the sweep's design axes, then the parameters only
    /// structures name.
    pub params: Vec<String>,
    /// The grid's designs: indices below it.
    pub grid: usize,
    /// Each design beyond the grid, its values over `params`.
    pub beyond: Vec<Vec<f64>>,
    /// Each structure's designs, ascending, in the spec's order.
    pub members: Vec<Vec<usize>>,
    /// Conditions per design.
    conditions: usize,
    /// The grid's cells (the sweep's length).
    grid_cells: usize,
    /// The design axes' indices in the sweep.
    design_axes: Vec<usize>,
    /// The base's values of the parameters that are no design axis (NaN where unset).
    base_beyond: Vec<f64>,
}

/// A value as a key: −0 and 0 one value.
fn key(v: f64) -> u64 {
    (v + 0.0).to_bits()
}

impl Designs {
    /// The grid's designs and those `structures` bring beyond it.
    pub fn of(sweep: &Sweep, structures: &[Structure]) -> Designs {
        let design_axes = sweep.design_axes();
        let grid = sweep.count_over(&design_axes);
        let mut params: Vec<String> = design_axes
            .iter()
            .map(|&k| sweep.axes[k].param.clone())
            .collect();
        for s in structures {
            for (p, _) in &s.values {
                if !params.contains(p) {
                    params.push(p.clone());
                }
            }
        }
        let fields = sweep.base.numeric_fields();
        let base_beyond: Vec<f64> = params[design_axes.len()..]
            .iter()
            .map(|p| {
                fields
                    .iter()
                    .find(|(n, _)| n == p)
                    .map_or(f64::NAN, |x| x.1)
            })
            .collect();
        let mut set = Designs {
            params,
            grid,
            beyond: Vec::new(),
            members: Vec::new(),
            conditions: sweep.count_over(&sweep.conditions),
            grid_cells: sweep.len(),
            design_axes,
            base_beyond,
        };
        let keys = |v: &[f64]| v.iter().map(|&x| key(x)).collect::<Vec<u64>>();
        let mut index: HashMap<Vec<u64>, usize> = (0..grid)
            .map(|d| (keys(&set.grid_values(sweep, d)), d))
            .collect();
        for s in structures {
            let lists: Vec<Vec<f64>> = set.lists(sweep, s).into_iter().map(|x| x.1).collect();
            let mut members = Vec::new();
            for values in product(&lists) {
                let k = keys(&values);
                let d = match index.get(&k) {
                    Some(&d) => d,
                    None => {
                        let d = grid + set.beyond.len();
                        set.beyond.push(values);
                        index.insert(k, d);
                        d
                    }
                };
                members.push(d);
            }
            members.sort_unstable();
            members.dedup();
            set.members.push(members);
        }
        set
    }

    /// Structure `s`'s values of each parameter of `params`: its list, else the axis's values,
    /// else the base's value.
    pub fn lists(&self, sweep: &Sweep, s: &Structure) -> Vec<(String, Vec<f64>)> {
        self.params
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let list = match s.values.iter().find(|(n, _)| n == p) {
                    Some((_, list)) => list.clone(),
                    None if j < self.design_axes.len() => {
                        sweep.axes[self.design_axes[j]].values.clone()
                    }
                    None => vec![self.base_beyond[j - self.design_axes.len()]],
                };
                (p.clone(), list)
            })
            .collect()
    }

    /// How many designs: the grid's and those beyond it.
    pub fn len(&self) -> usize {
        self.grid + self.beyond.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// How many cells: every design at every condition.
    pub fn cells(&self) -> usize {
        self.grid_cells + self.beyond.len() * self.conditions
    }

    /// The values of the grid's design `d` over `params`.
    fn grid_values(&self, sweep: &Sweep, d: usize) -> Vec<f64> {
        let values = sweep.values(sweep.cell_index(d, 0));
        self.design_axes
            .iter()
            .map(|&k| values[k])
            .chain(self.base_beyond.iter().copied())
            .collect()
    }

    /// The values of design `d` over `params`.
    pub fn values(&self, sweep: &Sweep, d: usize) -> Vec<f64> {
        match d.checked_sub(self.grid) {
            None => self.grid_values(sweep, d),
            Some(b) => self.beyond[b].clone(),
        }
    }

    /// The values of design `d`, named.
    pub fn named(&self, sweep: &Sweep, d: usize) -> AxisValues {
        AxisValues(
            self.params
                .iter()
                .cloned()
                .zip(self.values(sweep, d))
                .collect(),
        )
    }

    /// The cell of design `d` at condition `c`.
    pub fn cell(&self, sweep: &Sweep, d: usize, c: usize) -> usize {
        match d.checked_sub(self.grid) {
            None => sweep.cell_index(d, c),
            Some(b) => self.grid_cells + b * self.conditions + c,
        }
    }

    /// The design and condition of cell `i` beyond the grid (None for a grid cell).
    fn beyond_cell(&self, i: usize) -> Option<(usize, usize)> {
        let j = i.checked_sub(self.grid_cells)?;
        Some((self.grid + j / self.conditions, j % self.conditions))
    }

    /// The parameters of design `values` (over `params`) at condition `c`.
    pub fn point_of(&self, sweep: &Sweep, values: &[f64], c: usize) -> Params {
        let mut p = sweep.point(sweep.cell_index(0, c));
        for (name, &v) in self.params.iter().zip(values) {
            if !v.is_nan() {
                p.set_numeric(name, v)
                    .expect("design values were checked on the base");
            }
        }
        p
    }

    /// The parameters of cell `i`.
    pub fn point(&self, sweep: &Sweep, i: usize) -> Params {
        match self.beyond_cell(i) {
            None => sweep.point(i),
            Some((d, c)) => self.point_of(sweep, &self.values(sweep, d), c),
        }
    }

    /// Cell `i`'s values on the sweep's axes, then on the parameters beyond them
    /// (decision_cells.csv).
    pub fn cell_values(&self, sweep: &Sweep, i: usize) -> Vec<f64> {
        match self.beyond_cell(i) {
            None => sweep
                .values(i)
                .into_iter()
                .chain(self.base_beyond.iter().copied())
                .collect(),
            Some((d, c)) => {
                let mut values = sweep.values(sweep.cell_index(0, c));
                let v = self.values(sweep, d);
                for (j, &k) in self.design_axes.iter().enumerate() {
                    values[k] = v[j];
                }
                values.extend_from_slice(&v[self.design_axes.len()..]);
                values
            }
        }
    }

    /// The parameters beyond the sweep's axes (decision_cells.csv's extra columns).
    pub fn params_beyond_axes(&self) -> &[String] {
        &self.params[self.design_axes.len()..]
    }

    /// `values` over the design axes, completed with the base's values beyond them (an
    /// off-grid candidate of the pattern search).
    pub fn completed(&self, values: &[f64]) -> Vec<f64> {
        values
            .iter()
            .copied()
            .chain(self.base_beyond.iter().copied())
            .collect()
    }
}

/// Every combination of one value from each list, the last list fastest.
fn product(lists: &[Vec<f64>]) -> Vec<Vec<f64>> {
    lists.iter().fold(vec![Vec::new()], |acc, list| {
        acc.iter()
            .flat_map(|head| {
                list.iter().map(move |&v| {
                    let mut h = head.clone();
                    h.push(v);
                    h
                })
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axis::Axis;
    use fre_model::Scenario;

    fn base() -> Params {
        Scenario::builtin_baseline(&[]).unwrap().params
    }

    fn structure(name: &str, values: &[(&str, &[f64])]) -> Structure {
        Structure {
            name: name.into(),
            values: values
                .iter()
                .map(|(p, v)| (p.to_string(), v.to_vec()))
                .collect(),
        }
    }

    /// A sweep of kp × kd over tau0.
    fn sweep() -> Sweep {
        let axis = |param: &str, values: &[f64]| Axis {
            param: param.into(),
            unit: Params::unit_of(param),
            values: values.to_vec(),
        };
        let mut s = Sweep::new(
            base(),
            vec![
                axis("kp", &[0.4, 0.8]),
                axis("kd", &[0.0, 0.2, 0.3]),
                axis("tau0", &[1.0, 2.0]),
            ],
        );
        s.conditions = vec![2];
        s
    }

    #[test]
    fn a_structure_on_the_grid_names_grid_designs_and_one_beyond_brings_its_own() {
        let s = sweep();
        let ki0 = base().ki;
        let set = Designs::of(
            &s,
            &[
                // On the grid: kd 0 (every kp), and ki at the base's value.
                structure("P", &[("kd", &[0.0]), ("ki", &[ki0])]),
                // Beyond it: ki 1, kp off the axis; kd 0 again (the same design once).
                structure(
                    "PI",
                    &[("kp", &[0.1, 0.4]), ("kd", &[-0.0]), ("ki", &[1.0])],
                ),
                structure(
                    "PI again",
                    &[("kp", &[0.4]), ("kd", &[0.0]), ("ki", &[1.0])],
                ),
            ],
        );
        assert_eq!(set.params, ["kp", "kd", "ki"]);
        assert_eq!(set.grid, 6);
        assert_eq!(set.len(), 8);
        // Grid designs with kd = 0: kp 0.4 and 0.8, kd the fastest axis.
        assert_eq!(set.members[0], [0, 3]);
        assert_eq!(set.members[1], [6, 7]);
        assert_eq!(set.members[2], [7]);
        assert_eq!(set.values(&s, 6), [0.1, -0.0, 1.0]);
        assert_eq!(set.values(&s, 3), [0.8, 0.0, ki0]);
        // Cells: the grid's 12, then design 6 at both conditions, then design 7.
        assert_eq!(set.cells(), 12 + 4);
        assert_eq!(set.cell(&s, 7, 1), 15);
        let p = set.point(&s, 15);
        assert_eq!((p.kp, p.kd, p.ki, p.tau0), (0.4, 0.0, 1.0, 2.0));
        assert_eq!(set.cell_values(&s, 15), [0.4, -0.0, 2.0, 1.0]);
        let grid_cell = set.cell(&s, 3, 1);
        assert_eq!(set.point(&s, grid_cell), s.point(grid_cell));
        assert_eq!(set.cell_values(&s, grid_cell), [0.8, 0.0, 2.0, ki0]);
    }
}
