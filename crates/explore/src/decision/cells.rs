//! One cell (a design at a condition) as the decision reads it: its objectives and whether it
//! meets the requirements, from its record, judged at the horizon its run stopped at.

use super::scores::CellOutcome;
use super::spec::DecisionSpec;
use crate::horizon::{Extended, StopReason};
use fre_model::{Params, RegimeThresholds, SummaryRecord};

/// What one cell of the decision knows: whether it meets the requirements, its objectives, the
/// horizon its record is of and why it stopped there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecisionCell {
    pub cell: CellOutcome,
    pub t_end_s: f64,
    pub stop: StopReason,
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
