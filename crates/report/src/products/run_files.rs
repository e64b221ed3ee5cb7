//! The files of `fre run`: `summary.json` (what ran and what it gave) and `trace.csv`.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use fre_store::provenance::Provenance;

use crate::ReportError;
use fre_model::trace::Trace;
use fre_model::{Regime, RegimeThresholds, SummaryRecord};

/// The headline metrics of one run, as the table prints them and `summary.json` stores them.
#[derive(Clone, Debug, Serialize)]
pub struct RunMetrics {
    /// ω at t_end, rad/s.
    pub omega_final: f64,
    /// RMS speed error over the final quarter, eq. (39), rad/s.
    pub eps_omega: f64,
    /// f_EM over [0, T/4), [T/4, 5T/8), [5T/8, T].
    pub f_em_windows: [f64; 3],
    pub f_em: f64,
    pub eta_load: f64,
    pub eta_ke: f64,
    /// Settled load efficiency over the final quarter, net of the flywheel's energy change.
    pub eta_settled: f64,
    /// max |ω − ω_target| over [5T/8, T], rad/s.
    pub late_speed_dev_max: f64,
    /// Coldest and hottest wall of the end state, °C.
    pub t_wall_final_min: f64,
    pub t_wall_final_max: f64,
    pub t_core_final: f64,
    /// Torque ripple over the final quarter, eq. (19).
    pub ripple: f64,
    /// Relative work–energy residual of eq. (34).
    pub energy_residual: f64,
    /// Relative heat-ledger residual.
    pub heat_residual: f64,
    pub regime: Regime,
    /// The horizon t_end, s.
    pub horizon: f64,
}

impl RunMetrics {
    pub fn new(record: &SummaryRecord, regime: Regime, horizon: f64) -> Self {
        RunMetrics {
            omega_final: record.omega_final,
            eps_omega: record.eps_omega,
            f_em_windows: [0, 1, 2].map(|w| record.f_em_window(w)),
            f_em: record.f_em(),
            eta_load: record.eta_load(),
            eta_ke: record.eta_ke(),
            eta_settled: record.eta_settled(),
            late_speed_dev_max: record.late_speed_dev_max,
            t_wall_final_min: record.t_wall_final_min,
            t_wall_final_max: record.t_wall_final_max,
            t_core_final: record.t_core_final,
            ripple: record.ripple(),
            energy_residual: record.energy_residual(),
            heat_residual: record.heat_residual(),
            regime,
            horizon,
        }
    }
}

/// Everything `summary.json` holds.
#[derive(Serialize)]
pub struct RunSummary<'a> {
    pub scenario: &'a str,
    pub description: &'a str,
    pub backend: &'a str,
    pub precision: &'a str,
    pub metrics: &'a RunMetrics,
    pub record: &'a SummaryRecord,
    pub provenance: Provenance<'a>,
    pub regime_thresholds: &'a RegimeThresholds,
    /// With `--until settled`: why the run stopped at its horizon (`metrics.horizon`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_reason: Option<&'static str>,
    pub notes: &'a BTreeMap<String, String>,
    pub warnings: &'a [String],
}

pub fn summary_json(summary: &RunSummary<'_>) -> Result<String, ReportError> {
    serde_json::to_string_pretty(summary).map_err(|source| ReportError::Json {
        what: "summary",
        source,
    })
}

/// The dense trace as CSV: one row per traced step, SI units and °C, header names with units.
pub fn trace_csv(trace: &Trace) -> String {
    let mut out =
        String::from("t_s,theta_rad,omega_rad_s,tau_th_Nm,tau_em_Nm,tau_fr_Nm,tau_load_Nm");
    for i in 1..=trace.n_chambers {
        let _ = write!(out, ",t_wall_{i}_C");
    }
    out.push_str(
        ",t_core_C,e_th_J,e_em_J,e_fr_J,e_load_J,command_Nm,integral_rad,integrator_held\n",
    );
    for s in &trace.samples {
        let _ = write!(
            out,
            "{},{},{},{},{},{},{}",
            s.t, s.theta, s.omega, s.tau_th, s.tau_em, s.tau_fr, s.tau_load
        );
        for t in &s.t_wall {
            let _ = write!(out, ",{t}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{},{},{},{}",
            s.t_core,
            s.e_th,
            s.e_em,
            s.e_fr,
            s.e_load,
            s.command,
            s.integral,
            s.integrator_held as u8
        );
    }
    out
}
