//! What the whole set of candidates says about the claims: how many candidates meet each,
//! which claims no candidate meets together, and the front of two conflicting claims' scores.
//! This is the evidence `fre reproduce` cites for a claim the best fit misses.

use serde::Serialize;

use super::loss::{LOSS_CLAIMS, SCORE_CAP};
use super::Fit;

/// One claim across every candidate of a fit.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimTally {
    pub id: &'static str,
    pub section: &'static str,
    pub statement: &'static str,
    /// The best fit's score (0: met).
    pub best_fit_score: f64,
    /// Candidates that meet it.
    pub met_by: usize,
    /// The lowest score any candidate reaches.
    pub lowest_score: f64,
    /// Claims that some candidates meet, but never one that also meets this claim.
    pub never_met_with: Vec<&'static str>,
}

/// The trade-off between two claims: the candidates no other candidate beats on both scores.
#[derive(Clone, Debug, Serialize)]
pub struct ScoreFront {
    pub claims: [&'static str; 2],
    /// (score of the first, score of the second, candidate index), by the first score.
    pub points: Vec<(f64, f64, usize)>,
}

fn met_matrix(fit: &Fit) -> Vec<Vec<bool>> {
    fit.measures
        .iter()
        .flatten()
        .map(|m| m.scores().iter().map(|&s| s == 0.0).collect())
        .collect()
}

/// Every claim's tally.
pub fn tally(fit: &Fit) -> Vec<ClaimTally> {
    let met = met_matrix(fit);
    let best = fit.best_measures().scores();
    let lowest = |c: usize| {
        fit.measures
            .iter()
            .flatten()
            .map(|m| m.scores()[c])
            .fold(f64::INFINITY, f64::min)
    };
    (0..LOSS_CLAIMS.len())
        .map(|c| {
            let met_by = met.iter().filter(|m| m[c]).count();
            let never_met_with = (0..LOSS_CLAIMS.len())
                .filter(|&d| d != c)
                .filter(|&d| met.iter().any(|m| m[d]) && !met.iter().any(|m| m[c] && m[d]))
                .map(|d| LOSS_CLAIMS[d].id.name())
                .collect();
            ClaimTally {
                id: LOSS_CLAIMS[c].id.name(),
                section: LOSS_CLAIMS[c].section,
                statement: LOSS_CLAIMS[c].statement,
                best_fit_score: best[c],
                met_by,
                lowest_score: lowest(c),
                never_met_with,
            }
        })
        .collect()
}

/// Most claims any one candidate meets.
pub fn most_met_together(fit: &Fit) -> usize {
    met_matrix(fit)
        .iter()
        .map(|m| m.iter().filter(|&&b| b).count())
        .max()
        .unwrap_or(0)
}

/// The two claims the best fit misses that conflict most plainly: each met by many candidates,
/// never together. Falls back to the two claims it misses by most. None when it misses fewer
/// than two.
pub fn conflicting_pair(tallies: &[ClaimTally]) -> Option<(usize, usize)> {
    let missed: Vec<usize> = (0..tallies.len())
        .filter(|&c| tallies[c].best_fit_score > 0.0)
        .collect();
    let index = |id: &str| tallies.iter().position(|t| t.id == id);
    let conflict = missed
        .iter()
        .flat_map(|&c| {
            tallies[c]
                .never_met_with
                .iter()
                .filter_map(move |d| index(d).map(|d| (c, d)))
        })
        .filter(|&(c, d)| c < d || !missed.contains(&d))
        .max_by_key(|&(c, d)| tallies[c].met_by.min(tallies[d].met_by));
    conflict.or_else(|| {
        let mut by_miss = missed.clone();
        by_miss.sort_by(|&a, &b| {
            tallies[b]
                .best_fit_score
                .total_cmp(&tallies[a].best_fit_score)
        });
        (by_miss.len() >= 2).then(|| (by_miss[0].min(by_miss[1]), by_miss[0].max(by_miss[1])))
    })
}

/// Every run candidate's scores on claims `a` and `b`, each capped: (a, b, candidate index).
pub fn pair_scores(fit: &Fit, a: usize, b: usize) -> Vec<(f64, f64, usize)> {
    fit.measures
        .iter()
        .enumerate()
        .filter_map(|(i, m)| {
            let s = m.as_ref()?.scores();
            Some((s[a].min(SCORE_CAP), s[b].min(SCORE_CAP), i))
        })
        .collect()
}

/// The front of claims `a` and `b`'s scores (each capped) over every candidate.
pub fn score_front(fit: &Fit, a: usize, b: usize) -> ScoreFront {
    let mut pts = pair_scores(fit, a, b);
    pts.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let mut front: Vec<(f64, f64, usize)> = Vec::new();
    for p in pts {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    ScoreFront {
        claims: [LOSS_CLAIMS[a].id.name(), LOSS_CLAIMS[b].id.name()],
        points: front,
    }
}
