//! What `fre reproduce` measures: the reproduction plan (`experiments`) run as one ensemble,
//! with the stall boundary bisected and the traces of 10.1 and 6.4 ([`evaluate_claims`]), which
//! the claims table judges and `report::text::claim_text` puts in words; and the studies beside the
//! claims, the underspeed onset's causes and the 10.1 group's robustness to the calibration.

use serde::Serialize;

use crate::claim_records::{ClaimRecords, OffGrid, Run, Scan};
use crate::claims::{claim, ClaimId};
use crate::experiments::{axis, steps, Extras, Plan, PlanRuns, KD_RISE};
use fre_explore::axis::{Axis, Role};
use fre_explore::backend::Backend;
use fre_explore::backend::BackendError;
use fre_explore::boundaries::{find_boundaries, BoundaryPoint};
use fre_explore::sweep::Sweep;
use fre_model::trace::Trace;
use fre_model::{Params, RegimeThresholds, SummaryRecord};

fn sweep_of(base: &Params, axes: Vec<Axis>) -> Sweep {
    Sweep::new(base.clone(), axes)
}

/// Why the underspeed region begins below Section 9.1's steady-state load: the onset of
/// `below_band` along the load at one source temperature, bisected, for the paper's P-D
/// governor and for variants that each remove one cause. Integral action (`ki`, MODEL.md step
/// 12) removes the proportional droop: the gap it closes is the droop. Dropping the derivative
/// as well (Kd = 0) gives the EM layer back the authority the raw derivative spends on the
/// pulsing base torque, where it drives the command to its cap: that further gap is the
/// derivative's saturation. The filtered derivative shows how much of it a filter recovers.
#[derive(Clone, Debug, Serialize)]
pub struct UnderspeedCause {
    pub t_source: f64,
    pub horizon_s: f64,
    /// The integral gain of the variants with integral action, N m/rad.
    pub ki: f64,
    /// The filter time constant of the filtered variants, s.
    pub filter_s: f64,
    /// The onsets, N m (`None`: no onset up to the scan's end): the paper's P-D, P-D with the
    /// filtered derivative, PI-D, PI (Kd = 0), PI-D with the filtered derivative.
    pub pd: Option<f64>,
    pub pd_filtered: Option<f64>,
    pub pid: Option<f64>,
    pub pi: Option<f64>,
    pub pid_filtered: Option<f64>,
    /// Section 9.1's steady-state load, N m.
    pub analytic: f64,
}

/// The scan's loads (the regime map's, 0.5..20 N m by 0.25) and horizon (20 s, as the map).
pub const UNDERSPEED_SCAN: (f64, f64, f64) = (0.5, 20.0, 0.25);

/// The underspeed onsets of [`UnderspeedCause`] at `t_source`, on `base` at 20 s.
pub fn underspeed_cause(
    base: &Params,
    th: &RegimeThresholds,
    t_source: f64,
    ki: f64,
    filter_s: f64,
    backend: &Backend,
) -> Result<UnderspeedCause, BackendError> {
    let horizon_s = 20.0;
    let at = Params {
        t_source,
        t_core0: None,
        t_end: horizon_s,
        ..base.clone()
    };
    let (from, to, step) = UNDERSPEED_SCAN;
    let onset = |p: Params| -> Result<Option<f64>, BackendError> {
        let load = sweep_of(&p, vec![axis(Role::Load.param(), steps(from, to, step))]);
        let runs = run_grid(&load, backend)?;
        let scan = runs.scan(load.axes[0].values.clone(), th);
        let b = find_boundaries(&load, &scan.predicates, th, backend, &[0])?;
        Ok(b.underspeed
            .points
            .iter()
            .find(|c| c.entering)
            .map(|c| c.refined))
    };
    let with = |ki: f64, kd: f64, filter: f64| Params {
        ki,
        kd,
        kd_filter_tau: filter,
        ..at.clone()
    };
    Ok(UnderspeedCause {
        t_source,
        horizon_s,
        ki,
        filter_s,
        pd: onset(at.clone())?,
        pd_filtered: onset(with(0.0, at.kd, filter_s))?,
        pid: onset(with(ki, at.kd, 0.0))?,
        pi: onset(with(ki, 0.0, 0.0))?,
        pid_filtered: onset(with(ki, at.kd, filter_s))?,
        analytic: fre_model::analytic::steady_state_load(&at),
    })
}

/// The claims of Section 10.1's group, which the jitter check holds a fit to.
pub const GROUP_10_1: [ClaimId; 3] = [ClaimId::SpeedBand, ClaimId::Walls, ClaimId::Core];

/// Whether one run meets the 10.1 group, by the claims table.
pub fn meets_10_1(run: &Run) -> bool {
    GROUP_10_1.iter().all(|&id| {
        let c = claim(id);
        c.measured_on_run(run).is_some_and(|x| c.met(&x))
    })
}

/// How a fit's 10.1 group holds when its calibrated values are jittered.
#[derive(Clone, Debug, Serialize)]
pub struct Robustness {
    /// Each jittered value is the fit's times (1 + u), u uniform in [−rel, rel], independently.
    pub rel: f64,
    pub draws: usize,
    /// Draws that still meet the whole 10.1 group.
    pub met: usize,
    /// Range over the draws of max |ω − ω_target| after 5 s, rad/s.
    pub deviation: (f64, f64),
    pub walls: (f64, f64),
    pub core: (f64, f64),
}

/// Jitters `names` of `base` `draws` times by up to ±`rel` (a scrambled Sobol sequence, so the
/// draws are reproducible) and runs the 10.1 baseline of each.
pub fn jitter_10_1(
    base: &Params,
    th: &RegimeThresholds,
    names: &[String],
    rel: f64,
    draws: usize,
    backend: &Backend,
) -> Result<Robustness, BackendError> {
    let params: Vec<Params> = (0..draws)
        .map(|i| {
            let mut p = base.clone();
            for (d, name) in names.iter().enumerate() {
                let u = sobol_burley::sample(i as u32, d as u32, 7) as f64;
                let value = p
                    .numeric_fields()
                    .into_iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, v)| v);
                // A name that is not a numeric parameter is not jittered.
                if let Some(v) = value {
                    let _ = p.set_numeric(name, v * (1.0 + rel * (2.0 * u - 1.0)));
                }
            }
            p
        })
        .filter(|p| fre_model::validate(p).is_ok())
        .collect();
    let records = backend.run(&params)?;
    let range = |f: &dyn Fn(&SummaryRecord) -> f64| {
        records
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            })
    };
    Ok(Robustness {
        rel,
        draws: records.len(),
        met: records
            .iter()
            .zip(&params)
            .filter(|(r, p)| meets_10_1(&Run::new(r, p, th)))
            .count(),
        deviation: range(&|r| r.late_speed_dev_max),
        walls: range(&|r| r.t_wall_mean),
        core: range(&|r| r.t_core_final),
    })
}

/// A grid's parameters and records, in grid order.
struct GridRuns {
    params: Vec<Params>,
    records: Vec<SummaryRecord>,
}

impl GridRuns {
    /// The runs as a scan at the grid's points `at`.
    fn scan<X: Copy>(&self, at: Vec<X>, th: &RegimeThresholds) -> Scan<'_, X> {
        Scan::new(at, &self.records, &self.params, th)
    }
}

/// Runs every point of a grid.
fn run_grid(sweep: &Sweep, backend: &Backend) -> Result<GridRuns, BackendError> {
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let records = backend.run(&params)?;
    Ok(GridRuns { params, records })
}

/// Everything `fre reproduce` measured for the claims of one design: the reproduction plan's
/// runs, the stall boundary bisected on its load scan, the dense trace of 10.1 and the rise
/// times of 6.4 from traces. The claims table judges it ([`Evaluation::reproduced`]); the
/// report puts it in words (`report::text::claim_text`).
pub struct Evaluation {
    /// The design.
    pub base: Params,
    pub thresholds: RegimeThresholds,
    pub plan: Plan,
    /// The plan's runs, in [`Plan::params`] order, and their records.
    pub params: Vec<Params>,
    pub records: Vec<SummaryRecord>,
    /// The first stall crossing along the load scan, bisected.
    pub stall: Option<BoundaryPoint>,
    /// The baseline's dense trace, every step (its samples; the record is the ensemble's).
    pub trace: Trace,
    pub extras: Extras,
}

impl Evaluation {
    /// The plan's runs by experiment.
    pub fn runs(&self) -> PlanRuns<'_> {
        self.plan.split(&self.records, &self.params)
    }

    /// The records as the claims table measures them; a boundary off the grid is unknown.
    pub fn claim_records(&self) -> ClaimRecords<'_> {
        self.runs()
            .claim_records(&self.thresholds, &self.extras, OffGrid::Unknown)
    }

    /// Whether the claims table finds claim `id` reproduced.
    pub fn reproduced(&self, id: ClaimId) -> bool {
        claim(id).met_on(&self.claim_records())
    }
}

/// Runs every experiment of the reproduction plan on `base` with `backend` (one ensemble),
/// bisects the stall boundary and traces the baseline and the Kd scan on the CPU in the
/// backend's precision.
pub fn evaluate_claims(
    base: &Params,
    th: &RegimeThresholds,
    backend: &Backend,
) -> Result<Evaluation, BackendError> {
    let plan = Plan::reproduction();
    let params = plan.params(base);
    let records = backend.run(&params)?;
    // 10.3: the stall boundary bisected between the load scan's points.
    let runs = plan.split(&records, &params);
    let load = plan.load_sweep(base);
    let load_scan = Scan::new(plan.loads.clone(), runs.load.0, runs.load.1, th);
    let bounds = find_boundaries(&load, &load_scan.predicates, th, backend, &[0])?;
    let stall = bounds.stall.first_crossings().next().cloned();
    // 6.4, Kd: the rise time (first t with ω ≥ ω_target − speed_band) along Kd, from traces.
    let kd_rise = KD_RISE
        .iter()
        .map(|&kd| {
            let p = Params { kd, ..base.clone() };
            let trace = backend.trace(&p, 10);
            let rise = trace
                .samples
                .iter()
                .find(|s| s.omega >= p.omega_target - th.speed_band)
                .map_or(f64::INFINITY, |s| s.t);
            (kd, rise)
        })
        .collect();
    Ok(Evaluation {
        base: base.clone(),
        thresholds: th.clone(),
        extras: Extras {
            stall_bisected: stall.as_ref().map(|p| p.refined),
            kd_rise,
        },
        stall,
        trace: backend.trace(base, 1),
        plan,
        params,
        records,
    })
}

/// kd·|τ̇_base| on a falling pulse edge at ω_target with walls at `t_wall`: kd times the
/// steepest descent of P·f(φ)·a·r, |f'| ≈ 0.74 at φ ≈ 0.65, times dφ/dt = ω/θ_pw.
pub fn falling_edge_derivative_term(p: &Params, t_wall: f64) -> f64 {
    let steepest = (0..1000)
        .map(|i| {
            let phi = 0.3 + 0.7 * i as f64 / 1000.0;
            let h = 1e-6;
            (fre_model::pulse::pulse_f64(phi + h) - fre_model::pulse::pulse_f64(phi - h))
                / (2.0 * h)
        })
        .fold(0.0f64, |m, d| m.max(-d));
    let scale = fre_model::analytic::peak_pressure(p, t_wall) * p.a_vane * p.r_rotor;
    p.kd * scale * steepest * p.omega_target / p.theta_pw()
}
