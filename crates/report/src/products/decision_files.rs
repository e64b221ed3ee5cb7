//! The decision's files: `decision.csv` (every design's scores over the envelope and its place
//! in the answer) and `margins.csv` (every margin of the recommendation and its
//! near-equivalents).

use std::fmt::Write as _;

use fre_explore::decision::scores::ScoreName;
use fre_explore::decision::Decision;
use fre_explore::sweep::Sweep;

/// `decision.csv`: one row per design (the grid's, then those its structures bring beyond it):
/// its values (the design axes, then the parameters only structures set), the envelope
/// conditions where it meets
/// the requirements, its share, regrets, CVaR and score, the score's numerical uncertainty
/// (|score at dt − score at dt/2|, the governor's rate held; empty without the check), and `answer` (`recommended`,
/// `near_equivalent` or empty).
pub fn decision_csv(sweep: &Sweep, d: &Decision) -> String {
    let set = &d.design_set;
    let mut out = String::from("design");
    for p in &set.params {
        let _ = write!(out, ",{p}");
    }
    out.push_str(",meets,share");
    for n in ScoreName::ALL {
        let _ = write!(out, ",{}", n.header());
    }
    out.push_str(",score,uncertainty,answer\n");
    let role = |design: usize| {
        if d.recommended.iter().any(|e| e.design == design) {
            "recommended"
        } else if d.near_equivalent.iter().any(|e| e.design == design) {
            "near_equivalent"
        } else {
            ""
        }
    };
    for s in &d.scores {
        let _ = write!(out, "{}", s.design);
        for v in set.values(sweep, s.design) {
            let _ = write!(out, ",{v}");
        }
        let _ = write!(out, ",{},{}", s.meets, s.share);
        for n in ScoreName::ALL {
            let _ = write!(out, ",{}", n.of(s));
        }
        let _ = writeln!(
            out,
            ",{},{},{}",
            s.score,
            s.uncertainty.map_or(String::new(), |u| u.to_string()),
            role(s.design)
        );
    }
    out
}

/// `margins.csv`: one row per design, requirement and column: where it is taken, the
/// envelope's edge, the bisected onset and bracket (empty where the requirement does not fail
/// on the grid's axis), the margin, and whether it is only a lower bound.
pub fn margins_csv(sweep: &Sweep, d: &Decision) -> String {
    let design = sweep.design_axes();
    let mut out = String::from("design");
    for &k in &design {
        let _ = write!(out, ",{}", sweep.axes[k].param);
    }
    out.push_str(",requirement,along,at,edge,onset,onset_lo,onset_hi,margin,at_least\n");
    let Some(m) = &d.margins else {
        return out;
    };
    for x in &m.margins {
        let values = sweep.values(sweep.cell_index(x.design, 0));
        let _ = write!(out, "{}", x.design);
        for &k in &design {
            let _ = write!(out, ",{}", values[k]);
        }
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            out,
            ",{},{},\"{}\",{},{},{},{},{},{}",
            x.requirement.key(),
            x.along.param(),
            x.at,
            x.edge,
            opt(x.onset),
            opt(x.bracket.map(|b| b.0)),
            opt(x.bracket.map(|b| b.1)),
            x.margin,
            x.at_least as u8
        );
    }
    out
}

/// `decision_cells.csv`: every cell as the decision read it: its index (the grid's cells by grid
/// index, then those of the structures' own designs) and its values (the sweep's axes, then the
/// parameters only structures set),
/// the horizon its record is of and why it stopped there (`settled`, `max`, `non_finite`),
/// whether it meets the requirements, and its E_ctrl (over its own horizon), P_ctrl (the mean EM
/// power over its settled window, the effort the decision scores) and ε_ω. With the axes, enough to
/// recompute every score of `decision.csv`.
pub fn decision_cells_csv(sweep: &Sweep, d: &Decision) -> String {
    let set = &d.design_set;
    let mut out = String::from("index");
    for a in &sweep.axes {
        let _ = write!(out, ",{}", a.param);
    }
    for p in set.params_beyond_axes() {
        let _ = write!(out, ",{p}");
    }
    out.push_str(",t_end_s,stop_reason,meets,e_ctrl_J,p_ctrl_W,eps_omega_rad_s\n");
    for (i, c) in d.cells.iter().enumerate() {
        let _ = write!(out, "{i}");
        for v in set.cell_values(sweep, i) {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{},{}",
            c.t_end_s,
            c.stop.name(),
            c.cell.meets as u8,
            c.cell.e_ctrl,
            c.cell.p_ctrl,
            c.cell.eps_omega
        );
    }
    out
}
