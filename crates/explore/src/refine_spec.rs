//! A sweep's `refine` section (`{"levels": L, "min_level": M}`) and the finest grid it
//! refines to, apart from the refinement itself (`refine`), which runs on the sweep: the sweep
//! reads this section, the refinement reads the sweep.

use serde::{Deserialize, Serialize};

use super::axis::{tidy, Axis};

/// The most levels a map may be refined by: 2^8 = 256 fine steps per coarse step.
pub const MAX_LEVELS: u32 = 8;

/// A sweep's `refine` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RefineSpec {
    /// Levels below the coarse grid, 1..=[`MAX_LEVELS`].
    pub levels: u32,
    /// Every cell is split down to this level (0..=levels) whatever its corners say.
    pub min_level: u32,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an object {\"levels\": L, \"min_level\": M}"
)]
struct RefineFile {
    levels: u32,
    #[serde(default)]
    min_level: u32,
}

impl RefineSpec {
    /// The `refine` section `value`; Err names the field.
    pub fn parse(value: &serde_json::Value) -> Result<Self, String> {
        let f: RefineFile =
            serde_path_to_error::deserialize(value.clone()).map_err(|e| {
                match e.path().to_string().as_str() {
                    "." => format!("refine: {}", e.inner()),
                    path => format!("refine.{path}: {}", e.inner()),
                }
            })?;
        if !(1..=MAX_LEVELS).contains(&f.levels) {
            return Err(format!(
                "refine.levels: {} must lie in 1..={MAX_LEVELS} (each level halves the cells)",
                f.levels
            ));
        }
        if f.min_level > f.levels {
            return Err(format!(
                "refine.min_level: {} is above levels = {} (it is the level every cell is split \
                 down to)",
                f.min_level, f.levels
            ));
        }
        Ok(RefineSpec {
            levels: f.levels,
            min_level: f.min_level,
        })
    }
}

/// The values of `axis` with `2^levels − 1` evenly spaced values inserted between each pair of
/// neighbours (the coarse values kept exactly).
pub fn fine_axis(axis: &Axis, levels: u32) -> Axis {
    let step = 1usize << levels;
    let v = &axis.values;
    let mut values = Vec::with_capacity((v.len() - 1) * step + 1);
    for w in v.windows(2) {
        for t in 0..step {
            values.push(tidy(w[0] + (w[1] - w[0]) * t as f64 / step as f64));
        }
    }
    values.push(v[v.len() - 1]);
    Axis {
        values,
        ..axis.clone()
    }
}

/// `axes` with the map's two (`x`, `y`) at their finest resolution (`fine_axis`).
pub fn fine_axes(axes: &[Axis], (x, y): (usize, usize), levels: u32) -> Vec<Axis> {
    axes.iter()
        .enumerate()
        .map(|(k, a)| {
            if k == x || k == y {
                fine_axis(a, levels)
            } else {
                a.clone()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fine_axis_keeps_the_coarse_values_and_spaces_the_new_ones_evenly() {
        let a = Axis {
            param: "tau0".into(),
            unit: "N m",
            values: vec![0.5, 1.0, 2.0],
        };
        let f = fine_axis(&a, 2);
        assert_eq!(
            f.values,
            vec![0.5, 0.625, 0.75, 0.875, 1.0, 1.25, 1.5, 1.75, 2.0]
        );
    }

    #[test]
    fn bad_refine_sections_name_the_field() {
        let bad = [
            (r#"{"levels": 0}"#, "refine.levels"),
            (r#"{"levels": 9}"#, "refine.levels"),
            (r#"{"levels": 2, "min_level": 3}"#, "refine.min_level"),
            (r#"{"levels": 2, "depth": 1}"#, "depth"),
            (r#"{"min_level": 1}"#, "levels"),
            (r#"{"levels": -1}"#, "refine.levels"),
        ];
        for (text, field) in bad {
            let e = RefineSpec::parse(&serde_json::from_str(text).unwrap()).unwrap_err();
            assert!(e.contains(field), "{text}: {e}");
        }
        let ok = RefineSpec::parse(&serde_json::json!({"levels": 3})).unwrap();
        assert_eq!((ok.levels, ok.min_level), (3, 0));
    }
}
