//! The files of `fre sweep`: `records.csv` (streamed chunk by chunk), `pareto.csv`,
//! `boundaries.csv`.

use std::fmt::Write as _;
use std::io::Write;

use crate::analysis::pareto::FrontPoint;
use crate::explore::boundaries::Boundaries;
use crate::explore::sweep::Sweep;
use crate::model::{Regime, SummaryRecord};

/// The record's columns after the axis values: (header, value).
fn record_columns(r: &SummaryRecord) -> [(&'static str, f64); 44] {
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
        ("f_em", r.f_em()),
        ("f_em_w0", r.f_em_window(0)),
        ("f_em_w1", r.f_em_window(1)),
        ("f_em_w2", r.f_em_window(2)),
        ("eta_load", r.eta_load()),
        ("eta_ke", r.eta_ke()),
        ("ripple", r.ripple()),
    ]
}

/// The header line of `records.csv`.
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
    h.push_str(",regime\n");
    h
}

/// Appends one chunk's rows to `out`.
pub fn write_record_rows(
    out: &mut impl Write,
    sweep: &Sweep,
    start: usize,
    records: &[SummaryRecord],
    regimes: &[Regime],
) -> std::io::Result<()> {
    let mut line = String::with_capacity(1024);
    for (k, (r, regime)) in records.iter().zip(regimes).enumerate() {
        line.clear();
        let i = start + k;
        let _ = write!(line, "{i}");
        for v in sweep.values(i) {
            let _ = write!(line, ",{v}");
        }
        for (_, v) in record_columns(r) {
            let _ = write!(line, ",{v}");
        }
        let _ = writeln!(line, ",{regime}");
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// `pareto.csv`: the front in order of increasing effort, with each point's axis values.
pub fn pareto_csv(sweep: &Sweep, front: &[FrontPoint], knee: Option<FrontPoint>) -> String {
    let mut out = String::from("index");
    for a in &sweep.axes {
        let _ = write!(out, ",{}", a.param);
    }
    out.push_str(",e_ctrl_J,eps_omega_rad_s,knee\n");
    for p in front {
        let _ = write!(out, "{}", p.index);
        for v in sweep.values(p.index) {
            let _ = write!(out, ",{v}");
        }
        let is_knee = knee.is_some_and(|k| k.index == p.index);
        let _ = writeln!(out, ",{},{},{}", p.e_ctrl, p.eps_omega, is_knee as u8);
    }
    out
}

/// `boundaries.csv`: one row per boundary point of either boundary.
pub fn boundaries_csv(b: &Boundaries) -> String {
    let mut out = String::from(
        "boundary,across,grid_lo,grid_hi,refined_lo,refined_hi,refined,analytic,analytic_steady_state\n",
    );
    for (name, points) in [("stall_tau0", &b.stall), ("collapse_t_source", &b.collapse)] {
        for p in points {
            let across = p.across.map_or(String::new(), |v| v.to_string());
            let steady = p
                .analytic_steady_state
                .map_or(String::new(), |v| v.to_string());
            let _ = writeln!(
                out,
                "{name},{across},{},{},{},{},{},{},{steady}",
                p.grid_lo, p.grid_hi, p.refined_lo, p.refined_hi, p.refined, p.analytic
            );
        }
    }
    out
}
