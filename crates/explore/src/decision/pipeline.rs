//! [`decide`]: the decision's pipeline (the stages in the module docs of `decision`), one
//! function per stage over a private context: [`Context`] holds what every stage reads (the
//! sweep, the question, the backend, the designs), [`Scored`] what the scoring left (the cells,
//! the envelope's reference, every design's scores); each stage writes its part of the
//! [`Decision`] and its cost.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use super::cells::{decision_cell, DecisionCell};
use super::designs::Designs;
use super::margins::find_margins;
use super::scores::{
    answer, plateaus, score, Answer, CellOutcome, DesignScores, Reference, OFF_GRID,
};
use super::search::{pattern_search, SearchGoal};
use super::spec::{DecisionSpec, MAX_SET_CHECKED};
use super::types::{
    Actuator, ByValue, Confidence, Decision, DecisionCost, DesignEntry, DtCheck, HorizonCheck,
    ModelConfidence, PatternSearch, StageCost, StructureAnswer,
};
use super::variants::{
    double_sample_period, half_sample_period, halve_plant_step, jitter, judge_set, open_parameters,
};
use crate::axis::AxisValues;
use crate::backend::{Backend, BackendError};
use crate::horizon::{run_until_settled, HorizonCost, StopReason};
use crate::outcome::ContinuedCost;
use crate::sweep::Sweep;
use fre_model::{Params, Precision, RegimeThresholds};

/// The decision pipeline's inputs: the sweep and what its run left of each cell.
pub struct DecisionInput<'a> {
    pub sweep: &'a Sweep,
    pub spec: &'a DecisionSpec,
    pub thresholds: &'a RegimeThresholds,
    pub backend: &'a Backend,
    /// Per grid index: the cell at the sweep's horizon, and whether its run settled.
    pub cells: &'a [CellOutcome],
    pub settled: &'a [bool],
    /// Per grid index: the cell as the grid's own run continued it past the sweep's horizon
    /// (`run::PastFirst`), where it did; empty or `None` elsewhere.
    pub continued: &'a [Option<DecisionCell>],
    /// What continuing them cost.
    pub continued_cost: ContinuedCost,
}

/// Answers the decision (`decision`'s module docs).
pub fn decide(input: &DecisionInput<'_>) -> Result<Decision, BackendError> {
    let cx = Context::of(input);
    let mut cost = DecisionCost::default();

    // 1. Horizon, and the structures' own designs.
    let (mut cells, unsettled) = horizon(&cx, input, &mut cost.horizon)?;
    structures_beyond(&cx, &mut cells, &mut cost.structures)?;

    // 2. Scores, their numerical uncertainty, and the answer.
    let mut scored = Scored::of(&cx, cells);
    let at_half = numerics(&cx, &mut scored, &mut cost.numerics)?;
    // The answer is over the grid's designs; the structures' own designs join the envelope,
    // the reference and the structures' answers.
    let found = answer(&scored.scores[..cx.set.grid], &cx.spec.objective);
    let dt_check = at_half.map(|envelope_at_half| dt_check(&cx, &scored, &found, envelope_at_half));
    let horizon = horizon_check(&cx, &scored, unsettled, &found, &mut cost.horizon)?;

    let mut decision = Decision {
        requirements: cx.spec.requirements_text(),
        objective: cx.spec.objective.clone(),
        conditions: cx.conditions,
        designs: cx.designs,
        grid_designs: cx.set.grid,
        envelope: scored.reference.envelope.len(),
        no_answer: None,
        answer: found.clone(),
        recommended: Vec::new(),
        near_equivalent: Vec::new(),
        edges: Vec::new(),
        plateaus: Vec::new(),
        search: None,
        actuator: None,
        structures: Vec::new(),
        best_structures: Vec::new(),
        by: cx.spec.by.clone(),
        margins: None,
        confidence: Confidence {
            horizon,
            dt_check,
            ..Default::default()
        },
        cost,
        scores: scored.scores.clone(),
        cells: scored.cells.clone(),
        design_set: cx.set.clone(),
    };
    let Some(ans) = found else {
        decision.no_answer = Some(format!(
            "no design meets the requirements ({}) at any of the {} conditions: there is no \
             envelope and no recommendation",
            cx.spec.requirements_text(),
            cx.conditions
        ));
        return Ok(decision);
    };
    decision.recommended = ans
        .recommended
        .iter()
        .map(|&k| scored.entry(&cx, k))
        .collect();
    decision.near_equivalent = ans
        .near_equivalent
        .iter()
        .map(|&k| scored.entry(&cx, k))
        .collect();
    decision.actuator = Some(scored.actuator(&cx, decision.recommended[0].design));

    // 3. Edges and plateaus; 4. each structure on its own.
    edges_and_plateaus(&cx, &mut decision);
    structures(&cx, &scored, &mut decision);

    // 5. The pattern search past the grid.
    if let Some(rounds) = cx.spec.search_rounds {
        let t0 = Instant::now();
        let goal = SearchGoal {
            rounds,
            objective: &cx.spec.objective,
            best_share: ans.best_share,
        };
        let search = search(
            &cx,
            &scored,
            &decision.recommended[0],
            &goal,
            &mut decision.cost,
        )?;
        decision.search = Some(search);
        decision.cost.search.seconds = since(t0);
    }

    // 6. Margins and 7. confidence, of the set they check.
    let checked: Vec<DesignEntry> = decision
        .near_equivalent
        .iter()
        .take(MAX_SET_CHECKED)
        .cloned()
        .collect();
    if cx.spec.margins {
        margins(&cx, &scored, &checked, &mut decision)?;
    }
    confidence(&cx, &scored, &checked, &mut decision)?;
    Ok(decision)
}

/// What every stage reads.
struct Context<'a> {
    sweep: &'a Sweep,
    spec: &'a DecisionSpec,
    thresholds: &'a RegimeThresholds,
    backend: &'a Backend,
    /// The designs answered (the grid's, then the structures' own) and where their cells are.
    set: Designs,
    designs: usize,
    conditions: usize,
}

impl<'a> Context<'a> {
    fn of(input: &DecisionInput<'a>) -> Self {
        let (sweep, spec) = (input.sweep, input.spec);
        let set = Designs::of(sweep, &spec.structures);
        Context {
            sweep,
            spec,
            thresholds: input.thresholds,
            backend: input.backend,
            designs: set.len(),
            conditions: sweep.count_over(&sweep.conditions),
            set,
        }
    }

    /// Design `d`'s values on the design axes, by name.
    fn values(&self, d: usize) -> AxisValues {
        self.set.named(self.sweep, d)
    }

    /// Cells `indices` (of the grid or beyond it), run until settled from `t_end(i)` up to
    /// `max_s`, each with its index.
    fn extend(
        &self,
        indices: &[usize],
        t_end: &dyn Fn(usize) -> f64,
        max_s: f64,
        cost: &mut StageCost,
    ) -> Result<Vec<(usize, DecisionCell)>, BackendError> {
        let params: Vec<Params> = indices
            .iter()
            .map(|&i| {
                let mut p = self.set.point(self.sweep, i);
                p.t_end = t_end(i).min(max_s);
                p
            })
            .collect();
        let (ext, c) = run_until_settled(&params, max_s, self.thresholds, self.backend)?;
        add(cost, c);
        Ok(indices
            .iter()
            .zip(params)
            .zip(ext)
            .map(|((&i, p), e)| (i, decision_cell(self.spec, &e, &p, self.thresholds)))
            .collect())
    }

    /// Design `d` at condition `c`, among `cells`.
    fn cell(&self, cells: &[DecisionCell], d: usize, c: usize) -> CellOutcome {
        cells[self.set.cell(self.sweep, d, c)].cell
    }

    /// Every design's scores, its cells `at(d, c)`, against `reference`.
    fn all_scores(
        &self,
        at: &dyn Fn(usize, usize) -> CellOutcome,
        reference: &Reference,
    ) -> Vec<DesignScores> {
        (0..self.designs)
            .map(|d| {
                score(d, reference, &self.spec.objective, &|k| {
                    at(d, reference.envelope[k])
                })
            })
            .collect()
    }

    /// The answer over the grid's designs of the cells `cells`, the reference recomputed.
    fn answer_of(&self, cells: &[DecisionCell]) -> Option<Answer> {
        let at = |d, c| self.cell(cells, d, c);
        let reference = Reference::of(self.designs, self.conditions, &at);
        answer(
            &self.all_scores(&at, &reference)[..self.set.grid],
            &self.spec.objective,
        )
    }
}

/// What the scoring left: every cell as the decision reads it, the envelope's reference, and
/// every design's scores (with the numerics check, their uncertainty and their scores at
/// dt/2).
struct Scored {
    cells: Vec<DecisionCell>,
    reference: Reference,
    scores: Vec<DesignScores>,
    scores_half: Option<Vec<DesignScores>>,
}

impl Scored {
    fn of(cx: &Context<'_>, cells: Vec<DecisionCell>) -> Self {
        let at = |d, c| cx.cell(&cells, d, c);
        let reference = Reference::of(cx.designs, cx.conditions, &at);
        let scores = cx.all_scores(&at, &reference);
        Scored {
            cells,
            reference,
            scores,
            scores_half: None,
        }
    }

    /// Design `k` of the scores as the products name it.
    fn entry(&self, cx: &Context<'_>, k: usize) -> DesignEntry {
        DesignEntry {
            design: self.scores[k].design,
            values: cx.values(self.scores[k].design),
            scores: self.scores[k],
        }
    }

    /// A design's scores from its cells at the envelope's conditions (in envelope order).
    fn score_cells(&self, cx: &Context<'_>, d: usize, cells: &[CellOutcome]) -> DesignScores {
        score(d, &self.reference, &cx.spec.objective, &|k| cells[k])
    }

    /// The cells of designs (values over `set.params`) at every envelope condition, run until
    /// settled on `backend` with `tweak`: what the search and the checks evaluate, as one
    /// ensemble per call. A design of the set (`known`: its index per design) starts each cell
    /// at the horizon its cell settled at, one off the grid at the sweep's.
    fn evaluate(
        &self,
        cx: &Context<'_>,
        designs_values: &[Vec<f64>],
        known: Option<&[usize]>,
        tweak: &dyn Fn(&mut Params),
        backend: &Backend,
        cost: &mut StageCost,
    ) -> Result<Vec<Vec<CellOutcome>>, BackendError> {
        let mut params = Vec::new();
        for (n, values) in designs_values.iter().enumerate() {
            for &c in &self.reference.envelope {
                let mut p = cx.set.point_of(cx.sweep, values, c);
                if let Some(known) = known {
                    p.t_end = self.cells[cx.set.cell(cx.sweep, known[n], c)].t_end_s;
                }
                tweak(&mut p);
                params.push(p);
            }
        }
        let (ext, c) = run_until_settled(&params, cx.spec.horizon_max_s, cx.thresholds, backend)?;
        add(cost, c);
        let n = self.reference.envelope.len().max(1);
        Ok(ext
            .chunks(n)
            .zip(params.chunks(n))
            .map(|(es, ps)| {
                es.iter()
                    .zip(ps)
                    .map(|(e, p)| decision_cell(cx.spec, e, p, cx.thresholds).cell)
                    .collect()
            })
            .collect())
    }

    /// The cells of design `d` at the envelope conditions where it meets the requirements.
    fn met(&self, cx: &Context<'_>, d: usize) -> Vec<CellOutcome> {
        self.reference
            .envelope
            .iter()
            .map(|&c| cx.cell(&self.cells, d, c))
            .filter(|c| c.meets)
            .collect()
    }

    /// Design `d`'s mean f_EM and P_ctrl over the conditions it meets, and the largest share
    /// of steps its command sat at the cap there.
    fn means(&self, cx: &Context<'_>, d: usize) -> (f64, f64, f64) {
        let met = self.met(cx, d);
        let n = met.len().max(1) as f64;
        (
            met.iter().map(|c| c.f_em).sum::<f64>() / n,
            met.iter().map(|c| c.p_ctrl).sum::<f64>() / n,
            met.iter().map(|c| c.em_saturated).fold(f64::NAN, f64::max),
        )
    }

    /// What design `d` asks of its actuator where it meets the requirements.
    fn actuator(&self, cx: &Context<'_>, d: usize) -> Actuator {
        let mut sat: Vec<f64> = self.met(cx, d).iter().map(|c| c.em_saturated).collect();
        sat.sort_by(f64::total_cmp);
        let (f_em, mean_p_ctrl, em_saturated_max) = self.means(cx, d);
        Actuator {
            em_saturated_median: median(&sat),
            em_saturated_max,
            f_em,
            mean_p_ctrl,
        }
    }

    /// The answer among designs `members` under `scores`: the recommended and near-equivalent
    /// designs.
    fn answer_among(
        &self,
        cx: &Context<'_>,
        members: &[usize],
        scores: &[DesignScores],
    ) -> Option<(Vec<usize>, Vec<usize>)> {
        let s: Vec<DesignScores> = members.iter().map(|&d| scores[d]).collect();
        answer(&s, &cx.spec.objective).map(|a| {
            let pick = |ks: &[usize]| ks.iter().map(|&k| members[k]).collect::<Vec<_>>();
            (pick(&a.recommended), pick(&a.near_equivalent))
        })
    }

    /// The best of designs `members` at dt, as entries.
    fn best_of(
        &self,
        cx: &Context<'_>,
        members: &[usize],
    ) -> Option<(Vec<DesignEntry>, Vec<DesignEntry>)> {
        self.answer_among(cx, members, &self.scores).map(|(r, n)| {
            let entries = |ds: Vec<usize>| {
                ds.into_iter()
                    .map(|d| self.entry(cx, d))
                    .collect::<Vec<_>>()
            };
            (entries(r), entries(n))
        })
    }
}

/// Stage 1: every grid cell at the sweep's horizon, those unsettled there run longer: taken
/// from the grid's own continued run where it has them, else run again from the start. Returns
/// the cells and how many were unsettled.
fn horizon(
    cx: &Context<'_>,
    input: &DecisionInput<'_>,
    cost: &mut StageCost,
) -> Result<(Vec<DecisionCell>, usize), BackendError> {
    let t0 = Instant::now();
    let base_t = cx.sweep.base.t_end;
    let mut cells: Vec<DecisionCell> = input
        .cells
        .iter()
        .map(|&cell| DecisionCell {
            cell,
            t_end_s: base_t,
            stop: StopReason::Settled,
        })
        .collect();
    let unsettled: Vec<usize> = (0..cx.sweep.len()).filter(|&i| !input.settled[i]).collect();
    if cx.spec.horizon_max_s > base_t {
        // The cells the grid's own run continued are taken as they are; the others (a
        // resumed sweep's journaled chunks, a merge of shards) run again from the start.
        let mut rerun = Vec::new();
        for &i in &unsettled {
            match input.continued.get(i).copied().flatten() {
                Some(c) => cells[i] = c,
                None => rerun.push(i),
            }
        }
        cost.runs += input.continued_cost.runs;
        cost.instance_steps += input.continued_cost.instance_steps;
        for (i, c) in cx.extend(&rerun, &|_| 2.0 * base_t, cx.spec.horizon_max_s, cost)? {
            cells[i] = c;
        }
    } else {
        for &i in &unsettled {
            cells[i].stop = StopReason::Max;
        }
    }
    cost.seconds = since(t0) + input.continued_cost.seconds;
    Ok((cells, unsettled.len()))
}

/// Stage 1b: the structures' own designs, each at every condition from the sweep's horizon
/// until it settles, as the grid's cells were (one continued run each), after the grid's cells.
fn structures_beyond(
    cx: &Context<'_>,
    cells: &mut Vec<DecisionCell>,
    cost: &mut StageCost,
) -> Result<(), BackendError> {
    if cx.set.beyond.is_empty() {
        return Ok(());
    }
    let t0 = Instant::now();
    let base_t = cx.sweep.base.t_end;
    let beyond: Vec<usize> = (cx.sweep.len()..cx.set.cells()).collect();
    let max_s = cx.spec.horizon_max_s.max(base_t);
    let run = cx.extend(&beyond, &|_| base_t, max_s, cost)?;
    cells.extend(run.into_iter().map(|(_, c)| c));
    cost.seconds = since(t0);
    Ok(())
}

/// Stage 2b, with `confidence.numerics`: every design at every envelope condition at dt/2
/// with the governor's sample period held, scored against the reference recomputed there;
/// each score's numerical uncertainty is the change, and designs closer than their combined
/// uncertainty are never ordered (`scores::answer`). Returns the envelope's size at dt/2.
fn numerics(
    cx: &Context<'_>,
    scored: &mut Scored,
    cost: &mut StageCost,
) -> Result<Option<usize>, BackendError> {
    if !cx.spec.numerics {
        return Ok(None);
    }
    let t0 = Instant::now();
    let all: Vec<usize> = (0..cx.designs).collect();
    let values: Vec<Vec<f64>> = all.iter().map(|&d| cx.set.values(cx.sweep, d)).collect();
    let half = scored.evaluate(cx, &values, Some(&all), &halve_plant_step, cx.backend, cost)?;
    let at_half = |d: usize, k: usize| half[d][k];
    let ref_half = Reference::of(cx.designs, scored.reference.envelope.len(), &at_half);
    let mut scores_half = cx.all_scores(&at_half, &ref_half);
    for (s, h) in scored.scores.iter_mut().zip(scores_half.iter_mut()) {
        let u = if s.score.is_finite() && h.score.is_finite() {
            (s.score - h.score).abs()
        } else {
            f64::INFINITY
        };
        s.uncertainty = Some(u);
        h.uncertainty = Some(u);
        s.score_at_other_step = Some(h.score);
        h.score_at_other_step = Some(s.score);
    }
    scored.scores_half = Some(scores_half);
    cost.seconds = since(t0);
    Ok(Some(ref_half.envelope.len()))
}

/// The numerics check's summary: the uncertainties, and the recommended set at dt and dt/2.
fn dt_check(
    cx: &Context<'_>,
    scored: &Scored,
    found: &Option<Answer>,
    envelope_at_half: usize,
) -> DtCheck {
    let scores = &scored.scores;
    let scores_half = scored.scores_half.as_ref().expect("the numerics check ran");
    let named = |a: &Option<Answer>| -> Vec<AxisValues> {
        a.as_ref().map_or_else(Vec::new, |a| {
            a.recommended
                .iter()
                .map(|&k| cx.values(scores[k].design))
                .collect()
        })
    };
    let found_half = answer(&scores_half[..cx.set.grid], &cx.spec.objective);
    let mut u: Vec<f64> = scores
        .iter()
        .filter(|s| s.meets > 0)
        .filter_map(|s| s.uncertainty)
        .collect();
    u.sort_by(f64::total_cmp);
    let set = |a: &Option<Answer>| a.as_ref().map(|a| a.recommended.clone());
    DtCheck {
        dt_s: cx.sweep.base.dt,
        t_s_s: cx.sweep.base.sample_period(),
        envelope_at_half,
        median_uncertainty: median(&u),
        max_uncertainty: u.last().copied().unwrap_or(f64::NAN),
        recommended_uncertainty: found
            .as_ref()
            .and_then(|a| scores[a.recommended[0]].uncertainty)
            .unwrap_or(f64::NAN),
        recommended_at_dt: named(found),
        recommended_at_half: named(&found_half),
        same_set: set(found) == set(&found_half),
        joined_by_uncertainty: found.as_ref().map_or(0, |a| {
            a.recommended
                .iter()
                .filter(|&&k| scores[k].score != a.best_score)
                .count()
        }),
    }
}

/// The horizon check: where the cells ended, and, with cells still unsettled at the maximum,
/// whether running those to twice it changes the answer `found`.
fn horizon_check(
    cx: &Context<'_>,
    scored: &Scored,
    unsettled: usize,
    found: &Option<Answer>,
    cost: &mut StageCost,
) -> Result<HorizonCheck, BackendError> {
    let (cells, base_t, max_s) = (&scored.cells, cx.sweep.base.t_end, cx.spec.horizon_max_s);
    let mut horizon = HorizonCheck {
        sweep_horizon_s: base_t,
        max_s,
        unsettled_at_sweep_horizon: unsettled,
        structure_cells: cells.len() - cx.sweep.len(),
        unsettled_at_max: cells.iter().filter(|c| c.stop == StopReason::Max).count(),
        longest_s: cells.iter().map(|c| c.t_end_s).fold(0.0, f64::max),
        cells_by_horizon: BTreeMap::new(),
        same_at_double_max: None,
    };
    for c in cells {
        *horizon
            .cells_by_horizon
            .entry(format!("{}", c.t_end_s))
            .or_default() += 1;
    }
    if horizon.unsettled_at_max > 0 && max_s > base_t {
        // Doubling the maximum: the cells still unsettled at it, run to twice it.
        let t0 = Instant::now();
        let at_max: Vec<usize> = (0..cells.len())
            .filter(|&i| cells[i].stop == StopReason::Max)
            .collect();
        let mut doubled = cells.clone();
        for (i, c) in cx.extend(&at_max, &|i| 2.0 * cells[i].t_end_s, 2.0 * max_s, cost)? {
            doubled[i] = c;
        }
        let answer2 = cx.answer_of(&doubled);
        horizon.same_at_double_max =
            Some(answer2.as_ref().map(answer_set) == found.as_ref().map(answer_set));
        cost.seconds += since(t0);
    } else if max_s > base_t {
        // Nothing is unsettled at the maximum: doubling it runs nothing and changes nothing.
        horizon.same_at_double_max = Some(true);
    }
    Ok(horizon)
}

/// Stage 3: the set's designs on an end of a design axis, and its plateaus along one.
fn edges_and_plateaus(cx: &Context<'_>, decision: &mut Decision) {
    let sweep = cx.sweep;
    let design_axes = sweep.design_axes();
    let sizes: Vec<usize> = design_axes
        .iter()
        .map(|&k| sweep.axes[k].values.len())
        .collect();
    let axes: Vec<(String, Vec<f64>)> = design_axes
        .iter()
        .map(|&k| (sweep.axes[k].param.clone(), sweep.axes[k].values.clone()))
        .collect();
    decision.edges = ends(
        &decision.near_equivalent,
        decision.recommended[0].design,
        &axes,
    );
    let members: Vec<usize> = decision.near_equivalent.iter().map(|e| e.design).collect();
    for p in plateaus(&members, &sizes, 2) {
        let a = &sweep.axes[design_axes[p.axis]];
        let others = cx.values(p.first_design).without(&a.param);
        let at = if others.0.is_empty() {
            String::new()
        } else {
            format!(" at {}", others.describe())
        };
        decision.plateaus.push(format!(
            "{} {}–{} equivalent{at}",
            a.param, a.values[p.from], a.values[p.to]
        ));
    }
}

/// Stage 4: each structure on its own, against the same envelope and reference; with `by`,
/// its best design at each value of that axis; and the best structure, the structures'
/// recommendations answered as designs are.
fn structures(cx: &Context<'_>, scored: &Scored, decision: &mut Decision) {
    let (sweep, spec, set) = (cx.sweep, cx.spec, &cx.set);
    for (structure, members) in spec.structures.iter().zip(&set.members) {
        let members = members.clone();
        let covered = scored
            .reference
            .envelope
            .iter()
            .filter(|&&c| members.iter().any(|&d| cx.cell(&scored.cells, d, c).meets))
            .count();
        let mut by_value = Vec::new();
        if let Some(axis) = &spec.by {
            let k = sweep.axis_of(axis).expect("`by` is a design axis");
            for &v in &sweep.axes[k].values {
                let at: Vec<usize> = members
                    .iter()
                    .copied()
                    .filter(|&d| cx.values(d).get(axis) == Some(v))
                    .collect();
                let best = scored
                    .best_of(cx, &at)
                    .and_then(|(r, _)| r.into_iter().next());
                let (f_em, mean_p_ctrl, em_saturated_max) =
                    best.as_ref().map_or((f64::NAN, f64::NAN, f64::NAN), |e| {
                        scored.means(cx, e.design)
                    });
                by_value.push(ByValue {
                    value: v,
                    best,
                    f_em,
                    mean_p_ctrl,
                    em_saturated_max,
                });
            }
        }
        let (recommended, near_equivalent) = scored.best_of(cx, &members).unwrap_or_default();
        let actuator = recommended.first().map(|e| scored.actuator(cx, e.design));
        let same_at_half = scored.scores_half.as_ref().map(|h| {
            let at = |s: &[DesignScores]| scored.answer_among(cx, &members, s).map(|a| a.0);
            at(h) == at(&scored.scores)
        });
        let edges = match recommended.first() {
            Some(r) => ends(&near_equivalent, r.design, &set.lists(sweep, structure)),
            None => Vec::new(),
        };
        decision.structures.push(StructureAnswer {
            name: structure.name.clone(),
            designs: members.len(),
            covered,
            covered_share: covered as f64 / scored.reference.envelope.len().max(1) as f64,
            no_answer: recommended.is_empty().then(|| {
                "none of its designs meets the requirements at any envelope condition".into()
            }),
            recommended,
            near_equivalent,
            actuator,
            same_at_half,
            edges,
            by_value,
            members,
        });
    }
    let firsts: Vec<(usize, DesignScores)> = decision
        .structures
        .iter()
        .enumerate()
        .filter_map(|(n, st)| st.recommended.first().map(|e| (n, e.scores)))
        .collect();
    let first_scores: Vec<DesignScores> = firsts.iter().map(|x| x.1).collect();
    if let Some(a) = answer(&first_scores, &spec.objective) {
        decision.best_structures = a
            .recommended
            .iter()
            .map(|&k| decision.structures[firsts[k].0].name.clone())
            .collect();
    }
}

/// Stage 5: the pattern search from `start`, each round's candidates at every envelope
/// condition one ensemble, off the grid (no design index).
fn search(
    cx: &Context<'_>,
    scored: &Scored,
    start: &DesignEntry,
    goal: &SearchGoal<'_>,
    cost: &mut DecisionCost,
) -> Result<PatternSearch, BackendError> {
    pattern_search(
        cx.sweep,
        &cx.sweep.design_axes(),
        start,
        goal,
        &mut |candidates: &[Vec<f64>], cost: &mut StageCost| {
            let completed: Vec<Vec<f64>> = candidates.iter().map(|c| cx.set.completed(c)).collect();
            let cells = scored.evaluate(cx, &completed, None, &|_| {}, cx.backend, cost)?;
            Ok(cells
                .iter()
                .map(|c| scored.score_cells(cx, OFF_GRID, c))
                .collect())
        },
        &mut cost.search,
    )
}

/// Stage 6: the margins of the checked set and of each structure's recommendation on the
/// grid (margins are bisected along the grid's axes).
fn margins(
    cx: &Context<'_>,
    scored: &Scored,
    checked: &[DesignEntry],
    decision: &mut Decision,
) -> Result<(), BackendError> {
    let t0 = Instant::now();
    let mut designs: Vec<usize> = checked.iter().map(|e| e.design).collect();
    for st in &decision.structures {
        if let Some(e) = st.recommended.first() {
            if e.design < cx.set.grid && !designs.contains(&e.design) {
                designs.push(e.design);
            }
        }
    }
    let envelope: BTreeSet<usize> = scored.reference.envelope.iter().copied().collect();
    let (m, c) = find_margins(
        cx.sweep,
        cx.spec,
        cx.thresholds,
        cx.backend,
        &designs,
        &|c| envelope.contains(&c),
    )?;
    add(&mut decision.cost.margins, c);
    decision.margins = Some(m);
    decision.cost.margins.seconds = since(t0);
    Ok(())
}

/// Stage 7: the checked set under variants of the runs (`variants`): with
/// `confidence.numerics`, t_s/2, 2·t_s and (on the CPU in f64) f32; with `confidence.model`,
/// each draw of the open parameters.
fn confidence(
    cx: &Context<'_>,
    scored: &Scored,
    checked: &[DesignEntry],
    decision: &mut Decision,
) -> Result<(), BackendError> {
    let t0 = Instant::now();
    let checked_designs: Vec<usize> = checked.iter().map(|e| e.design).collect();
    let checked_values: Vec<Vec<f64>> = checked
        .iter()
        .map(|e| cx.set.values(cx.sweep, e.design))
        .collect();
    let cost = &mut decision.cost.confidence;
    let mut run = |tweak: &dyn Fn(&mut Params), backend: &Backend, variant: String| {
        let cells = scored.evaluate(
            cx,
            &checked_values,
            Some(&checked_designs),
            tweak,
            backend,
            cost,
        )?;
        let s: Vec<DesignScores> = cells
            .iter()
            .zip(checked)
            .map(|(c, e)| scored.score_cells(cx, e.design, c))
            .collect();
        let mut check = judge_set(variant, &s, &cx.spec.objective);
        check.best = check.best_position.map(|k| checked[k].values.clone());
        Ok::<_, BackendError>(check)
    };
    let mut numerics = Vec::new();
    if cx.spec.numerics {
        for (variant, tweak) in [
            ("t_s/2", &half_sample_period as &dyn Fn(&mut Params)),
            ("2·t_s", &double_sample_period),
        ] {
            numerics.push(run(tweak, cx.backend, variant.into())?);
        }
        if matches!(cx.backend, Backend::Cpu(Precision::F64)) {
            numerics.push(run(&|_| {}, &Backend::Cpu(Precision::F32), "f32".into())?);
        }
    }
    let mut model = None;
    if let Some(m) = &cx.spec.model {
        let names = open_parameters(cx.sweep);
        let mut stays = vec![0usize; checked.len()];
        let mut rec = 0usize;
        for i in 0..m.draws {
            let tweak = |p: &mut Params| jitter(p, &names, m.jitter, i);
            let j = run(&tweak, cx.backend, format!("draw {i}"))?;
            for (s, &k) in stays.iter_mut().zip(&j.stays) {
                *s += k as usize;
            }
            rec += j.recommendation_stays as usize;
        }
        model = Some(ModelConfidence {
            draws: m.draws,
            jitter: m.jitter,
            parameters: names,
            stays_share: stays.iter().map(|&s| s as f64 / m.draws as f64).collect(),
            recommendation_share: rec as f64 / m.draws as f64,
        });
    }
    decision.confidence.numerics = numerics;
    decision.confidence.model = model;
    decision.cost.confidence.seconds = since(t0);
    Ok(())
}

fn since(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64()
}

fn add(cost: &mut StageCost, h: HorizonCost) {
    cost.runs += h.runs;
    cost.instance_steps += h.instance_steps;
}

/// One line per end of a value list the set `near` (the recommendation `rec` among it) reaches:
/// which of its designs lie there. `lists` are (parameter, its values in order): the grid's
/// axes, or a structure's lists.
fn ends(near: &[DesignEntry], rec: usize, lists: &[(String, Vec<f64>)]) -> Vec<String> {
    let mut out = Vec::new();
    for (param, values) in lists {
        if values.len() < 2 {
            continue;
        }
        for (end, j) in [("first", 0), ("last", values.len() - 1)] {
            let there: Vec<&DesignEntry> = near
                .iter()
                .filter(|e| e.values.get(param) == Some(values[j]))
                .collect();
            if there.is_empty() {
                continue;
            }
            let others = there.iter().filter(|e| e.design != rec).count();
            let who = match (there.iter().any(|e| e.design == rec), others) {
                (true, 0) => "the recommendation".to_string(),
                (true, n) => format!("the recommendation and {n} near-equivalent(s)"),
                (false, n) => format!("{n} near-equivalent(s)"),
            };
            out.push(format!(
                "{who} at {param} = {}, the {end} value of its axis",
                values[j]
            ));
        }
    }
    out
}

/// The middle value of `sorted` (the upper of the two middle ones for an even count; NaN for
/// none).
fn median(sorted: &[f64]) -> f64 {
    sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The designs an answer names, recommended and near-equivalent (positions in its scores, one
/// per design, so the same as design indices).
fn answer_set(a: &Answer) -> (Vec<usize>, std::collections::BTreeSet<usize>) {
    (
        a.recommended.clone(),
        a.near_equivalent.iter().copied().collect(),
    )
}
