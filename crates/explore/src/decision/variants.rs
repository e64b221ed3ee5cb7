//! The variants of the runs the decision's checks judge its set under: the plant's step
//! halved with the governor's rate held (the numerics check), the governor's rate halved and
//! doubled (a design sensitivity), and draws of the open parameters (the model check); and the
//! rule that says which designs of the checked set stay in it under one.

use super::scores::{DesignScores, Objective};
use super::types::Check;
use crate::sweep::Sweep;
use fre_model::Params;

/// The numerics check's variant of a cell: dt halved, the governor's sample period held (so
/// that only the plant's step is refined; MODEL.md "The governor as a sampled controller").
pub fn halve_plant_step(p: &mut Params) {
    let t_s = p.sample_period();
    p.dt /= 2.0;
    p.t_s = Some(t_s);
}

/// The governor's sample period halved (dt halved with it where t_s/2 is not a whole multiple
/// of dt): the controller run twice as fast, a design sensitivity.
pub fn half_sample_period(p: &mut Params) {
    let t_s = p.sample_period();
    if !p.steps_per_sample().is_multiple_of(2) {
        p.dt /= 2.0;
    }
    p.t_s = Some(t_s / 2.0);
}

/// The governor's sample period doubled, the plant's step unchanged.
pub fn double_sample_period(p: &mut Params) {
    p.t_s = Some(2.0 * p.sample_period());
}

/// Which of `scores` (the checked set, the recommendation first) stay in the set: within the
/// tolerances of the best of them under this variant.
pub fn judge_set(variant: String, scores: &[DesignScores], o: &Objective) -> Check {
    let best_share = scores
        .iter()
        .map(|s| s.share)
        .fold(f64::NEG_INFINITY, f64::max);
    let competing = |s: &DesignScores| s.meets > 0 && s.share >= best_share - o.share_tolerance;
    let best_score = scores
        .iter()
        .filter(|s| competing(s))
        .map(|s| s.score)
        .fold(f64::INFINITY, f64::min);
    let stays: Vec<bool> = scores
        .iter()
        .map(|s| competing(s) && s.score <= best_score + o.score_tolerance)
        .collect();
    Check {
        variant,
        recommendation_stays: stays.first().copied().unwrap_or(false),
        stays,
        best: None,
        best_position: (0..scores.len())
            .find(|&k| competing(&scores[k]) && scores[k].score == best_score),
    }
}

/// The parameters the paper leaves open (the parameter table's `left_open`: a scenario's
/// calibrated values) that the sweep's base sets and no axis sweeps, by name in alphabetical
/// order (each draw's Sobol dimensions are assigned in this order).
pub fn open_parameters(sweep: &Sweep) -> Vec<String> {
    let mut names: Vec<String> = fre_model::params::PARAMS
        .iter()
        .filter(|s| s.left_open && sweep.axis_of(s.name).is_none())
        .filter(|s| (s.get)(&sweep.base).is_some())
        .map(|s| s.name.to_string())
        .collect();
    names.sort();
    names
}

/// `p` with every parameter of `names` multiplied by (1 + u), u in [−rel, rel] from draw `i` of
/// a scrambled Sobol sequence (reproducible).
pub fn jitter(p: &mut Params, names: &[String], rel: f64, i: usize) {
    for (d, name) in names.iter().enumerate() {
        let u = sobol_burley::sample(i as u32, d as u32, 7) as f64;
        if let Some(v) = p
            .numeric_fields()
            .into_iter()
            .find(|(n, _)| n == name)
            .map(|x| x.1)
        {
            let _ = p.set_numeric(name, v * (1.0 + rel * (2.0 * u - 1.0)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axis::Axis;
    use fre_model::params::{DefaultSource, PARAMS};

    /// The model check jitters the rows the paper leaves open, by name in alphabetical order
    /// (the order each draw's Sobol dimensions follow): never one an axis sweeps, nor one the
    /// base leaves unset (`t_core0` in a sweep over t_source, which follows the walls).
    #[test]
    fn the_open_parameters_are_the_left_open_rows_set_and_not_swept_by_name() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/baseline.json");
        let base = crate::load_scenario(std::path::Path::new(path), &[])
            .unwrap()
            .params;
        let mut want: Vec<String> = PARAMS
            .iter()
            .filter(|s| s.left_open)
            .map(|s| s.name.to_string())
            .collect();
        want.sort();
        assert!(want.len() >= 15, "{want:?}");
        // Every open row, and t_core0, which the baseline sets (calibrated).
        assert!(PARAMS
            .iter()
            .filter(|s| s.provenance == DefaultSource::Open)
            .all(|s| want.iter().any(|w| w == s.name)));
        assert!(base.t_core0.is_some());
        let sweep = |base: &Params, axis: &str| {
            Sweep::new(
                base.clone(),
                vec![Axis {
                    param: axis.into(),
                    unit: Params::unit_of(axis),
                    values: vec![1.0, 2.0],
                }],
            )
        };
        assert_eq!(open_parameters(&sweep(&base, "kp")), want);
        // A swept one is not jittered.
        let swept = open_parameters(&sweep(&base, "a_vane"));
        assert_eq!(swept.len(), want.len() - 1);
        assert!(!swept.iter().any(|n| n == "a_vane"), "{swept:?}");
        // Nor one the base leaves unset.
        let unset = Params {
            t_core0: None,
            ..base.clone()
        };
        let without: Vec<String> = want.iter().filter(|n| *n != "t_core0").cloned().collect();
        assert_eq!(open_parameters(&sweep(&unset, "kp")), without);
    }
}
