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
        for &(engine, index_var, count_var) in SHARD_ENV {
            let Some(index) = get(index_var) else {
                continue;
            };
            let whole = |var: &str, value: &str| {
                value
                    .trim()
                    .parse::<u64>()
                    .map_err(|_| format!("{engine}: {var}={value} is not a whole number"))
            };
            let index = whole(index_var, &index)?;
            let count = match (count_flag, get(count_var)) {
                (Some(n), _) => n,
                (None, Some(v)) => whole(count_var, &v)?,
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
        Ok(None)
    }

    /// The grid indices of this shard of a grid of `total` points.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |i: u64| ((i as u128 * total as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// Shard indices as a Slurm `--array` list, ranges collapsed: "3,17-19,42".
pub fn array_list(indices: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}-{}", indices[i], indices[j])
        } else {
            indices[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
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
    }
}
