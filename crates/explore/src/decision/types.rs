//! The decision as the products read it: the answer, its designs, the structures' answers, the
//! confidence checks and what each stage cost.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::cells::DecisionCell;
use super::designs::Designs;
use super::margins::Margins;
use super::scores::{Answer, DesignScores, Objective};
use crate::axis::AxisValues;

/// One design of the answer, as the products name it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "EntryFile")]
pub struct DesignEntry {
    /// Its index (`scores.design`'s, which the products write: once).
    #[serde(skip_serializing)]
    pub design: usize,
    /// The design axes' values.
    pub values: AxisValues,
    #[serde(flatten)]
    pub scores: DesignScores,
}

/// A [`DesignEntry`] as `summary.json` holds it: its index is its scores'.
#[derive(Deserialize)]
struct EntryFile {
    values: AxisValues,
    #[serde(flatten)]
    scores: DesignScores,
}

impl From<EntryFile> for DesignEntry {
    fn from(e: EntryFile) -> Self {
        DesignEntry {
            design: e.scores.design,
            values: e.values,
            scores: e.scores,
        }
    }
}

/// Where the decision's pattern search (`search`: off the grid from the recommendation, not
/// the map's quadtree refinement) went and what it gained.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StructureAnswer {
    pub name: String,
    /// Designs in the structure.
    pub designs: usize,
    /// Envelope conditions where some design of the structure meets the requirements, and
    /// their share of the envelope.
    pub covered: usize,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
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
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ByValue {
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub value: f64,
    pub best: Option<DesignEntry>,
    /// Its mean f_EM and P_ctrl (W) over the envelope conditions it meets, and the largest share
    /// of steps its command sat at the cap there.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub f_em: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub mean_p_ctrl: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub em_saturated_max: f64,
}

/// What the recommendation asks of its actuator, over the envelope conditions where it meets
/// the requirements.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Actuator {
    /// The share of the final quarter's steps with the command at its cap: median and largest.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub em_saturated_median: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub em_saturated_max: f64,
    /// Mean f_EM and mean P_ctrl, W.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub f_em: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub mean_p_ctrl: f64,
}

/// Whether each design of the set stays in it under one variant of the runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    pub(crate) best_position: Option<usize>,
}

/// The decision's numerics check: every design at every envelope condition rerun at dt/2 with
/// the governor's sample period held (the plant's step refined, the controller unchanged), the
/// reference (per-condition best and worst, the envelope) recomputed there.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct DtCheck {
    /// The sweep's dt and the governor's sample period it holds, s.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub dt_s: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub t_s_s: f64,
    /// Conditions of the envelope at dt/2 (of the envelope at dt).
    pub envelope_at_half: usize,
    /// The scores' numerical uncertainty |score at dt − score at dt/2| over the designs that
    /// meet somewhere: median and largest; and the recommendation's.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub median_uncertainty: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub max_uncertainty: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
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
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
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

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct HorizonCheck {
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub sweep_horizon_s: f64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub max_s: f64,
    /// Cells of the grid that had not settled by the sweep's horizon (run longer).
    pub unsettled_at_sweep_horizon: usize,
    /// Cells of the structures' own designs (each run from the sweep's horizon until it
    /// settled); the counts below include them.
    pub structure_cells: usize,
    /// Cells still unsettled at the maximum.
    pub unsettled_at_max: usize,
    /// The longest horizon any cell ran to, s.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub longest_s: f64,
    /// Cells by the horizon they ended at, s → count.
    pub cells_by_horizon: BTreeMap<String, usize>,
    /// The answer with the cells unsettled at the maximum run to twice it: the same set?
    pub same_at_double_max: Option<bool>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ModelConfidence {
    pub draws: usize,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub jitter: f64,
    /// The open parameters jittered.
    pub parameters: Vec<String>,
    /// Per design of the checked set: the share of draws under which it stays in the set.
    pub stays_share: Vec<f64>,
    /// The share of draws under which the recommendation stays the best.
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub recommendation_share: f64,
}

/// What each stage cost: runs, instance-steps and wall time.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StageCost {
    pub runs: usize,
    pub instance_steps: u64,
    #[serde(deserialize_with = "crate::decision::scores::number_or_nan")]
    pub seconds: f64,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct DecisionCost {
    pub horizon: StageCost,
    /// The structures' own designs (beyond the grid), each run at every condition until it
    /// settles.
    pub structures: StageCost,
    /// The numerics check: every design at every envelope condition at dt/2.
    pub numerics: StageCost,
    /// The pattern search (keyed `refine` in `summary.json`, as before).
    #[serde(rename = "refine")]
    pub search: StageCost,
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
            search,
            margins,
            confidence,
        } = self;
        [
            ("horizon", "the horizon", horizon),
            ("structures", "the structures' own designs", structures),
            ("numerics", "the dt/2 check", numerics),
            ("refine", "the pattern search", search),
            ("margins", "the margins", margins),
            ("confidence", "the confidence checks", confidence),
        ]
    }
}

/// The decision of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Decision {
    pub requirements: String,
    pub objective: Objective,
    pub conditions: usize,
    /// Designs answered: the grid's, then those the structures bring beyond it
    /// (`decision::designs`).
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
    /// The pattern search past the grid (keyed `refinement` in `summary.json`, as before the
    /// decision's search and the map's refinement were told apart).
    #[serde(rename = "refinement")]
    pub search: Option<PatternSearch>,
    /// What the (first) recommended design asks of its actuator.
    pub actuator: Option<Actuator>,
    /// Each structure of the decision answered on its own, against the same envelope and
    /// reference (`decision.structures`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub structures: Vec<StructureAnswer>,
    /// The best structure(s): the names whose recommendations answer the decision's question
    /// best, scored as designs are (more than one only inside their numerical uncertainty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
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
