//! The files of `fre sweep`: `records.csv` (streamed chunk by chunk), `pareto.csv`,
//! `boundaries.csv`, and with condition axes `knees_by_condition.csv` and `robust_front.csv`.

use std::fmt::Write as _;
use std::io::Write;

use crate::analysis::pareto::FrontPoint;
use crate::analysis::robust::Robust;
use crate::explore::boundaries::Boundaries;
use crate::explore::sweep::Sweep;
use crate::model::{Predicates, Regime, SummaryRecord};

/// The record's columns after the axis values: (header, value).
fn record_columns(r: &SummaryRecord) -> [(&'static str, f64); 52] {
    let status = if r.is_ok() { 0.0 } else { 1.0 };
    [
        ("non_finite", status),
        ("steps_run", r.steps_run as f64),
        ("e_th_J", r.e_th),
        ("e_em_J", r.e_em),
        ("e_fr_J", r.e_fr),
        ("e_load_J", r.e_load),
        ("ke_0_J", r.ke_0),
        ("ke_end_J", r.ke_end),
        ("e_th_w0_J", r.e_th_window[0]),
        ("e_th_w1_J", r.e_th_window[1]),
        ("e_th_w2_J", r.e_th_window[2]),
        ("e_em_w0_J", r.e_em_window[0]),
        ("e_em_w1_J", r.e_em_window[1]),
        ("e_em_w2_J", r.e_em_window[2]),
        ("heat_input_J", r.heat_input),
        ("heat_cool_J", r.heat_cool),
        ("heat_inj_J", r.heat_inj),
        ("heat_stored_J", r.heat_stored),
        ("eps_omega_rad_s", r.eps_omega),
        ("omega_mean_rad_s", r.omega_mean),
        ("omega_slope_rad_s2", r.omega_slope),
        ("omega_min_rad_s", r.omega_min),
        ("omega_max_rad_s", r.omega_max),
        ("t_wall_mean_C", r.t_wall_mean),
        ("t_wall_min_C", r.t_wall_min),
        ("dark_fraction", r.dark_fraction),
        ("em_saturated_fraction", r.em_saturated_fraction),
        ("tau_th_max_Nm", r.tau_th_max),
        ("tau_th_min_Nm", r.tau_th_min),
        ("tau_th_mean_Nm", r.tau_th_mean),
        ("omega_peak_rad_s", r.omega_peak),
        ("omega_final_rad_s", r.omega_final),
        ("t_core_final_C", r.t_core_final),
        ("t_core_min_C", r.t_core_min),
        ("e_coil_max_J", r.e_coil_max),
        ("e_coil_min_J", r.e_coil_min),
        ("omega_clamp_steps", r.omega_clamp_steps as f64),
        ("late_speed_dev_max_rad_s", r.late_speed_dev_max),
        ("t_wall_final_min_C", r.t_wall_final_min),
        ("t_wall_final_max_C", r.t_wall_final_max),
        ("t_wall_final_mean_C", r.t_wall_final_mean),
        ("e_load_fq_J", r.e_load_fq),
        ("e_input_fq_J", r.e_input_fq),
        ("ke_fq_start_J", r.ke_fq_start),
        ("f_em", r.f_em()),
        ("f_em_w0", r.f_em_window(0)),
        ("f_em_w1", r.f_em_window(1)),
        ("f_em_w2", r.f_em_window(2)),
        ("eta_load", r.eta_load()),
        ("eta_ke", r.eta_ke()),
        ("ripple", r.ripple()),
        ("eta_settled", r.eta_settled()),
    ]
}

/// The header line of `records.csv`: the index, the axes, the record's columns, the predicates
/// (0/1) and the regime.
pub fn records_header(sweep: &Sweep) -> String {
    let mut h = String::from("index");
    for a in &sweep.axes {
        let _ = write!(h, ",{}", a.param);
    }
    let dummy = SummaryRecord::from_totals(
        &sweep.base,
        crate::model::Precision::F64,
        &Default::default(),
    );
    for (name, _) in record_columns(&dummy) {
        let _ = write!(h, ",{name}");
    }
    for (name, _) in Predicates::default().columns() {
        let _ = write!(h, ",{name}");
    }
    h.push_str(",regime\n");
    h
}

/// Appends one chunk's rows to `out`.
pub fn write_record_rows(
    out: &mut impl Write,
    sweep: &Sweep,
    start: usize,
    records: &[SummaryRecord],
    predicates: &[Predicates],
) -> std::io::Result<()> {
    let mut line = String::with_capacity(1024);
    for (k, (r, p)) in records.iter().zip(predicates).enumerate() {
        line.clear();
        let i = start + k;
        let _ = write!(line, "{i}");
        for v in sweep.values(i) {
            let _ = write!(line, ",{v}");
        }
        for (_, v) in record_columns(r) {
            let _ = write!(line, ",{v}");
        }
        for (_, b) in p.columns() {
            let _ = write!(line, ",{}", b as u8);
        }
        let _ = writeln!(line, ",{}", p.regime());
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// `pareto.csv`: the front in order of increasing effort, with each point's axis values and
/// regime.
pub fn pareto_csv(
    sweep: &Sweep,
    front: &[FrontPoint],
    knee: Option<FrontPoint>,
    regimes: &[Regime],
) -> String {
    let mut out = String::from("index");
    for a in &sweep.axes {
        let _ = write!(out, ",{}", a.param);
    }
    out.push_str(",e_ctrl_J,eps_omega_rad_s,regime,knee\n");
    for p in front {
        let _ = write!(out, "{}", p.index);
        for v in sweep.values(p.index) {
            let _ = write!(out, ",{v}");
        }
        let is_knee = knee.is_some_and(|k| k.index == p.index);
        let _ = writeln!(
            out,
            ",{},{},{},{}",
            p.e_ctrl, p.eps_omega, regimes[p.index], is_knee as u8
        );
    }
    out
}

/// `boundaries.csv`: one row per crossing of every boundary.
pub fn boundaries_csv(b: &Boundaries) -> String {
    let mut out = String::from(
        "boundary,across,crossing,crossings,entering,grid_lo,grid_hi,refined_lo,refined_hi,refined,analytic\n",
    );
    for (name, boundary) in b.each() {
        for p in &boundary.points {
            let across = p.across.map_or(String::new(), |v| v.to_string());
            let _ = writeln!(
                out,
                "{name},{across},{},{},{},{},{},{},{},{},{}",
                p.crossing,
                p.crossings,
                p.entering as u8,
                p.grid_lo,
                p.grid_hi,
                p.refined_lo,
                p.refined_hi,
                p.refined,
                p.analytic
            );
        }
    }
    out
}

/// `knees_by_condition.csv`: per condition point, its values, how many designs are feasible
/// there, and the knee of their front (its design values and objectives; empty when none).
pub fn knees_by_condition_csv(sweep: &Sweep, r: &Robust) -> String {
    let design = sweep.design_axes();
    let mut out = String::from("condition");
    for &k in &sweep.conditions {
        let _ = write!(out, ",{}", sweep.axes[k].param);
    }
    out.push_str(",feasible_designs,front_size");
    for &k in &design {
        let _ = write!(out, ",knee_{}", sweep.axes[k].param);
    }
    out.push_str(",knee_index,knee_e_ctrl_J,knee_eps_omega_rad_s\n");
    for c in &r.per_condition {
        let values = sweep.values(sweep.cell_index(0, c.condition));
        let _ = write!(out, "{}", c.condition);
        for &k in &sweep.conditions {
            let _ = write!(out, ",{}", values[k]);
        }
        let _ = write!(out, ",{},{}", c.feasible_designs, c.front_size);
        match c.knee {
            Some(p) => {
                let kv = sweep.values(p.index);
                for &k in &design {
                    let _ = write!(out, ",{}", kv[k]);
                }
                let _ = writeln!(out, ",{},{},{}", p.index, p.e_ctrl, p.eps_omega);
            }
            None => {
                out.push_str(&",".repeat(design.len() + 3));
                out.push('\n');
            }
        }
    }
    out
}

/// `robust_front.csv`: the designs of the robust front with their three scores, by decreasing
/// share; `knee` marks the robust knee.
pub fn robust_front_csv(sweep: &Sweep, r: &Robust) -> String {
    let design = sweep.design_axes();
    let mut out = String::from("design");
    for &k in &design {
        let _ = write!(out, ",{}", sweep.axes[k].param);
    }
    out.push_str(",feasible_conditions,share,worst_eps_omega_rad_s,mean_e_ctrl_J,knee\n");
    for &f in &r.front {
        let s = &r.scores[f];
        let values = sweep.values(sweep.cell_index(s.design, 0));
        let _ = write!(out, "{}", s.design);
        for &k in &design {
            let _ = write!(out, ",{}", values[k]);
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{}",
            s.feasible_conditions,
            s.share,
            s.worst_eps_omega,
            s.mean_e_ctrl,
            (r.knee == Some(f)) as u8
        );
    }
    out
}
