//! One slice of a sweep's grid for one task of an array job: shard I of N runs the contiguous
//! index range [⌊I·T/N⌋, ⌊(I+1)·T/N⌋) of a grid of T points, so the N shards cover it exactly
//! once whatever T and N. The shard comes from `--shard I/N` or, without it, from the batch
//! system's environment ([`Shard::from_env`]).

use std::ops::Range;

/// Shard `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

/// The environment variables a shard is read from, in the order they are tried.
pub const SHARD_ENV: &[(&str, &str, &str)] = &[
    (
        "Slurm job array",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
    ),
    (
        "Kubernetes Indexed Job",
        "JOB_COMPLETION_INDEX",
        "FRE_SHARD_COUNT",
    ),
    (
        "AWS Batch array job",
        "AWS_BATCH_JOB_ARRAY_INDEX",
        "AWS_BATCH_JOB_ARRAY_SIZE",
    ),
    ("GCP Batch", "BATCH_TASK_INDEX", "BATCH_TASK_COUNT"),
];

impl Shard {
    /// `index` of `count`; Err says why not.
    pub fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 {
            return Err("the shard count must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "shard index {index} is not below the shard count {count} (indices run 0..{})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `I/N` (`--shard 3/7`).
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}`: expected I/N, e.g. 3/7"))?;
        let num = |s: &str, what: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{text}`: the {what} `{s}` is not a whole number"))
        };
        Shard::new(num(i, "index")?, num(n, "count")?).map_err(|m| format!("`{text}`: {m}"))
    }

    /// The shard the batch system's environment gives (`get` reads a variable), trying
    /// [`SHARD_ENV`] in order; `count_flag` (`--shard-count`) gives the count where the
    /// engine's variable does not (a Kubernetes Indexed Job). `Ok(None)` outside an array job.
    /// A Slurm array must be `--array=0-(N-1)` without a step: another shape (`--array=1-8`,
    /// `0-15:2`, `3,5`) would leave indices unrun or out of range, so it is refused.
    pub fn from_env(
        get: impl Fn(&str) -> Option<String>,
        count_flag: Option<u64>,
    ) -> Result<Option<Shard>, String> {
        let whole = |engine: &str, var: &str, value: &str| {
            value
                .trim()
                .parse::<u64>()
                .map_err(|_| format!("{engine}: {var}={value} is not a whole number"))
        };
        for &(engine, index_var, count_var) in SHARD_ENV {
            let Some(index) = get(index_var) else {
                // A count alone would silently run the whole grid in every task.
                if let Some(v) = get(count_var) {
                    return Err(format!(
                        "{engine}: {count_var}={v} is set but not {index_var}, the shard index: \
                         set it, or pass --shard I/N"
                    ));
                }
                continue;
            };
            let index = whole(engine, index_var, &index)?;
            let count = match (count_flag, get(count_var)) {
                (Some(n), Some(v)) if whole(engine, count_var, &v)? != n => {
                    return Err(format!(
                        "--shard-count {n} disagrees with {engine}'s {count_var}={v}: give one \
                         count"
                    ))
                }
                (Some(n), _) => n,
                (None, Some(v)) => whole(engine, count_var, &v)?,
                (None, None) => {
                    return Err(format!(
                        "{engine}: {index_var} is set but not the shard count: set {count_var} \
                         or pass --shard-count N"
                    ))
                }
            };
            if engine.starts_with("Slurm") {
                let var = |v: &str| get(v).map(|x| x.trim().to_string());
                let min = var("SLURM_ARRAY_TASK_MIN");
                let max = var("SLURM_ARRAY_TASK_MAX");
                let step = var("SLURM_ARRAY_TASK_STEP");
                let last = count.saturating_sub(1).to_string();
                if min.as_deref().is_some_and(|m| m != "0")
                    || max.as_deref().is_some_and(|m| m != last)
                    || step.as_deref().is_some_and(|s| s != "1")
                {
                    return Err(format!(
                        "Slurm job array: fre needs --array=0-{last} (no step) for \
                         {count} tasks, but this array has min {}, max {}, step {}; use \
                         --array=0-{last}, or pass --shard I/N",
                        min.as_deref().unwrap_or("?"),
                        max.as_deref().unwrap_or("?"),
                        step.as_deref().unwrap_or("1")
                    ));
                }
            }
            return Shard::new(index, count)
                .map(Some)
                .map_err(|m| format!("{engine}: {m}"));
        }
        match count_flag {
            Some(n) => Err(format!(
                "--shard-count {n}: no batch system's shard index is set ({}): pass --shard I/{n}",
                SHARD_ENV.iter().map(|e| e.1).collect::<Vec<_>>().join(", ")
            )),
            None => Ok(None),
        }
    }

    /// Refuses a shard count above the grid's `total` instances: such shards would run
    /// nothing, and a merge would have to account for them all.
    pub fn check_count(&self, total: u64) -> Result<(), String> {
        if self.count > total.max(1) {
            return Err(format!(
                "{} shards of a grid of {total} instances: give at most {} shards",
                self.count,
                total.max(1)
            ));
        }
        Ok(())
    }

    /// The grid indices of this shard of a grid of `total` points.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |i: u64| ((i as u128 * total as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// The inclusive ranges of 0..count missing from `present` (increasing, each below `count`):
/// as many ranges as there are gaps, whatever the count.
pub fn missing_ranges(present: impl IntoIterator<Item = u64>, count: u64) -> Vec<(u64, u64)> {
    let mut out = Vec::new();
    let mut next = 0u64;
    for p in present {
        if p > next {
            out.push((next, p - 1));
        }
        next = p.saturating_add(1);
    }
    if next < count {
        out.push((next, count - 1));
    }
    out
}

/// Inclusive ranges as a Slurm `--array` list ("3,17-19,42"), the first `at_most` of them
/// (then "… and K more ranges").
pub fn array_ranges(ranges: &[(u64, u64)], at_most: usize) -> String {
    let parts: Vec<String> = ranges
        .iter()
        .take(at_most)
        .map(|&(a, b)| {
            if b > a {
                format!("{a}-{b}")
            } else {
                a.to_string()
            }
        })
        .collect();
    let mut text = parts.join(",");
    if ranges.len() > at_most {
        text.push_str(&format!(" … and {} more ranges", ranges.len() - at_most));
    }
    text
}

/// Shard indices (increasing) as a Slurm `--array` list, ranges collapsed: "3,17-19,42".
pub fn array_list(indices: &[u64]) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for &i in indices {
        match ranges.last_mut() {
            Some((_, b)) if *b + 1 == i => *b = i,
            _ => ranges.push((i, i)),
        }
    }
    array_ranges(&ranges, usize::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn the_shards_cover_the_grid_exactly_once() {
        for total in [0u64, 1, 10, 100, 101, 1_000_003] {
            for count in [1u64, 3, 7, 64] {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard::new(index, count).unwrap().range(total);
                    assert_eq!(r.start, next, "T = {total}, N = {count}, I = {index}");
                    // Sizes differ by at most one.
                    assert!(r.end - r.start <= total / count + 1);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        // No overflow on a 10^12-point grid.
        let r = Shard::new(6, 7).unwrap().range(1_000_000_000_000);
        assert_eq!(r.end, 1_000_000_000_000);
    }

    #[test]
    fn parse_takes_i_of_n_and_names_what_is_wrong() {
        assert_eq!(Shard::parse("3/7"), Ok(Shard { index: 3, count: 7 }));
        assert!(Shard::parse("7/7").unwrap_err().contains("not below"));
        assert!(Shard::parse("0/0").unwrap_err().contains("at least 1"));
        assert!(Shard::parse("3").unwrap_err().contains("expected I/N"));
        assert!(Shard::parse("a/7").unwrap_err().contains("index `a`"));
        assert!(Shard::parse("1/-2").unwrap_err().contains("count `-2`"));
    }

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k: &str| map.get(k).cloned()
    }

    #[test]
    fn each_engine_gives_its_shard() {
        let shard = |vars: &[(&str, &str)], flag| Shard::from_env(env(vars), flag);
        assert_eq!(shard(&[], None), Ok(None));
        let s = |index, count| Ok(Some(Shard { index, count }));
        assert_eq!(
            shard(
                &[
                    ("SLURM_ARRAY_TASK_ID", "2"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "3"),
                    ("SLURM_ARRAY_TASK_STEP", "1"),
                ],
                None
            ),
            s(2, 4)
        );
        assert_eq!(shard(&[("JOB_COMPLETION_INDEX", "5")], Some(7)), s(5, 7));
        assert_eq!(
            shard(
                &[("JOB_COMPLETION_INDEX", "5"), ("FRE_SHARD_COUNT", "6")],
                None
            ),
            s(5, 6)
        );
        assert!(shard(&[("JOB_COMPLETION_INDEX", "5")], None)
            .unwrap_err()
            .contains("--shard-count"));
        assert_eq!(
            shard(
                &[
                    ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
                    ("AWS_BATCH_JOB_ARRAY_SIZE", "3")
                ],
                None
            ),
            s(0, 3)
        );
        assert_eq!(
            shard(
                &[("BATCH_TASK_INDEX", "1"), ("BATCH_TASK_COUNT", "2")],
                None
            ),
            s(1, 2)
        );
        assert!(shard(
            &[("BATCH_TASK_INDEX", "2"), ("BATCH_TASK_COUNT", "2")],
            None
        )
        .unwrap_err()
        .contains("GCP Batch"));
    }

    #[test]
    fn a_slurm_array_of_another_shape_is_refused() {
        for (min, max, step) in [("1", "4", "1"), ("0", "6", "2"), ("0", "9", "1")] {
            let e = Shard::from_env(
                env(&[
                    ("SLURM_ARRAY_TASK_ID", "1"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                    ("SLURM_ARRAY_TASK_MIN", min),
                    ("SLURM_ARRAY_TASK_MAX", max),
                    ("SLURM_ARRAY_TASK_STEP", step),
                ]),
                None,
            )
            .unwrap_err();
            assert!(e.contains("--array=0-3"), "{e}");
        }
    }

    #[test]
    fn missing_shards_read_as_an_array_list() {
        assert_eq!(array_list(&[3, 17, 18, 19, 42]), "3,17-19,42");
        assert_eq!(array_list(&[0]), "0");
        assert_eq!(array_list(&[]), "");
        assert_eq!(
            missing_ranges([0, 1, 4, 9], 12),
            vec![(2, 3), (5, 8), (10, 11)]
        );
        assert_eq!(missing_ranges([], 3), vec![(0, 2)]);
        assert_eq!(missing_ranges([0, 1, 2], 3), vec![]);
        // One shard present of 2^64 − 1: two ranges, no list of indices.
        assert_eq!(
            missing_ranges([5], u64::MAX),
            vec![(0, 4), (6, u64::MAX - 1)]
        );
        assert_eq!(
            array_ranges(&[(0, 4), (6, 9), (11, 11)], 2),
            "0-4,6-9 … and 1 more ranges"
        );
    }

    #[test]
    fn a_count_without_an_index_or_against_the_engine_s_is_refused() {
        for vars in [
            &[("FRE_SHARD_COUNT", "3")][..],
            &[("SLURM_ARRAY_TASK_COUNT", "3")][..],
            &[("AWS_BATCH_JOB_ARRAY_SIZE", "3")][..],
        ] {
            let e = Shard::from_env(env(vars), None).unwrap_err();
            assert!(e.contains("is set but not"), "{vars:?}: {e}");
        }
        let e = Shard::from_env(env(&[]), Some(3)).unwrap_err();
        assert!(
            e.contains("--shard-count 3") && e.contains("--shard I/3"),
            "{e}"
        );
        let e = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ]),
            Some(5),
        )
        .unwrap_err();
        assert!(
            e.contains("disagrees") && e.contains("SLURM_ARRAY_TASK_COUNT=3"),
            "{e}"
        );
        // The same count twice is one count.
        assert_eq!(
            Shard::from_env(
                env(&[("JOB_COMPLETION_INDEX", "1"), ("FRE_SHARD_COUNT", "3")]),
                Some(3)
            ),
            Ok(Some(Shard { index: 1, count: 3 }))
        );
    }

    #[test]
    fn a_count_above_the_instances_is_refused() {
        let s = Shard::new(5, 1_000_000_000).unwrap();
        assert!(s.check_count(2040).unwrap_err().contains("at most 2040"));
        assert!(Shard::new(0, 2040).unwrap().check_count(2040).is_ok());
        // An empty grid still takes one shard.
        assert!(Shard::new(0, 1).unwrap().check_count(0).is_ok());
    }
}
