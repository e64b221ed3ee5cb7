//! The design decision of a sweep: the `decision` section that states the design question
//! ([`spec`]), and the pipeline that answers it with a recommended design, its
//! near-equivalents, its margins and how sure the answer is ([`pipeline`]).
//!
//! The files, in the order the pipeline reads them:
//! - [`spec`]: the scenario's `decision` section, parsed and checked;
//! - [`designs`]: the designs answered over (the grid's, then the structures' own);
//! - [`cells`]: one cell (a design at a condition) as the decision reads it from its record;
//! - [`scores`]: the scores over the envelope, their formulas, and the answer;
//! - [`pipeline`]: [`decide`], one function per stage over a private context;
//! - [`search`]: the pattern search past the grid (the decision's own search, not the map's
//!   quadtree refinement `explore::refine`, nor a boundary's bisection);
//! - [`margins`]: how far a design is from failing, along the condition axes;
//! - [`variants`]: the variants of the runs the confidence checks judge the set under;
//! - [`types`]: the [`Decision`] the products are written from.
//!
//! The pipeline, each stage's cost counted ([`DecisionCost`]):
//! 1. **Horizon**: every cell that has not settled by the sweep's horizon (`model::settled`) is
//!    run on with its horizon doubled, up to `horizon.max_s` (default 4× the sweep's), by
//!    `explore::horizon`; the decision reads those records. The grid's own run continues them
//!    from its state at the sweep's horizon (`run::PastFirst`), so no step is run twice; a cell
//!    whose chunk came from a journal or a shard runs again from the start. Cells still
//!    unsettled at the maximum are run once more at twice it: whether the answer changes says
//!    whether the maximum is long enough.
//! 2. **Scores** of every design over the envelope, and the answer ([`scores`]); with
//!    `confidence.numerics`, every design at every envelope condition at dt/2 gives each score
//!    its numerical uncertainty.
//! 3. **Edges and plateaus**: a design of the set on the first or last value of a design axis
//!    is named; consecutive designs of the set along an axis are reported as a range.
//! 4. **Structures**: each structure of the decision answered on its own, and the best of them.
//! 5. **Pattern search** (the scenario's `refine`, or `fre sweep --refine`; [`search`]): from
//!    the recommendation over the design axes, off the grid and past its ends within the
//!    parameter table's bounds; each round's candidates, at every envelope condition, are one
//!    ensemble.
//! 6. **Margins** ([`margins`]) of the recommendation and its near-equivalents.
//! 7. **Confidence**: the set rerun at t_s/2 and 2·t_s, on the CPU in f32 against f64
//!    (`numerics`), and under draws of the parameters the paper leaves open (the table's `left_open`) jittered by
//!    ±`jitter` (`model`): which designs stay in the set under each ([`variants`]).

pub mod cells;
pub mod designs;
pub mod margins;
pub mod pipeline;
pub mod scores;
pub mod search;
pub mod spec;
pub mod types;
pub mod variants;

pub use super::axis::AxisValues;
pub use super::outcome::ContinuedCost;
pub use cells::{cell_of, decision_cell, DecisionCell};
pub use pipeline::{decide, DecisionInput};
pub use types::*;
