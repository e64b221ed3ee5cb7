//! Instances grouped into batches that share a key, and the batches' results put back in input
//! order. Both backends need it: the CPU packs instances of one [`Shape`](super::engine::Shape)
//! into a batch of SIMD lanes, the GPU runs each chamber count on its own kernel, and both
//! answer in the caller's order.

use super::Params;

/// The indices of `params` grouped by `key` (keys in order, input order within a key), each
/// group cut into batches of at most `size` (≥ 1).
pub fn batches_by<K: Ord>(
    params: &[Params],
    key: impl Fn(&Params) -> K,
    size: usize,
) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..params.len()).collect();
    // A stable sort: a sweep over gains or temperatures stays one group, in grid order.
    order.sort_by_key(|&i| key(&params[i]));
    let mut batches: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match batches.last_mut() {
            Some(b) if b.len() < size.max(1) && key(&params[b[0]]) == key(&params[i]) => b.push(i),
            _ => batches.push(vec![i]),
        }
    }
    batches
}

/// The results of `count` instances, given per batch of [`batches_by`] (a batch's indices and
/// its results in the same order), in input order.
///
/// # Panics
/// When the batches do not cover every index once.
pub fn in_input_order<R>(
    count: usize,
    batches: impl IntoIterator<Item = (Vec<usize>, Vec<R>)>,
) -> Vec<R> {
    let mut out: Vec<Option<R>> = (0..count).map(|_| None).collect();
    for (indices, results) in batches {
        for (i, r) in indices.into_iter().zip(results) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every instance belongs to one batch"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_share_a_key_keep_input_order_and_come_back_in_place() {
        let base = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let chambers = [6, 3, 6, 6, 3, 6, 6];
        let params: Vec<Params> = chambers
            .iter()
            .map(|&n| Params {
                n_chambers: n,
                ..base.clone()
            })
            .collect();
        let batches = batches_by(&params, |p| p.n_chambers, 2);
        assert_eq!(batches, vec![vec![1, 4], vec![0, 2], vec![3, 5], vec![6]]);
        let results = batches
            .iter()
            .map(|b| (b.clone(), b.iter().map(|i| i * 10).collect()));
        assert_eq!(in_input_order(7, results), vec![0, 10, 20, 30, 40, 50, 60]);
        // A size of 0 is taken as 1.
        assert_eq!(batches_by(&params[..2], |p| p.n_chambers, 0).len(), 2);
    }
}
