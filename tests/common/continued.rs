//! What every backend's continued run (`until: settled`, continued from horizon to horizon)
//! answers to: each instance's record is its direct run to the horizon it stopped at.

use fre::model::{Params, SummaryRecord};

/// Each design's direct run to each of `horizons` (s), by `run`: entry `[h][i]`.
pub fn direct_runs(
    designs: &[Params],
    horizons: &[f64],
    run: impl Fn(&[Params]) -> Vec<SummaryRecord>,
) -> Vec<Vec<SummaryRecord>> {
    horizons
        .iter()
        .map(|&t_end| {
            let at: Vec<Params> = designs
                .iter()
                .map(|p| Params { t_end, ..p.clone() })
                .collect();
            run(&at)
        })
        .collect()
}

/// Asserts that `got`, each design's record and horizon index from a continued run under the
/// stop rule `stops(design, horizon)`, stopped where it must (where `stops` says so, at the
/// last horizon, or where its direct run went non-finite) with, bit for bit, the direct run's
/// record there (`direct`, from [`direct_runs`]). `what` names the run in a failure.
pub fn assert_continued_as_direct(
    got: &[(SummaryRecord, usize)],
    direct: &[Vec<SummaryRecord>],
    horizons: &[f64],
    stops: impl Fn(usize, usize) -> bool,
    what: &str,
) {
    for (i, (record, h)) in got.iter().enumerate() {
        let want = (0..horizons.len())
            .find(|&h| stops(i, h) || h + 1 == horizons.len() || !direct[h][i].is_ok())
            .unwrap();
        assert_eq!(*h, want, "{what}, design {i}");
        assert_eq!(
            format!("{record:?}"),
            format!("{:?}", direct[want][i]),
            "{what}, design {i} at {} s",
            horizons[want]
        );
    }
}
