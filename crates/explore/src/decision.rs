//! The design decision of a sweep: the `decision` section that states the design question, and
//! the pipeline that answers it with a recommended design, its near-equivalents, its margins and
//! how sure the answer is (`analysis::scores` has the scores and their formulas).
//!
//! The question is the scenario's `decision` section (`decision_spec`).
//!
//! The pipeline, each stage's cost counted (`DecisionCost`):
//! 1. **Horizon**: every cell that has not settled by the sweep's horizon (`model::settled`) is
//!    run on with its horizon doubled, up to `horizon.max_s` (default 4× the sweep's), by
//!    `explore::horizon`; the decision reads those records. The grid's own run continues them
//!    from its state at the sweep's horizon (`run::PastFirst`), so no step is run twice; a cell
//!    whose chunk came from a journal or a shard runs again from the start. Cells still unsettled at
//!    the maximum are run once more at twice it: whether the answer changes says whether the
//!    maximum is long enough.
//! 2. **Scores** of every design over the envelope, and the answer (`analysis::scores`).
//! 3. **Edges and plateaus**: a design of the set on the first or last value of a design axis
//!    is named; consecutive designs of the set along an axis are reported as a range.
//! 4. **Refinement** (`refine`, or `fre sweep --refine`): a pattern search from the
//!    recommendation over the design axes, off the grid and past its ends within the parameter
//!    table's bounds; each round's candidates, at every envelope condition, are one ensemble.
//! 5. **Margins** (`explore::margins`) of the recommendation and its near-equivalents.
//! 6. **Confidence**: the set rerun at dt/2 and, on the CPU, in f32 against f64 (`numerics`),
//!    and under draws of the scenario's open (calibrated) parameters jittered by ±`jitter`
//!    (`model`): which designs stay in the set under each.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use super::decision_designs::Designs;
use super::decision_spec::{DecisionSpec, MAX_SET_CHECKED};
use super::horizon::{run_until_settled, Extended, HorizonCost, StopReason};
use super::margins::{find_margins, Margins};
use super::sweep::Sweep;
use crate::analysis::scores::{
    answer, plateaus, score, Answer, CellOutcome, DesignScores, Objective, Reference, OFF_GRID,
};
use crate::backend::Backend;
use crate::backend::BackendError;
use fre_model::params::param_spec;
use fre_model::{validate, Params, Precision, RegimeThresholds, SummaryRecord};

pub use super::outcome::{ContinuedCost, DecisionCell};

pub use super::axis::AxisValues;

/// One design of the answer, as the products name it.
#[derive(Clone, Debug, Serialize)]
pub struct DesignEntry {
    pub design: usize,
    /// The design axes' values.
    pub values: AxisValues,
    #[serde(flatten)]
    pub scores: DesignScores,
}

/// Where the decision's pattern search (its `refine` stage: off the grid from the
/// recommendation, not the map's quadtree refinement) went and what it gained.
#[derive(Clone, Debug, Serialize)]
pub struct PatternSearch {
    pub rounds: usize,
    pub candidates: usize,
    pub from: AxisValues,
    pub to: AxisValues,
    pub from_scores: DesignScores,
    pub to_scores: DesignScores,
    /// Whether the optimum is interior: every probe around it was evaluated and is worse.
    pub interior: bool,
    /// Why the search stopped ("interior", or the bound it reached).
    pub stopped: String,
}

/// One structure's answer: its designs' coverage of the envelope, its recommendation and
/// near-equivalents, what its recommendation costs, and with `by` its best design value by
/// value of that axis.
#[derive(Clone, Debug, Serialize)]
pub struct StructureAnswer {
    pub name: String,
    /// Designs in the structure.
    pub designs: usize,
    /// Envelope conditions where some design of the structure meets the requirements, and
    /// their share of the envelope.
    pub covered: usize,
    pub covered_share: f64,
    pub recommended: Vec<DesignEntry>,
    pub near_equivalent: Vec<DesignEntry>,
    /// What its recommendation asks of its actuator.
    pub actuator: Option<Actuator>,
    /// With the numerics check: whether its recommended set is the same at dt/2 (the governor's
    /// rate held, scored against the reference recomputed there).
    pub same_at_half: Option<bool>,
    /// Its designs of the set on an end of one of its own value lists (or its axis), in words.
    pub edges: Vec<String>,
    /// With `by`: the best design of the structure at each value of that axis.
    pub by_value: Vec<ByValue>,
    /// The design indices of its designs (for the structures' picture).
    #[serde(skip)]
    pub members: Vec<usize>,
    /// Why there is no answer, when none of its designs meets the requirements anywhere.
    pub no_answer: Option<String>,
}

/// A structure's best design at one value of the `by` axis.
#[derive(Clone, Debug, Serialize)]
pub struct ByValue {
    pub value: f64,
    pub best: Option<DesignEntry>,
    /// Its mean f_EM and P_ctrl (W) over the envelope conditions it meets, and the largest share
    /// of steps its command sat at the cap there.
    pub f_em: f64,
    pub mean_p_ctrl: f64,
    pub em_saturated_max: f64,
}

/// What the recommendation asks of its actuator, over the envelope conditions where it meets
/// the requirements.
#[derive(Clone, Debug, Serialize)]
pub struct Actuator {
    /// The share of the final quarter's steps with the command at its cap: median and largest.
    pub em_saturated_median: f64,
    pub em_saturated_max: f64,
    /// Mean f_EM and mean P_ctrl, W.
    pub f_em: f64,
    pub mean_p_ctrl: f64,
}

/// Whether each design of the set stays in it under one variant of the runs.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// dt/2, f32, or a model draw.
    pub variant: String,
    /// Designs of the checked set (in set order) that stay in it under the variant.
    pub stays: Vec<bool>,
    /// Whether the recommendation is still the best of the checked set (within the tolerances).
    pub recommendation_stays: bool,
    /// The best of the checked set under the variant.
    pub best: Option<AxisValues>,
    #[serde(skip)]
    best_position: Option<usize>,
}

/// The decision's numerics check: every design at every envelope condition rerun at dt/2 with
/// the governor's sample period held (the plant's step refined, the controller unchanged), the
/// reference (per-condition best and worst, the envelope) recomputed there.
#[derive(Clone, Debug, Default, Serialize)]
pub struct DtCheck {
    /// The sweep's dt and the governor's sample period it holds, s.
    pub dt_s: f64,
    pub t_s_s: f64,
    /// Conditions of the envelope at dt/2 (of the envelope at dt).
    pub envelope_at_half: usize,
    /// The scores' numerical uncertainty |score at dt − score at dt/2| over the designs that
    /// meet somewhere: median and largest; and the recommendation's.
    pub median_uncertainty: f64,
    pub max_uncertainty: f64,
    pub recommended_uncertainty: f64,
    /// The recommended set at dt and at dt/2 (the same uncertainty rule at both), and whether
    /// they are the same set.
    pub recommended_at_dt: Vec<AxisValues>,
    pub recommended_at_half: Vec<AxisValues>,
    pub same_set: bool,
    /// Designs in the recommendation only because their gap to its best score lies inside
    /// their combined uncertainty.
    pub joined_by_uncertainty: usize,
}

/// How sure the answer is.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Confidence {
    /// Cells the decision ran longer, where they end, and whether doubling the maximum changes
    /// the answer.
    pub horizon: HorizonCheck,
    /// The numerics check (`confidence.numerics`), over the whole grid.
    pub dt_check: Option<DtCheck>,
    /// The checked set under f32 (CPU), and under the governor's rate halved and doubled
    /// (t_s/2, 2·t_s: a design sensitivity, not a numerics check).
    pub numerics: Vec<Check>,
    /// The share of model draws under which each design of the checked set stays in it.
    pub model: Option<ModelConfidence>,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct HorizonCheck {
    pub sweep_horizon_s: f64,
    pub max_s: f64,
    /// Cells of the grid that had not settled by the sweep's horizon (run longer).
    pub unsettled_at_sweep_horizon: usize,
    /// Cells of the structures' own designs (each run from the sweep's horizon until it
    /// settled); the counts below include them.
    pub structure_cells: usize,
    /// Cells still unsettled at the maximum.
    pub unsettled_at_max: usize,
    /// The longest horizon any cell ran to, s.
    pub longest_s: f64,
    /// Cells by the horizon they ended at, s → count.
    pub cells_by_horizon: BTreeMap<String, usize>,
    /// The answer with the cells unsettled at the maximum run to twice it: the same set?
    pub same_at_double_max: Option<bool>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ModelConfidence {
    pub draws: usize,
    pub jitter: f64,
    /// The open parameters jittered.
    pub parameters: Vec<String>,
    /// Per design of the checked set: the share of draws under which it stays in the set.
    pub stays_share: Vec<f64>,
    /// The share of draws under which the recommendation stays the best.
    pub recommendation_share: f64,
}

/// What each stage cost: runs, instance-steps and wall time.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageCost {
    pub runs: usize,
    pub instance_steps: u64,
    pub seconds: f64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct DecisionCost {
    pub horizon: StageCost,
    /// The structures' own designs (beyond the grid), each run at every condition until it
    /// settles.
    pub structures: StageCost,
    /// The numerics check: every design at every envelope condition at dt/2.
    pub numerics: StageCost,
    pub refine: StageCost,
    pub margins: StageCost,
    pub confidence: StageCost,
}

impl DecisionCost {
    /// Each stage's name in words and its cost, in pipeline order (the terminal's and the
    /// README's cost lines; the summary's keys are the fields' names).
    /// Destructured whole, so that a stage added to the struct does not compile until named here.
    pub fn stages(&self) -> [(&'static str, &'static str, &StageCost); 6] {
        let DecisionCost {
            horizon,
            structures,
            numerics,
            refine,
            margins,
            confidence,
        } = self;
        [
            ("horizon", "the horizon", horizon),
            ("structures", "the structures' own designs", structures),
            ("numerics", "the dt/2 check", numerics),
            ("refine", "the refinement", refine),
            ("margins", "the margins", margins),
            ("confidence", "the confidence checks", confidence),
        ]
    }
}

/// The decision of a sweep.
#[derive(Clone, Debug, Serialize)]
pub struct Decision {
    pub requirements: String,
    pub objective: Objective,
    pub conditions: usize,
    /// Designs answered: the grid's, then those the structures bring beyond it
    /// (`decision_designs`).
    pub designs: usize,
    pub grid_designs: usize,
    /// Conditions where some design meets the requirements.
    pub envelope: usize,
    /// Why there is no answer, when there is none.
    pub no_answer: Option<String>,
    #[serde(skip)]
    pub answer: Option<Answer>,
    /// The recommended design(s): more than one only when they tie exactly or differ by less
    /// than their combined numerical uncertainty.
    pub recommended: Vec<DesignEntry>,
    /// Every design within the tolerances of the recommendation, the recommended first.
    pub near_equivalent: Vec<DesignEntry>,
    /// Designs of the set on an end of a design axis, in words.
    pub edges: Vec<String>,
    /// Runs of consecutive designs of the set along an axis, in words.
    pub plateaus: Vec<String>,
    pub refinement: Option<PatternSearch>,
    /// What the (first) recommended design asks of its actuator.
    pub actuator: Option<Actuator>,
    /// Each structure of the decision answered on its own, against the same envelope and
    /// reference (`decision.structures`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub structures: Vec<StructureAnswer>,
    /// The best structure(s): the names whose recommendations answer the decision's question
    /// best, scored as designs are (more than one only inside their numerical uncertainty).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub best_structures: Vec<String>,
    /// The design axis the structures are also answered along, value by value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub by: Option<String>,
    pub margins: Option<Margins>,
    pub confidence: Confidence,
    pub cost: DecisionCost,
    /// Every design's scores (decision.csv), by design index.
    #[serde(skip)]
    pub scores: Vec<DesignScores>,
    /// Every cell as the decision read it (decision_cells.csv): the grid's by grid index, then
    /// those of the designs beyond it (`Designs::cell`).
    #[serde(skip)]
    pub cells: Vec<DecisionCell>,
    /// The designs answered and where their cells are.
    #[serde(skip)]
    pub design_set: Designs,
}

/// The cell of `p` (its `t_end` ignored) as a run until settled left it: judged at the horizon
/// it stopped at, with that horizon and the reason.
pub fn decision_cell(
    spec: &DecisionSpec,
    e: &Extended,
    p: &Params,
    th: &RegimeThresholds,
) -> DecisionCell {
    let at = Params {
        t_end: e.t_end_s,
        ..p.clone()
    };
    DecisionCell {
        cell: cell_of(spec, &e.record, &at, th),
        t_end_s: e.t_end_s,
        stop: e.stop,
    }
}

/// A cell's objectives and whether it meets the requirements, from its record.
pub fn cell_of(
    spec: &DecisionSpec,
    r: &SummaryRecord,
    p: &Params,
    th: &RegimeThresholds,
) -> CellOutcome {
    let ok = r.is_ok();
    CellOutcome {
        meets: spec.meets(r, p, th),
        e_ctrl: if ok { r.e_em } else { f64::NAN },
        p_ctrl: if ok { r.p_em_w2 } else { f64::NAN },
        eps_omega: if ok { r.eps_omega } else { f64::NAN },
        f_em: if ok { r.f_em() } else { f64::NAN },
        em_saturated: if ok {
            r.em_saturated_fraction
        } else {
            f64::NAN
        },
    }
}

fn since(t0: Instant) -> f64 {
    t0.elapsed().as_secs_f64()
}

fn add(cost: &mut StageCost, h: HorizonCost) {
    cost.runs += h.runs;
    cost.instance_steps += h.instance_steps;
}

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

/// Answers the decision (module docs).
pub fn decide(input: &DecisionInput<'_>) -> Result<Decision, BackendError> {
    let DecisionInput {
        sweep,
        spec,
        thresholds,
        backend,
        ..
    } = *input;
    let design_axes = sweep.design_axes();
    let set = Designs::of(sweep, &spec.structures);
    let designs = set.len();
    let conditions = sweep.count_over(&sweep.conditions);
    let design_values = |d: usize| set.named(sweep, d);
    let mut cost = DecisionCost::default();

    // 1. Horizon: the unsettled cells, run longer.
    let t0 = Instant::now();
    let mut cells: Vec<DecisionCell> = input
        .cells
        .iter()
        .map(|&cell| DecisionCell {
            cell,
            t_end_s: sweep.base.t_end,
            stop: StopReason::Settled,
        })
        .collect();
    let unsettled: Vec<usize> = (0..sweep.len()).filter(|&i| !input.settled[i]).collect();
    // Cells `indices` (of the grid or beyond it), run until settled from `t_end(i)` up to
    // `max_s`.
    let extend =
        |indices: &[usize], t_end: &dyn Fn(usize) -> f64, max_s: f64, cost: &mut StageCost| {
            let params: Vec<Params> = indices
                .iter()
                .map(|&i| {
                    let mut p = set.point(sweep, i);
                    p.t_end = t_end(i).min(max_s);
                    p
                })
                .collect();
            let (ext, c) = run_until_settled(&params, max_s, thresholds, backend)?;
            add(cost, c);
            Ok::<_, BackendError>(
                indices
                    .iter()
                    .zip(params)
                    .zip(ext)
                    .map(|((&i, p), e)| (i, decision_cell(spec, &e, &p, thresholds)))
                    .collect::<Vec<_>>(),
            )
        };
    let base_t = sweep.base.t_end;
    if spec.horizon_max_s > base_t {
        // The cells the grid's own run continued are taken as they are; the others (a
        // resumed sweep's journaled chunks, a merge of shards) run again from the start.
        let mut rerun = Vec::new();
        for &i in &unsettled {
            match input.continued.get(i).copied().flatten() {
                Some(c) => cells[i] = c,
                None => rerun.push(i),
            }
        }
        cost.horizon.runs += input.continued_cost.runs;
        cost.horizon.instance_steps += input.continued_cost.instance_steps;
        for (i, c) in extend(
            &rerun,
            &|_| 2.0 * base_t,
            spec.horizon_max_s,
            &mut cost.horizon,
        )? {
            cells[i] = c;
        }
    } else {
        for &i in &unsettled {
            cells[i].stop = StopReason::Max;
        }
    }
    cost.horizon.seconds = since(t0) + input.continued_cost.seconds;

    // 1b. The structures' own designs: each at every condition from the sweep's horizon until
    // it settles, as the grid's cells were (one continued run each).
    if !set.beyond.is_empty() {
        let t0 = Instant::now();
        let beyond: Vec<usize> = (sweep.len()..set.cells()).collect();
        let max_s = spec.horizon_max_s.max(base_t);
        let run = extend(&beyond, &|_| base_t, max_s, &mut cost.structures)?;
        cells.extend(run.into_iter().map(|(_, c)| c));
        cost.structures.seconds = since(t0);
    }

    // 2. Scores and the answer.
    let cells_of_designs = |cells: &[DecisionCell]| {
        let cells = cells.to_vec();
        let set = &set;
        move |d: usize, c: usize| cells[set.cell(sweep, d, c)].cell
    };
    let at = cells_of_designs(&cells);
    let reference = Reference::of(designs, conditions, &at);
    let all_scores =
        |at: &dyn Fn(usize, usize) -> CellOutcome, reference: &Reference| -> Vec<DesignScores> {
            (0..designs)
                .map(|d| {
                    score(d, reference, &spec.objective, &|k| {
                        at(d, reference.envelope[k])
                    })
                })
                .collect()
        };
    // The cells of a design (values over `set.params`) at every envelope condition, run until
    // settled: what refinement and confidence evaluate, as one ensemble per call. A design of
    // the set (`known`: its index per design) starts each cell at the horizon its cell settled
    // at, one off the grid at the sweep's.
    let evaluate = |designs_values: &[Vec<f64>],
                    known: Option<&[usize]>,
                    tweak: &dyn Fn(&mut Params),
                    backend: &Backend,
                    cost: &mut StageCost|
     -> Result<Vec<Vec<CellOutcome>>, BackendError> {
        let mut params = Vec::new();
        for (n, values) in designs_values.iter().enumerate() {
            for &c in &reference.envelope {
                let mut p = set.point_of(sweep, values, c);
                if let Some(known) = known {
                    p.t_end = cells[set.cell(sweep, known[n], c)].t_end_s;
                }
                tweak(&mut p);
                params.push(p);
            }
        }
        let (ext, c) = run_until_settled(&params, spec.horizon_max_s, thresholds, backend)?;
        add(cost, c);
        let n = reference.envelope.len();
        Ok(ext
            .chunks(n.max(1))
            .zip(params.chunks(n.max(1)))
            .map(|(es, ps)| {
                es.iter()
                    .zip(ps)
                    .map(|(e, p)| {
                        let p = Params {
                            t_end: e.t_end_s,
                            ..p.clone()
                        };
                        cell_of(spec, &e.record, &p, thresholds)
                    })
                    .collect()
            })
            .collect())
    };
    let mut scores = all_scores(&at, &reference);

    // 2b. Numerics: every design at every envelope condition at dt/2 with the governor's
    // sample period held, scored against the reference recomputed there; each score's
    // numerical uncertainty is the change, and designs closer than their combined uncertainty
    // are never ordered (`analysis::scores::answer`).
    let dt_check = if spec.numerics {
        let t0 = Instant::now();
        let all: Vec<usize> = (0..designs).collect();
        let values: Vec<Vec<f64>> = all.iter().map(|&d| set.values(sweep, d)).collect();
        let half = evaluate(
            &values,
            Some(&all),
            &refine_plant,
            backend,
            &mut cost.numerics,
        )?;
        let at_half = |d: usize, k: usize| half[d][k];
        let ref_half = Reference::of(designs, reference.envelope.len(), &at_half);
        let mut scores_half = all_scores(&at_half, &ref_half);
        for (s, h) in scores.iter_mut().zip(scores_half.iter_mut()) {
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
        cost.numerics.seconds = since(t0);
        Some((scores_half, ref_half.envelope.len()))
    } else {
        None
    };
    // The answer is over the grid's designs; the structures' own designs join the envelope,
    // the reference and the structures' answers.
    let found = answer(&scores[..set.grid], &spec.objective);
    let scores_half: Option<Vec<DesignScores>> = dt_check.as_ref().map(|x| x.0.clone());

    let dt_check = dt_check.map(|(scores_half, envelope_at_half)| {
        let named = |a: &Option<Answer>| -> Vec<AxisValues> {
            a.as_ref().map_or_else(Vec::new, |a| {
                a.recommended
                    .iter()
                    .map(|&k| design_values(scores[k].design))
                    .collect()
            })
        };
        let found_half = answer(&scores_half[..set.grid], &spec.objective);
        let mut u: Vec<f64> = scores
            .iter()
            .filter(|s| s.meets > 0)
            .filter_map(|s| s.uncertainty)
            .collect();
        u.sort_by(f64::total_cmp);
        let set = |a: &Option<Answer>| a.as_ref().map(|a| a.recommended.clone());
        DtCheck {
            dt_s: sweep.base.dt,
            t_s_s: sweep.base.sample_period(),
            envelope_at_half,
            median_uncertainty: median(&u),
            max_uncertainty: u.last().copied().unwrap_or(f64::NAN),
            recommended_uncertainty: found
                .as_ref()
                .and_then(|a| scores[a.recommended[0]].uncertainty)
                .unwrap_or(f64::NAN),
            recommended_at_dt: named(&found),
            recommended_at_half: named(&found_half),
            same_set: set(&found) == set(&found_half),
            joined_by_uncertainty: found.as_ref().map_or(0, |a| {
                a.recommended
                    .iter()
                    .filter(|&&k| scores[k].score != a.best_score)
                    .count()
            }),
        }
    });

    let mut horizon = HorizonCheck {
        sweep_horizon_s: base_t,
        max_s: spec.horizon_max_s,
        unsettled_at_sweep_horizon: unsettled.len(),
        structure_cells: cells.len() - sweep.len(),
        unsettled_at_max: cells.iter().filter(|c| c.stop == StopReason::Max).count(),
        longest_s: cells.iter().map(|c| c.t_end_s).fold(0.0, f64::max),
        cells_by_horizon: BTreeMap::new(),
        same_at_double_max: None,
    };
    for c in &cells {
        *horizon
            .cells_by_horizon
            .entry(format!("{}", c.t_end_s))
            .or_default() += 1;
    }
    // Doubling the maximum: the cells still unsettled at it, run to twice it.
    if horizon.unsettled_at_max > 0 && spec.horizon_max_s > base_t {
        let t0 = Instant::now();
        let at_max: Vec<usize> = (0..cells.len())
            .filter(|&i| cells[i].stop == StopReason::Max)
            .collect();
        let mut doubled = cells.clone();
        let max2 = 2.0 * spec.horizon_max_s;
        for (i, c) in extend(
            &at_max,
            &|i| 2.0 * cells[i].t_end_s,
            max2,
            &mut cost.horizon,
        )? {
            doubled[i] = c;
        }
        let at2 = cells_of_designs(&doubled);
        let ref2 = Reference::of(designs, conditions, &at2);
        let answer2 = answer(&all_scores(&at2, &ref2)[..set.grid], &spec.objective);
        horizon.same_at_double_max =
            Some(answer2.as_ref().map(answer_set) == found.as_ref().map(answer_set));
        cost.horizon.seconds += since(t0);
    } else if spec.horizon_max_s > base_t {
        // Nothing is unsettled at the maximum: doubling it runs nothing and changes nothing.
        horizon.same_at_double_max = Some(true);
    }

    let entry = |k: usize| DesignEntry {
        design: scores[k].design,
        values: design_values(scores[k].design),
        scores: scores[k],
    };
    let mut decision = Decision {
        requirements: spec.requirements_text(),
        objective: spec.objective.clone(),
        conditions,
        designs,
        grid_designs: set.grid,
        envelope: reference.envelope.len(),
        no_answer: None,
        answer: found.clone(),
        recommended: Vec::new(),
        near_equivalent: Vec::new(),
        edges: Vec::new(),
        plateaus: Vec::new(),
        refinement: None,
        actuator: None,
        structures: Vec::new(),
        best_structures: Vec::new(),
        by: spec.by.clone(),
        margins: None,
        confidence: Confidence {
            horizon,
            dt_check,
            ..Default::default()
        },
        cost,
        scores: scores.clone(),
        cells: cells.clone(),
        design_set: set.clone(),
    };
    let Some(ans) = found else {
        decision.no_answer = Some(format!(
            "no design meets the requirements ({}) at any of the {conditions} conditions: there \
             is no envelope and no recommendation",
            spec.requirements_text()
        ));
        return Ok(decision);
    };
    decision.recommended = ans.recommended.iter().map(|&k| entry(k)).collect();
    decision.near_equivalent = ans.near_equivalent.iter().map(|&k| entry(k)).collect();

    // 3. Edges and plateaus of the set.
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
        let k = design_axes[p.axis];
        let a = &sweep.axes[k];
        let others = design_values(p.first_design).without(&a.param);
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

    // Each structure on its own, against the same envelope and reference.
    // The cells of design `d` at the envelope conditions where it meets the requirements.
    let met = |d: usize| -> Vec<CellOutcome> {
        reference
            .envelope
            .iter()
            .map(|&c| cells[set.cell(sweep, d, c)].cell)
            .filter(|c| c.meets)
            .collect()
    };
    let means = |d: usize| {
        let met = met(d);
        let n = met.len().max(1) as f64;
        (
            met.iter().map(|c| c.f_em).sum::<f64>() / n,
            met.iter().map(|c| c.p_ctrl).sum::<f64>() / n,
            met.iter().map(|c| c.em_saturated).fold(f64::NAN, f64::max),
        )
    };
    let actuator_of = |d: usize| {
        let mut sat: Vec<f64> = met(d).iter().map(|c| c.em_saturated).collect();
        sat.sort_by(f64::total_cmp);
        let (f_em, mean_p_ctrl, em_saturated_max) = means(d);
        Actuator {
            em_saturated_median: median(&sat),
            em_saturated_max,
            f_em,
            mean_p_ctrl,
        }
    };
    decision.actuator = Some(actuator_of(decision.recommended[0].design));
    // The answer among `members` under `scores`: the recommended and near-equivalent designs.
    let answer_among = |members: &[usize], scores: &[DesignScores]| {
        let s: Vec<DesignScores> = members.iter().map(|&d| scores[d]).collect();
        answer(&s, &spec.objective).map(|a| {
            let pick = |ks: &[usize]| ks.iter().map(|&k| members[k]).collect::<Vec<_>>();
            (pick(&a.recommended), pick(&a.near_equivalent))
        })
    };
    let best_of = |members: &[usize]| {
        answer_among(members, &scores).map(|(r, n)| {
            let entries = |ds: Vec<usize>| ds.into_iter().map(entry).collect::<Vec<_>>();
            (entries(r), entries(n))
        })
    };
    for (structure, members) in spec.structures.iter().zip(&set.members) {
        let members = members.clone();
        let covered = reference
            .envelope
            .iter()
            .filter(|&&c| {
                members
                    .iter()
                    .any(|&d| cells[set.cell(sweep, d, c)].cell.meets)
            })
            .count();
        let mut by_value = Vec::new();
        if let Some(axis) = &spec.by {
            let k = sweep.axis_of(axis).expect("`by` is a design axis");
            for &v in &sweep.axes[k].values {
                let at: Vec<usize> = members
                    .iter()
                    .copied()
                    .filter(|&d| design_values(d).get(axis) == Some(v))
                    .collect();
                let best = best_of(&at).and_then(|(r, _)| r.into_iter().next());
                let (f_em, mean_p_ctrl, em_saturated_max) = best
                    .as_ref()
                    .map_or((f64::NAN, f64::NAN, f64::NAN), |e| means(e.design));
                by_value.push(ByValue {
                    value: v,
                    best,
                    f_em,
                    mean_p_ctrl,
                    em_saturated_max,
                });
            }
        }
        let (recommended, near_equivalent) = best_of(&members).unwrap_or_default();
        let actuator = recommended.first().map(|e| actuator_of(e.design));
        let same_at_half = scores_half.as_ref().map(|h| {
            let at = |s: &[DesignScores]| answer_among(&members, s).map(|a| a.0);
            at(h) == at(&scores)
        });
        let edges = match recommended.first() {
            Some(r) => ends(&near_equivalent, r.design, &set.lists(sweep, structure)),
            None => Vec::new(),
        };
        decision.structures.push(StructureAnswer {
            name: structure.name.clone(),
            designs: members.len(),
            covered,
            covered_share: covered as f64 / reference.envelope.len().max(1) as f64,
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
    // The best structure: the structures' recommendations answered as designs are.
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

    let score_cells =
        |d: usize, cells: &[CellOutcome]| score(d, &reference, &spec.objective, &|k| cells[k]);

    // 4. Refinement.
    if let Some(rounds) = spec.refine_rounds {
        let t0 = Instant::now();
        decision.refinement = Some(refine(
            sweep,
            &design_axes,
            &decision.recommended[0],
            &RefineGoal {
                rounds,
                objective: &spec.objective,
                best_share: ans.best_share,
            },
            &mut |candidates: &[Vec<f64>], cost: &mut StageCost| {
                let completed: Vec<Vec<f64>> =
                    candidates.iter().map(|c| set.completed(c)).collect();
                let cells = evaluate(&completed, None, &|_| {}, backend, cost)?;
                // Off the grid: no design index.
                Ok(cells.iter().map(|c| score_cells(OFF_GRID, c)).collect())
            },
            &mut decision.cost.refine,
        )?);
        decision.cost.refine.seconds = since(t0);
    }

    // The set whose margins and confidence are checked.
    let checked: Vec<&DesignEntry> = decision
        .near_equivalent
        .iter()
        .take(MAX_SET_CHECKED)
        .collect();
    let checked_designs: Vec<usize> = checked.iter().map(|e| e.design).collect();
    let checked_values: Vec<Vec<f64>> = checked
        .iter()
        .map(|e| set.values(sweep, e.design))
        .collect();

    // 5. Margins.
    if spec.margins {
        let t0 = Instant::now();
        let mut designs: Vec<usize> = checked.iter().map(|e| e.design).collect();
        // Margins are bisected along the grid's axes: for the grid's designs.
        for st in &decision.structures {
            if let Some(e) = st.recommended.first() {
                if e.design < set.grid && !designs.contains(&e.design) {
                    designs.push(e.design);
                }
            }
        }
        let envelope: std::collections::BTreeSet<usize> =
            reference.envelope.iter().copied().collect();
        let (m, c) = find_margins(sweep, spec, thresholds, backend, &designs, &|c| {
            envelope.contains(&c)
        })?;
        add(&mut decision.cost.margins, c);
        decision.margins = Some(m);
        decision.cost.margins.seconds = since(t0);
    }

    // 6. Confidence: the checked set under variants of the runs.
    let t0 = Instant::now();
    let judge = |variant: String, cells: &[Vec<CellOutcome>]| {
        let s: Vec<DesignScores> = cells
            .iter()
            .zip(&checked)
            .map(|(c, e)| score_cells(e.design, c))
            .collect();
        let mut check = judge_set(variant, &s, &spec.objective);
        check.best = check.best_position.map(|k| checked[k].values.clone());
        check
    };
    if spec.numerics {
        for (variant, tweak) in [
            ("t_s/2", &half_sample_period as &dyn Fn(&mut Params)),
            ("2·t_s", &double_sample_period),
        ] {
            let c = evaluate(
                &checked_values,
                Some(&checked_designs),
                tweak,
                backend,
                &mut decision.cost.confidence,
            )?;
            decision.confidence.numerics.push(judge(variant.into(), &c));
        }
        if matches!(backend, Backend::Cpu(Precision::F64)) {
            let f32 = Backend::Cpu(Precision::F32);
            let c = evaluate(
                &checked_values,
                Some(&checked_designs),
                &|_| {},
                &f32,
                &mut decision.cost.confidence,
            )?;
            decision.confidence.numerics.push(judge("f32".into(), &c));
        }
    }
    if let Some(m) = &spec.model {
        let names = open_parameters(sweep);
        let mut stays = vec![0usize; checked.len()];
        let mut rec = 0usize;
        for i in 0..m.draws {
            let tweak = |p: &mut Params| jitter(p, &names, m.jitter, i);
            let c = evaluate(
                &checked_values,
                Some(&checked_designs),
                &tweak,
                backend,
                &mut decision.cost.confidence,
            )?;
            let j = judge(format!("draw {i}"), &c);
            for (s, &k) in stays.iter_mut().zip(&j.stays) {
                *s += k as usize;
            }
            rec += j.recommendation_stays as usize;
        }
        decision.confidence.model = Some(ModelConfidence {
            draws: m.draws,
            jitter: m.jitter,
            parameters: names,
            stays_share: stays.iter().map(|&s| s as f64 / m.draws as f64).collect(),
            recommendation_share: rec as f64 / m.draws as f64,
        });
    }
    decision.cost.confidence.seconds = since(t0);
    Ok(decision)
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

/// The numerics check's variant of a cell: dt halved, the governor's sample period held (so
/// that only the plant's step is refined; MODEL.md "The governor as a sampled controller").
pub fn refine_plant(p: &mut Params) {
    let t_s = p.sample_period();
    p.dt /= 2.0;
    p.t_s = Some(t_s);
}

/// The governor's sample period halved (dt halved with it where t_s/2 is not a whole multiple
/// of dt): the controller run twice as fast, a design sensitivity.
fn half_sample_period(p: &mut Params) {
    let t_s = p.sample_period();
    if !p.steps_per_sample().is_multiple_of(2) {
        p.dt /= 2.0;
    }
    p.t_s = Some(t_s / 2.0);
}

/// The governor's sample period doubled, the plant's step unchanged.
fn double_sample_period(p: &mut Params) {
    p.t_s = Some(2.0 * p.sample_period());
}

/// The designs an answer names, recommended and near-equivalent (positions in its scores, one
/// per design, so the same as design indices).
fn answer_set(a: &Answer) -> (Vec<usize>, std::collections::BTreeSet<usize>) {
    (
        a.recommended.clone(),
        a.near_equivalent.iter().copied().collect(),
    )
}

/// Which of `scores` (the checked set, the recommendation first) stay in the set: within the
/// tolerances of the best of them under this variant.
fn judge_set(variant: String, scores: &[DesignScores], o: &Objective) -> Check {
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

/// The parameters the scenario's notes call open (its calibrated values), numeric and not swept.
fn open_parameters(sweep: &Sweep) -> Vec<String> {
    sweep
        .open_parameters
        .iter()
        .filter(|n| sweep.axis_of(n).is_none())
        .cloned()
        .collect()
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

/// Whether candidate `a` beats the current point `b` by the answer's own rule: a design
/// competes when its share is within the share tolerance of the best share seen (`best_share`:
/// the grid's, raised by any candidate), and among those that compete the least score wins.
fn better(a: &DesignScores, b: &DesignScores, best_share: f64, o: &Objective) -> bool {
    let competes = |s: &DesignScores| s.share >= best_share - o.share_tolerance;
    competes(a) && (!competes(b) || a.score < b.score - 1e-12)
}

/// What the refinement searches for: `rounds` at most, by the answer's `objective`, against
/// the grid's best share.
struct RefineGoal<'a> {
    rounds: usize,
    objective: &'a Objective,
    best_share: f64,
}

/// Scores candidate designs (their design-axis values) at every envelope condition, as one
/// ensemble, counting the runs into the stage's cost.
type Evaluate<'a> =
    dyn FnMut(&[Vec<f64>], &mut StageCost) -> Result<Vec<DesignScores>, BackendError> + 'a;

/// The pattern search of the refinement: from `start`, probe ± the step along each design axis
/// (one ensemble per round), move to the best probe that beats the current point ([`better`]:
/// the answer's own rule, so that the search never trades score for share within the
/// tolerance, nor drifts out of it), else halve
/// the step; stop after `rounds`, or when the step is below 1/8 of the grid's, or when no probe
/// is valid. The axes extend past the grid's ends up to the parameter table's bounds (and
/// `validate`).
fn refine(
    sweep: &Sweep,
    design_axes: &[usize],
    start: &DesignEntry,
    goal: &RefineGoal<'_>,
    eval: &mut Evaluate<'_>,
    cost: &mut StageCost,
) -> Result<PatternSearch, BackendError> {
    let (rounds, objective, grid_best_share) = (goal.rounds, goal.objective, goal.best_share);
    let names: Vec<&str> = design_axes
        .iter()
        .map(|&k| sweep.axes[k].param.as_str())
        .collect();
    let grid_step: Vec<f64> = design_axes
        .iter()
        .map(|&k| {
            let v = &sweep.axes[k].values;
            v.windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .filter(|d| *d > 0.0)
                .fold(f64::INFINITY, f64::min)
        })
        // An axis of one value has no spacing to refine by (a step of one unit would be a
        // guess, ±1 m² of a_vane): it is held where the grid has it.
        .map(|s| if s.is_finite() { s } else { 0.0 })
        .collect();
    let mut step = grid_step.clone();
    let mut at: Vec<f64> = names
        .iter()
        .map(|n| start.values.get(n).expect("a design axis"))
        .collect();
    let mut best = start.scores;
    let mut best_share = grid_best_share.max(best.share);
    let (mut done, mut candidates) = (0, 0);
    let mut interior = false;
    let mut stopped = format!("{rounds} rounds");
    let valid = |x: &[f64]| {
        let mut p = sweep.base.clone();
        for (n, &v) in names.iter().zip(x) {
            if p.set_numeric(n, v).is_err() {
                return false;
            }
            if param_spec(n).is_some_and(|s| s.bound.check(v).is_err()) {
                return false;
            }
        }
        validate(&p).is_ok()
    };
    while done < rounds {
        let mut probes = Vec::new();
        let mut blocked = Vec::new();
        for k in (0..names.len()).filter(|&k| grid_step[k] > 0.0) {
            for sign in [-1.0, 1.0] {
                let mut x = at.clone();
                x[k] += sign * step[k];
                if valid(&x) {
                    probes.push(x);
                } else {
                    blocked.push(format!("{} = {} is outside its range", names[k], x[k]));
                }
            }
        }
        if probes.is_empty() {
            stopped = "no valid probe".into();
            break;
        }
        candidates += probes.len();
        let s = eval(&probes, cost)?;
        done += 1;
        best_share = s.iter().map(|x| x.share).fold(best_share, f64::max);
        let winner = (0..probes.len())
            .filter(|&i| better(&s[i], &best, best_share, objective))
            .min_by(|&i, &j| s[i].score.total_cmp(&s[j].score));
        match winner {
            Some(i) => {
                at = probes[i].clone();
                best = s[i];
            }
            None if blocked.is_empty() => {
                if step.iter().zip(&grid_step).all(|(s, g)| *s <= g / 8.0) {
                    interior = true;
                    stopped = "interior: every probe around it is worse".into();
                    break;
                }
                step.iter_mut().for_each(|s| *s /= 2.0);
            }
            None => {
                if step.iter().zip(&grid_step).all(|(s, g)| *s <= g / 8.0) {
                    stopped = format!("range end: {}", blocked.join("; "));
                    break;
                }
                step.iter_mut().for_each(|s| *s /= 2.0);
            }
        }
    }
    let to = AxisValues(names.iter().map(|n| n.to_string()).zip(at).collect());
    Ok(PatternSearch {
        rounds: done,
        candidates,
        // Over the design axes, as `to` (the values beyond them are the base's, unrefined).
        from: AxisValues(
            names
                .iter()
                .map(|n| (n.to_string(), start.values.get(n).expect("a design axis")))
                .collect(),
        ),
        to,
        from_scores: start.scores,
        to_scores: best,
        interior,
        stopped,
    })
}
