//! The fixed-size summary record of one run (MODEL.md "What one run reports") and the metrics
//! derived from it. Every backend produces this record; the host analyses only records.

use serde::{Deserialize, Serialize};

use super::accumulators::{Accumulated, Accumulators, InLanes};
use super::columns::Column;
use super::engine::LaneParams;
use super::lanes::Lanes;
use super::params::Params;
use super::real::{Precision, Real};
use super::state::State;
use fre_derive::Columns;

/// Whether the instance integrated to the end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    /// The run reached the horizon.
    #[default]
    Ok,
    /// Some state went NaN or infinite during step `step`; the instance stopped there and the
    /// sums hold the steps up to and including it.
    NonFinite {
        /// The failing step.
        step: u32,
    },
}

impl RunStatus {
    /// The status stored as the `non_finite` column (0 or 1) of a record that ran `steps_run`
    /// steps: a non-finite run's sums hold its failing step, the last it ran.
    fn of_flag(non_finite: f64, steps_run: u32) -> Self {
        if non_finite == 0.0 {
            RunStatus::Ok
        } else {
            RunStatus::NonFinite {
                step: steps_run.saturating_sub(1),
            }
        }
    }
}

/// The raw end-of-run values of one instance, widened to f64: what every backend hands to
/// [`SummaryRecord::from_totals`]. Sums are the compensated sums' values.
#[derive(Clone, Debug, Default)]
pub struct RunTotals {
    /// Steps integrated.
    pub steps_run: u32,
    /// The step at which the state went non-finite, if it did.
    pub failed_at: Option<u32>,
    /// The rows of the accumulator table.
    pub acc: Accumulated,
    /// Final state.
    pub omega: f64,
    /// Core temperature of the final state.
    pub t_core: f64,
    /// Wall temperature of each chamber in the final state.
    pub t_wall: Vec<f64>,
    /// The governor's integral I of the final state, rad (MODEL.md step 12).
    pub integral: f64,
}

impl RunTotals {
    /// The totals of a run whose next step is `next_step`, or that went non-finite during step
    /// `failed_at` (and stopped there): every backend's end state goes through here, so the
    /// steps a record counts are defined once.
    pub fn at_end(
        next_step: u32,
        failed_at: Option<u32>,
        acc: Accumulated,
        omega: f64,
        t_core: f64,
        t_wall: Vec<f64>,
        integral: f64,
    ) -> Self {
        RunTotals {
            // A failed run's sums hold the failing step too.
            steps_run: failed_at.map_or(next_step, |k| k + 1),
            failed_at,
            acc,
            omega,
            t_core,
            t_wall,
            integral,
        }
    }

    /// The totals of lane `lane` of a CPU vector.
    pub fn from_lane<V: Lanes>(
        c: &LaneParams<V>,
        s: &State<V>,
        acc: &Accumulators<InLanes<V>>,
        lane: usize,
        failed_at: Option<u32>,
    ) -> Self {
        let n = c.shape.n_chambers;
        let get = |v: V| v.lane(lane).wide();
        RunTotals::at_end(
            s.step,
            failed_at,
            acc.lane(lane, n),
            get(s.omega),
            get(s.t_core),
            s.t_wall[..n].iter().map(|&t| get(t)).collect(),
            get(s.integral),
        )
    }
}

/// The summary of one run. Energies in J (angular integrals, eqs. 30–33), speeds in rad/s,
/// temperatures in °C, torques in N m. "Final quarter" is [3T/4, T].
///
/// Each field carries its columns in `records.csv` and `records.parquet` (name, unit, rounding
/// sensitivity, value: by default the field's own name and value); the derived columns, functions
/// of other fields (the methods below), follow the fields. `#[derive(Columns)]` makes
/// [`SummaryRecord::COLUMNS`] of them, so a new field is a field here with its column, its value
/// in [`SummaryRecord::from_totals`] (and its accumulator row and one line in each step, when it
/// needs a new sum).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Columns)]
#[derived_column(Rippling, name = "f_em", value = |r| r.f_em())]
#[derived_column(Rippling, name = "f_em_w0", value = |r| r.f_em_window(0))]
#[derived_column(Rippling, name = "f_em_w1", value = |r| r.f_em_window(1))]
#[derived_column(Rippling, name = "f_em_w2", value = |r| r.f_em_window(2))]
#[derived_column(Rippling, name = "eta_load", value = |r| r.eta_load())]
#[derived_column(Rippling, name = "eta_ke", value = |r| r.eta_ke())]
#[derived_column(Rippling, name = "ripple", value = |r| r.ripple())]
#[derived_column(Rippling, name = "eta_settled", value = |r| r.eta_settled())]
pub struct SummaryRecord {
    /// Whether the run reached the horizon.
    // Stored as 0 or 1; the failing step of a non-finite run is the last step it ran.
    #[column(
        Exact,
        name = "non_finite",
        value = |r| if r.is_ok() { 0.0 } else { 1.0 },
        set = |r, v| r.status = RunStatus::of_flag(v, r.steps_run)
    )]
    pub status: RunStatus,
    /// Steps integrated (n, or up to and including the failing step of a non-finite run).
    #[column(Exact)]
    pub steps_run: u32,
    /// E_th, the thermal work on the rotor, eq. (30).
    #[column(Smooth, unit = "J")]
    pub e_th: f64,
    /// E_EM, the EM work on the rotor, eq. (31).
    #[column(Rippling, unit = "J")]
    pub e_em: f64,
    /// E_fr, the work lost to friction, eq. (32).
    #[column(Rippling, unit = "J")]
    pub e_fr: f64,
    /// E_load, the work delivered to the load, eq. (33).
    #[column(Smooth, unit = "J")]
    pub e_load: f64,
    /// Kinetic energy ½Iω0² at the start.
    #[column(Smooth, unit = "J")]
    pub ke_0: f64,
    /// Kinetic energy ½Iω² at the end.
    #[column(Rippling, unit = "J")]
    pub ke_end: f64,
    /// E_th over [0, T/4), [T/4, 5T/8), [5T/8, T].
    #[column(Smooth, name = "e_th_w0", unit = "J", value = |r| r.e_th_window[0], set = |r, v| r.e_th_window[0] = v)]
    #[column(Smooth, name = "e_th_w1", unit = "J", value = |r| r.e_th_window[1], set = |r, v| r.e_th_window[1] = v)]
    #[column(Smooth, name = "e_th_w2", unit = "J", value = |r| r.e_th_window[2], set = |r, v| r.e_th_window[2] = v)]
    pub e_th_window: [f64; 3],
    /// E_EM over the same windows.
    #[column(Rippling, name = "e_em_w0", unit = "J", value = |r| r.e_em_window[0], set = |r, v| r.e_em_window[0] = v)]
    #[column(Rippling, name = "e_em_w1", unit = "J", value = |r| r.e_em_window[1], set = |r, v| r.e_em_window[1] = v)]
    #[column(Rippling, name = "e_em_w2", unit = "J", value = |r| r.e_em_window[2], set = |r, v| r.e_em_window[2] = v)]
    pub e_em_window: [f64; 3],
    /// The control power over the settled window [5T/8, T]: the mean EM power there,
    /// E_EM over that window divided by its duration (3T/8 where 8 divides the step count;
    /// in general its steps times dt), W. Unlike E_EM it does not grow with the horizon, so
    /// records of different horizons compare by it.
    #[column(Rippling, unit = "W")]
    pub p_em_w2: f64,
    /// Heat ledger, J: delivered by the source, lost to ambient, taken by the injected water,
    /// and the change of heat stored in walls and core.
    #[column(Smooth, unit = "J")]
    pub heat_input: f64,
    /// Lost by the walls to ambient.
    #[column(Smooth, unit = "J")]
    pub heat_cool: f64,
    /// Taken by the injected water.
    #[column(Rippling, unit = "J")]
    pub heat_inj: f64,
    /// Change of the heat stored in walls and core.
    #[column(Rippling, unit = "J")]
    pub heat_stored: f64,
    /// RMS speed error over the final quarter, eq. (39).
    #[column(Rippling, unit = "rad/s")]
    pub eps_omega: f64,
    /// Mean ω over the final quarter.
    #[column(Rippling, unit = "rad/s")]
    pub omega_mean: f64,
    /// Least-squares slope of ω(t) over the final quarter, rad/s²: a run still accelerating or
    /// decelerating has a slope, a settled or oscillating one has none.
    #[column(Rippling, unit = "rad/s²")]
    pub omega_slope: f64,
    /// Smallest and largest ω over the final quarter.
    #[column(Rippling, unit = "rad/s")]
    pub omega_min: f64,
    /// See `omega_min`.
    #[column(Rippling, unit = "rad/s")]
    pub omega_max: f64,
    /// Mean over chambers and final-quarter steps of the wall temperature.
    #[column(Smooth, unit = "°C")]
    pub t_wall_mean: f64,
    /// Coldest wall temperature over chambers and final-quarter steps.
    #[column(Rippling, unit = "°C")]
    pub t_wall_min: f64,
    /// Fraction of final-quarter in-arc chamber-steps in which the chamber was dark
    /// (in its arc but not above t_min). 0 when no chamber was in its arc.
    #[column(Rippling)]
    pub dark_fraction: f64,
    /// Fraction of final-quarter steps with the EM command at its cap τ_EM^max.
    #[column(Rippling)]
    pub em_saturated_fraction: f64,
    /// Largest, smallest and mean total thermal torque τ_th over the final quarter.
    #[column(Rippling, unit = "N m")]
    pub tau_th_max: f64,
    /// See `tau_th_max`.
    #[column(Rippling, unit = "N m")]
    pub tau_th_min: f64,
    /// See `tau_th_max`.
    #[column(Rippling, unit = "N m")]
    pub tau_th_mean: f64,
    /// Peak ω over the whole run.
    #[column(Rippling, unit = "rad/s")]
    pub omega_peak: f64,
    /// ω of the end state.
    #[column(Rippling, unit = "rad/s")]
    pub omega_final: f64,
    /// Core temperature of the end state.
    #[column(Smooth, unit = "°C")]
    pub t_core_final: f64,
    /// Coldest core temperature over the run.
    #[column(Smooth, unit = "°C")]
    pub t_core_min: f64,
    /// Largest and smallest per-coil EM energy, J.
    #[column(Rippling, unit = "J")]
    pub e_coil_max: f64,
    /// See `e_coil_max`.
    #[column(Rippling, unit = "J")]
    pub e_coil_min: f64,
    /// Steps on which the ω ≥ 0 clamp acted.
    #[column(Rippling)]
    pub omega_clamp_steps: u32,
    /// max |ω − ω_target| over the window [5T/8, T]: the start-of-step speeds of its steps and
    /// the end-state speed (for the paper's 8 s, "after t = 5 s").
    #[column(Rippling, unit = "rad/s")]
    pub late_speed_dev_max: f64,
    /// Coldest, hottest and mean wall temperature of the end state (after the last step), °C.
    #[column(Rippling, unit = "°C")]
    pub t_wall_final_min: f64,
    /// See `t_wall_final_min`.
    #[column(Rippling, unit = "°C")]
    pub t_wall_final_max: f64,
    /// See `t_wall_final_min`.
    #[column(Rippling, unit = "°C")]
    pub t_wall_final_mean: f64,
    /// E_load and E_th + E_EM over the final quarter, J, and the kinetic energy at its start.
    #[column(Rippling, unit = "J")]
    pub e_load_fq: f64,
    /// See `e_load_fq`.
    #[column(Rippling, unit = "J")]
    pub e_input_fq: f64,
    /// See `e_load_fq`.
    #[column(Rippling, unit = "J")]
    pub ke_fq_start: f64,
    /// The governor's integral I of the end state, rad (MODEL.md step 12; 0 with ki = 0).
    #[column(Rippling, unit = "rad")]
    pub i_final: f64,
    /// Fraction of the governor's sample steps run (every step without `t_s`) on which the
    /// integrator was held (its anti-windup acting; 0 with ki = 0).
    #[column(Rippling)]
    pub integrator_held_fraction: f64,
}

/// The duration of the record's last energy window [5T/8, T], s: its steps times dt.
pub fn settled_window_s(p: &Params) -> f64 {
    let n = p.n_steps();
    let start = super::coefficients::Windows::of(n).window2_start;
    (n - start) as f64 * p.dt
}

impl SummaryRecord {
    /// Builds the record of one instance with parameters `p`, integrated in `precision`, from
    /// its end-of-run totals `t`.
    pub fn from_totals(p: &Params, precision: Precision, t: &RunTotals) -> Self {
        // Parameters as the backend saw them: rounded to its precision.
        let lit = |x: f64| match precision {
            Precision::F32 => x as f32 as f64,
            Precision::F64 => x,
        };
        let a = &t.acc;
        let inertia = lit(p.inertia);
        let omega0 = lit(p.omega0);
        let fq = a.fq_steps.max(1) as f64;
        let t_wall0 = lit(p.t_wall_initial());
        let t_core0 = lit(p.t_core_initial());
        let wall_change: f64 = t.t_wall.iter().map(|&w| w - t_wall0).sum();
        let heat_stored = lit(p.c_wall) * wall_change + lit(p.c_core) * (t.t_core - t_core0);
        SummaryRecord {
            status: match t.failed_at {
                None => RunStatus::Ok,
                Some(step) => RunStatus::NonFinite { step },
            },
            steps_run: t.steps_run,
            e_th: a.e_th,
            e_em: a.e_em,
            e_fr: a.e_fr,
            e_load: a.e_load,
            ke_0: 0.5 * inertia * omega0 * omega0,
            ke_end: 0.5 * inertia * t.omega * t.omega,
            e_th_window: a.e_th_window,
            e_em_window: a.e_em_window,
            p_em_w2: a.e_em_window[2] / settled_window_s(p),
            heat_input: a.heat_input,
            heat_cool: a.heat_cool,
            heat_inj: a.heat_inj,
            heat_stored,
            // (4/T)·Σ e²·dt = (4/n)·Σ e², eq. (39) on the step grid.
            eps_omega: (4.0 / p.n_steps() as f64 * a.fq_speed_err_sq).sqrt(),
            omega_mean: a.fq_omega_sum / fq,
            omega_slope: least_squares_slope(
                a.fq_steps,
                a.fq_omega_sum,
                a.fq_omega_moment,
                lit(p.dt),
            ),
            omega_min: a.fq_omega_min,
            omega_max: a.fq_omega_max,
            t_wall_mean: a.fq_wall_sum / fq,
            t_wall_min: a.fq_wall_min,
            dark_fraction: if a.fq_in_arc == 0 {
                0.0
            } else {
                a.fq_dark as f64 / a.fq_in_arc as f64
            },
            em_saturated_fraction: a.fq_em_saturated as f64 / fq,
            tau_th_max: a.fq_tau_th_max,
            tau_th_min: a.fq_tau_th_min,
            tau_th_mean: a.fq_tau_th_sum / fq,
            omega_peak: a.omega_peak,
            omega_final: t.omega,
            t_core_final: t.t_core,
            t_core_min: a.t_core_min,
            e_coil_max: a.e_coil.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            e_coil_min: a.e_coil.iter().copied().fold(f64::INFINITY, f64::min),
            omega_clamp_steps: a.omega_clamp_steps as u32,
            // The end state belongs to the window too (MODEL.md "What one run reports").
            late_speed_dev_max: a
                .late_speed_dev_max
                .max((t.omega - lit(p.omega_target)).abs()),
            t_wall_final_min: t.t_wall.iter().copied().fold(f64::INFINITY, f64::min),
            t_wall_final_max: t.t_wall.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            t_wall_final_mean: t.t_wall.iter().sum::<f64>() / t.t_wall.len().max(1) as f64,
            e_load_fq: a.fq_e_load,
            e_input_fq: a.fq_e_input,
            ke_fq_start: 0.5 * inertia * a.fq_omega_start * a.fq_omega_start,
            i_final: t.integral,
            integrator_held_fraction: a.integrator_held as f64
                / p.sample_steps_in(t.steps_run).max(1) as f64,
        }
    }
}

impl SummaryRecord {
    /// Whether the run reached the horizon without going non-finite.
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
        ratio(
            self.e_em_window[w],
            self.e_th_window[w] + self.e_em_window[w],
        )
    }

    /// Load efficiency η_load = E_load/(E_th + E_EM), eq. (37).
    pub fn eta_load(&self) -> f64 {
        ratio(self.e_load, self.e_input())
    }

    /// Settled load efficiency over the final quarter, net of the flywheel:
    /// η_settled = E_load/(E_th + E_EM − ΔKE) over [3T/4, T]. Eq. (37) counts only the work put
    /// in, so a rotor that slows (ΔKE < 0) delivers its kinetic energy to the load on top and
    /// η_load can pass 1 near stall; here the energy the flywheel gives back counts as input and
    /// the energy it stores as not delivered. By the work–energy balance (34) the denominator is
    /// E_load + E_fr, so 0 ≤ η_settled ≤ 1 wherever the balance holds (every step but ω-clamp
    /// steps). 0 when nothing was put in.
    pub fn eta_settled(&self) -> f64 {
        ratio(
            self.e_load_fq,
            self.e_input_fq - (self.ke_end - self.ke_fq_start),
        )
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

/// Slope of y over time from m samples y_j at t_j = j·dt, given Σy and Σj·y:
/// (Σj·y − j̄·Σy)/(Σ(j − j̄)²·dt) with Σ(j − j̄)² = m(m² − 1)/12.
fn least_squares_slope(m: u32, sum_y: f64, sum_jy: f64, dt: f64) -> f64 {
    if m < 2 {
        return 0.0;
    }
    let m = m as f64;
    let j_mean = (m - 1.0) / 2.0;
    (sum_jy - j_mean * sum_y) / (m * (m * m - 1.0) / 12.0 * dt)
}

/// Swing of ω over the final quarter once its linear trend is taken out, rad/s: the
/// peak-to-peak range less what the slope alone explains over the window.
pub fn detrended_swing(r: &SummaryRecord, t_end: f64) -> f64 {
    let window = t_end / 4.0;
    ((r.omega_max - r.omega_min) - r.omega_slope.abs() * window).max(0.0)
}

fn ratio(num: f64, den: f64) -> f64 {
    if den == 0.0 {
        0.0
    } else {
        num / den
    }
}

/// Every column of the record, in the order of `records.csv` (the record's fields' columns, then
/// the derived ones).
pub const COLUMNS: &[Column<SummaryRecord>] = SummaryRecord::COLUMNS;

/// The columns a record is stored as (the journal, a shard's part): every column but the
/// derived ones, in [`COLUMNS`] order.
pub fn stored_columns() -> impl DoubleEndedIterator<Item = &'static Column<SummaryRecord>> + Clone {
    COLUMNS.iter().filter(|c| !c.is_derived())
}

impl SummaryRecord {
    /// The record whose stored columns ([`stored_columns`], in order) hold `values`; `None`
    /// when there are not as many values as stored columns. The values go back last to first,
    /// so that a column's setter may read the columns after it (the status reads `steps_run`
    /// for a non-finite run's failing step).
    pub fn from_stored(values: &[f64]) -> Option<Self> {
        if values.len() != stored_columns().count() {
            return None;
        }
        let mut r = SummaryRecord::default();
        for (c, &v) in stored_columns().rev().zip(values.iter().rev()) {
            (c.set.expect("a stored column has a setter"))(&mut r, v);
        }
        Some(r)
    }
}

/// The column named `name`; `None` if the record has none.
pub fn column(name: &str) -> Option<&'static Column<SummaryRecord>> {
    COLUMNS.iter().find(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_are_the_names_with_their_unit_and_all_distinct() {
        assert_eq!(column("e_th").unwrap().header(), "e_th_J");
        assert_eq!(column("eps_omega").unwrap().header(), "eps_omega_rad_s");
        assert_eq!(
            column("omega_slope").unwrap().header(),
            "omega_slope_rad_s2"
        );
        assert_eq!(column("t_wall_min").unwrap().header(), "t_wall_min_C");
        assert_eq!(column("tau_th_max").unwrap().header(), "tau_th_max_Nm");
        assert_eq!(column("dark_fraction").unwrap().header(), "dark_fraction");
        let headers: std::collections::BTreeSet<String> =
            COLUMNS.iter().map(Column::header).collect();
        assert_eq!(headers.len(), COLUMNS.len(), "two columns share a header");
        assert!(column("no_such_column").is_none());
    }

    /// A record with distinct, easily checked values in every field the derived metrics read.
    fn record() -> SummaryRecord {
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let mut r = SummaryRecord::from_totals(&p, Precision::F64, &RunTotals::default());
        r.e_th = 300.0;
        r.e_em = 100.0;
        r.e_load = 120.0;
        r.e_fr = 50.0;
        r.ke_0 = 10.0;
        r.ke_end = 250.0;
        r.e_th_window = [30.0, 120.0, 150.0];
        r.e_em_window = [10.0, 40.0, 50.0];
        r.e_load_fq = 40.0;
        r.e_input_fq = 70.0;
        r.ke_fq_start = 245.0;
        r.tau_th_max = 3.0;
        r.tau_th_min = 1.0;
        r.tau_th_mean = 4.0;
        r.heat_input = 1000.0;
        r.heat_stored = 100.0;
        r.heat_cool = 500.0;
        r.heat_inj = 390.0;
        r
    }

    #[test]
    fn derived_metrics_follow_their_equations() {
        let r = record();
        assert_eq!(r.e_input(), 400.0);
        assert_eq!(r.f_em(), 0.25); // eq. (38)
        assert_eq!(r.f_em_window(0), 0.25);
        assert_eq!(r.f_em_window(1), 0.25);
        assert_eq!(r.f_em_window(2), 0.25);
        assert_eq!(r.eta_load(), 0.3); // eq. (37)
        assert_eq!(r.eta_ke(), 0.625); // eq. (36)
        assert_eq!(r.ripple(), 0.5); // eq. (19)
                                     // 40 / (70 − (250 − 245)).
        assert_eq!(r.eta_settled(), 40.0 / 65.0);
        // (400 − 240 − 50 − 120) / 400.
        assert_eq!(r.energy_residual(), -10.0 / 400.0);
        // (1000 − 100 − 500 − 390) / 1890.
        assert_eq!(r.heat_residual(), 10.0 / 1890.0);
        // Windows with different shares tell the windows apart.
        let mut w = r.clone();
        w.e_em_window = [30.0, 0.0, 150.0];
        assert_eq!(
            [w.f_em_window(0), w.f_em_window(1), w.f_em_window(2)],
            [0.5, 0.0, 0.5]
        );
        // Nothing put in: the ratios are 0, not NaN.
        let mut z = r.clone();
        (z.e_th, z.e_em, z.e_th_window, z.e_em_window) = (0.0, 0.0, [0.0; 3], [0.0; 3]);
        assert_eq!((z.f_em(), z.eta_load(), z.f_em_window(1)), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_record_comes_back_whole_from_its_stored_columns() {
        let mut r = record();
        // Every stored column distinct, so that a setter writing the wrong field shows.
        for (k, c) in stored_columns().enumerate().skip(2) {
            (c.set.unwrap())(&mut r, 0.5 + k as f64);
        }
        r.steps_run = 8000;
        for status in [RunStatus::Ok, RunStatus::NonFinite { step: 7999 }] {
            r.status = status;
            let values: Vec<f64> = stored_columns().map(|c| (c.value)(&r)).collect();
            assert_eq!(SummaryRecord::from_stored(&values), Some(r.clone()));
            assert_eq!(SummaryRecord::from_stored(&values[1..]), None);
        }
        // The derived columns are not stored; every other column is.
        assert!(stored_columns().all(|c| column(c.name).is_some()));
        assert_eq!(
            COLUMNS.len() - stored_columns().count(),
            COLUMNS
                .iter()
                .filter(|c| c.name.starts_with("f_em")
                    || c.name.starts_with("eta_")
                    || c.name == "ripple")
                .count()
        );
    }

    #[test]
    fn the_slope_of_a_line_is_its_slope() {
        // y_j = 2 + 3·(j·dt): Σy and Σj·y over m samples.
        let (m, dt) = (100u32, 0.01);
        let ys: Vec<f64> = (0..m).map(|j| 2.0 + 3.0 * j as f64 * dt).collect();
        let sum_y: f64 = ys.iter().sum();
        let sum_jy: f64 = ys.iter().enumerate().map(|(j, y)| j as f64 * y).sum();
        assert!((least_squares_slope(m, sum_y, sum_jy, dt) - 3.0).abs() < 1e-9);
        assert_eq!(least_squares_slope(1, 5.0, 0.0, dt), 0.0);
        // Two samples are enough for a slope.
        assert!((least_squares_slope(2, 2.0 + 2.03, 2.03, dt) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn the_detrended_swing_takes_the_trend_out_of_the_range() {
        let mut r = record();
        (r.omega_min, r.omega_max, r.omega_slope) = (24.0, 26.0, 0.1);
        // t_end = 8 s: a 2 s quarter, so the trend explains 0.2 of the 2 rad/s range.
        assert!((detrended_swing(&r, 8.0) - 1.8).abs() < 1e-12);
        r.omega_slope = -0.1;
        assert!((detrended_swing(&r, 8.0) - 1.8).abs() < 1e-12);
        // A trend larger than the range leaves no swing.
        r.omega_slope = 5.0;
        assert_eq!(detrended_swing(&r, 8.0), 0.0);
    }
}
