//! The fixed-size summary record of one run (MODEL.md "What one run reports") and the metrics
//! derived from it. Every backend produces this record; the host analyses only records.

use serde::{Deserialize, Serialize};

use super::engine::{Accumulators, Coeffs, State};
use super::params::Params;
use super::real::Real;

/// Whether the instance integrated to the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    Ok,
    /// Some state went NaN or infinite during step `step`; the instance stopped there and the
    /// sums hold the steps before it.
    NonFinite { step: u32 },
}

/// The summary of one run. Energies in J (angular integrals, eqs. 30–33), speeds in rad/s,
/// temperatures in °C, torques in N m. "Final quarter" is [3T/4, T].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRecord {
    pub status: RunStatus,
    /// Steps integrated (n, or the failing step for a non-finite run).
    pub steps_run: u32,
    pub e_th: f64,
    pub e_em: f64,
    pub e_fr: f64,
    pub e_load: f64,
    pub ke_0: f64,
    pub ke_end: f64,
    /// E_th over [0, T/4), [T/4, 5T/8), [5T/8, T].
    pub e_th_window: [f64; 3],
    /// E_EM over the same windows.
    pub e_em_window: [f64; 3],
    /// Heat ledger, J: delivered by the source, lost to ambient, taken by the injected water,
    /// and the change of heat stored in walls and core.
    pub heat_input: f64,
    pub heat_cool: f64,
    pub heat_inj: f64,
    pub heat_stored: f64,
    /// RMS speed error over the final quarter, eq. (39).
    pub eps_omega: f64,
    pub omega_mean: f64,
    pub omega_min: f64,
    pub omega_max: f64,
    /// Mean over chambers and final-quarter steps of the wall temperature.
    pub t_wall_mean: f64,
    pub t_wall_min: f64,
    /// Fraction of final-quarter in-arc chamber-steps in which the chamber was dark
    /// (in its arc but not above t_min). 0 when no chamber was in its arc.
    pub dark_fraction: f64,
    /// Fraction of final-quarter steps with the EM command at its cap τ_EM^max.
    pub em_saturated_fraction: f64,
    pub tau_th_max: f64,
    pub tau_th_min: f64,
    pub tau_th_mean: f64,
    /// Peak ω over the whole run.
    pub omega_peak: f64,
    pub omega_final: f64,
    pub t_core_final: f64,
    pub t_core_min: f64,
    /// Largest and smallest per-coil EM energy, J.
    pub e_coil_max: f64,
    pub e_coil_min: f64,
    /// Steps on which the ω ≥ 0 clamp acted.
    pub omega_clamp_steps: u32,
}

impl SummaryRecord {
    /// Builds the record from the final state and the sums. `failed_at` is the step at which
    /// the state went non-finite, if it did.
    pub fn from_run<R: Real>(
        p: &Params,
        c: &Coeffs<R>,
        s: &State<R>,
        acc: &Accumulators<R>,
        failed_at: Option<u32>,
    ) -> Self {
        let n = c.n_chambers;
        let inertia = R::lit(p.inertia).wide();
        let omega0 = R::lit(p.omega0).wide();
        let omega_end = s.omega.wide();
        let fq = acc.fq_steps.max(1) as f64;
        let t_wall0 = R::lit(p.t_wall_initial()).wide();
        let t_core0 = R::lit(p.t_core_initial()).wide();
        let wall_change: f64 = s.t_wall[..n].iter().map(|t| t.wide() - t_wall0).sum();
        let heat_stored = R::lit(p.c_wall).wide() * wall_change
            + R::lit(p.c_core).wide() * (s.t_core.wide() - t_core0);
        let coil: Vec<f64> = acc.e_coil[..n].iter().map(|e| e.value().wide()).collect();
        let n_steps = c.n_steps as f64;
        SummaryRecord {
            status: match failed_at {
                None => RunStatus::Ok,
                Some(step) => RunStatus::NonFinite { step },
            },
            steps_run: s.step,
            e_th: acc.e_th.value().wide(),
            e_em: acc.e_em.value().wide(),
            e_fr: acc.e_fr.value().wide(),
            e_load: acc.e_load.value().wide(),
            ke_0: 0.5 * inertia * omega0 * omega0,
            ke_end: 0.5 * inertia * omega_end * omega_end,
            e_th_window: acc.e_th_window.map(|e| e.value().wide()),
            e_em_window: acc.e_em_window.map(|e| e.value().wide()),
            heat_input: acc.heat_input.value().wide(),
            heat_cool: acc.heat_cool.value().wide(),
            heat_inj: acc.heat_inj.value().wide(),
            heat_stored,
            // (4/T)·Σ e²·dt = (4/n)·Σ e², eq. (39) on the step grid.
            eps_omega: (4.0 / n_steps * acc.fq_speed_err_sq.value().wide()).sqrt(),
            omega_mean: acc.fq_omega_sum.value().wide() / fq,
            omega_min: acc.fq_omega_min.wide(),
            omega_max: acc.fq_omega_max.wide(),
            t_wall_mean: acc.fq_wall_sum.value().wide() / fq,
            t_wall_min: acc.fq_wall_min.wide(),
            dark_fraction: if acc.fq_in_arc == 0 {
                0.0
            } else {
                acc.fq_dark as f64 / acc.fq_in_arc as f64
            },
            em_saturated_fraction: acc.fq_em_saturated as f64 / fq,
            tau_th_max: acc.fq_tau_th_max.wide(),
            tau_th_min: acc.fq_tau_th_min.wide(),
            tau_th_mean: acc.fq_tau_th_sum.value().wide() / fq,
            omega_peak: acc.omega_peak.wide(),
            omega_final: omega_end,
            t_core_final: s.t_core.wide(),
            t_core_min: acc.t_core_min.wide(),
            e_coil_max: coil.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            e_coil_min: coil.iter().copied().fold(f64::INFINITY, f64::min),
            omega_clamp_steps: acc.omega_clamp_steps,
        }
    }

    pub fn is_ok(&self) -> bool {
        self.status == RunStatus::Ok
    }

    /// Total energy input E_th + E_EM.
    pub fn e_input(&self) -> f64 {
        self.e_th + self.e_em
    }

    /// EM fraction f_EM = E_EM/(E_th + E_EM), eq. (38); 0 when nothing was put in.
    pub fn f_em(&self) -> f64 {
        ratio(self.e_em, self.e_input())
    }

    /// f_EM over report window `w` (0: [0, T/4), 1: [T/4, 5T/8), 2: [5T/8, T]).
    pub fn f_em_window(&self, w: usize) -> f64 {
        ratio(self.e_em_window[w], self.e_th_window[w] + self.e_em_window[w])
    }

    /// Load efficiency η_load = E_load/(E_th + E_EM), eq. (37).
    pub fn eta_load(&self) -> f64 {
        ratio(self.e_load, self.e_input())
    }

    /// Kinetic efficiency η_KE = ½Iω_end²/(E_th + E_EM), eq. (36).
    pub fn eta_ke(&self) -> f64 {
        ratio(self.ke_end, self.e_input())
    }

    /// Torque ripple over the final quarter, eq. (19): (max − min)/mean of τ_th.
    pub fn ripple(&self) -> f64 {
        ratio(self.tau_th_max - self.tau_th_min, self.tau_th_mean)
    }

    /// Work–energy residual of eq. (34), relative to the energy put in:
    /// (E_th + E_EM − ΔKE − E_fr − E_load)/(E_th + E_EM).
    pub fn energy_residual(&self) -> f64 {
        let residual = self.e_th + self.e_em - (self.ke_end - self.ke_0) - self.e_fr - self.e_load;
        ratio(residual, self.e_input().abs().max(f64::MIN_POSITIVE))
    }

    /// Heat-ledger residual (input − stored − cooling − injection), relative to the sum of the
    /// magnitudes of the flows.
    pub fn heat_residual(&self) -> f64 {
        let residual = self.heat_input - self.heat_stored - self.heat_cool - self.heat_inj;
        let scale = self.heat_input.abs() + self.heat_cool.abs() + self.heat_inj.abs();
        ratio(residual, scale.max(f64::MIN_POSITIVE))
    }
}

fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 {
        0.0
    } else {
        num / den
    }
}
