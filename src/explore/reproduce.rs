//! The paper's Section 10 claims (and 6.4, 7.2), each evaluated from summary records of the
//! experiments that test it, with a tolerance and a verdict. `fre reproduce` prints them and
//! writes `results/reproduction/REPORT.md`.

use std::collections::BTreeMap;

use serde::Serialize;

use super::boundaries::find_boundaries;
use super::calibrate::experiments::{gain_axes, COIL_CAP_FRACTION};
use super::claims::{claim, truth};
use super::sweep::{Axis, Sweep};
use crate::analysis::pareto::{knee, pareto_front, FrontPoint};
use crate::backend::Backend;
use crate::cpu::simulate_traced;
use crate::gpu::GpuError;
use crate::model::{
    classify, predicates, Distribution, Params, Predicates, Regime, RegimeThresholds, SummaryRecord,
};

/// One claim of the paper, as fre measures it: the claims table's row with the measurement.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// Short name, the claims table's (`explore::claims`).
    pub id: &'static str,
    /// Paper section, e.g. "10.1".
    pub section: &'static str,
    /// The paper's statement.
    pub statement: &'static str,
    /// What fre measured, in words and numbers.
    pub measured: String,
    /// The tolerance the verdict uses: the table's target in words.
    pub tolerance: String,
    pub reproduced: bool,
    /// For a claim not reproduced: what the measurement shows about why.
    pub evidence: String,
}

impl Claim {
    /// The verdict on claim `id` of the table from its measured `values` (one per part).
    fn judged(id: &'static str, values: &[f64], measured: String, evidence: String) -> Self {
        let spec = claim(id);
        Claim {
            id,
            section: spec.section,
            statement: spec.statement,
            measured,
            tolerance: spec.tolerance(),
            reproduced: spec.met(values),
            evidence,
        }
    }
}

fn axis(param: &str, values: Vec<f64>) -> Axis {
    Axis {
        param: param.to_string(),
        unit: Params::unit_of(param),
        values,
    }
}

fn sweep_of(base: &Params, axes: Vec<Axis>) -> Sweep {
    Sweep::new(base.clone(), axes)
}

fn steps(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    (0..n)
        .map(|i| ((from + i as f64 * step) * 1e9).round() / 1e9)
        .collect()
}

/// The Section 10.1 group's targets: speed within `SPEED_DEVIATION` of ω_target after 5 s,
/// walls within `WALLS.1` of `WALLS.0`, core within `CORE.1` of `CORE.0`.
pub const SPEED_DEVIATION: f64 = 0.4;
pub const WALLS: (f64, f64) = (420.0, 15.0);
pub const CORE: (f64, f64) = (480.0, 10.0);

/// Whether one run meets the 10.1 group.
pub fn meets_10_1(r: &SummaryRecord) -> bool {
    r.late_speed_dev_max <= SPEED_DEVIATION
        && (r.t_wall_mean - WALLS.0).abs() <= WALLS.1
        && (r.t_core_final - CORE.0).abs() <= CORE.1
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
    names: &[String],
    rel: f64,
    draws: usize,
    backend: &Backend,
) -> Result<Robustness, GpuError> {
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
        .filter(|p| crate::model::validate(p).is_ok())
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
        met: records.iter().filter(|r| meets_10_1(r)).count(),
        deviation: range(&|r| r.late_speed_dev_max),
        walls: range(&|r| r.t_wall_mean),
        core: range(&|r| r.t_core_final),
    })
}

/// A grid's records, predicates and regimes, in grid order.
struct GridRuns {
    records: Vec<SummaryRecord>,
    predicates: Vec<Predicates>,
    regimes: Vec<Regime>,
}

/// Runs every point of a grid.
fn run_grid(sweep: &Sweep, th: &RegimeThresholds, backend: &Backend) -> Result<GridRuns, GpuError> {
    let params: Vec<Params> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let records = backend.run(&params)?;
    let predicates: Vec<Predicates> = records
        .iter()
        .zip(&params)
        .map(|(r, p)| predicates(r, p, th))
        .collect();
    let regimes = predicates.iter().map(Predicates::regime).collect();
    Ok(GridRuns {
        records,
        predicates,
        regimes,
    })
}

/// Evaluates every claim on `base` (the baseline) with `backend`; the dense trace of 10.1
/// comes from the CPU in the backend's precision.
pub fn evaluate_claims(
    base: &Params,
    th: &RegimeThresholds,
    backend: &Backend,
) -> Result<Vec<Claim>, GpuError> {
    let mut claims = Vec::new();
    let precision = backend.precision();

    // 10.1: the baseline run.
    let trace = simulate_traced(base, precision, 1);
    let r = match backend {
        Backend::Cpu(_) => trace.record.clone(),
        Backend::Gpu(_) => backend.run(std::slice::from_ref(base))?.remove(0),
    };
    // The record's max |ω − ω_target| over [5T/8, T]: for the paper's 8 s, t ≥ 5 s.
    let dev = r.late_speed_dev_max;
    let first_in_band = trace
        .samples
        .iter()
        .rev()
        .find(|s| (s.omega - base.omega_target).abs() > SPEED_DEVIATION)
        .map_or(0.0, |s| s.t + trace.every as f64 * base.dt);
    claims.push(Claim::judged(
        "speed_band",
        &[dev],
        if first_in_band >= base.t_end - base.dt {
            format!("max |ω − ω_target| over [5T/8, T] = {dev:.3} rad/s; never settles within 0.4 rad/s")
        } else {
            format!("max |ω − ω_target| over [5T/8, T] = {dev:.3} rad/s; within 0.4 rad/s from t = {first_in_band:.2} s on")
        },
        format!(
            "over the final quarter ω spans {:.2}–{:.2} rad/s around a mean of {:.2} rad/s (slope {:+.2} rad/s²)",
            r.omega_min, r.omega_max, r.omega_mean, r.omega_slope
        ),
    ));
    let f0 = r.f_em_window(0);
    claims.push(Claim::judged(
        "f_em_start",
        &[f0],
        format!("f_EM[0, T/4) = {f0:.3}"),
        format!(
            "f_EM[0, T/4) = {f0:.3}: the rotor starts at ω0 = {} rad/s with walls at {:.0} °C and τ_EM^max = {} N m",
            base.omega0,
            base.t_wall_initial(),
            base.tau_em_max
        ),
    ));
    let f1 = r.f_em_window(1);
    claims.push(Claim::judged(
        "f_em_middle",
        &[f1],
        format!("f_EM[T/4, 5T/8) = {f1:.3}"),
        format!(
            "f_EM[T/4, 5T/8) = {f1:.3}; with {} the derivative term kd·τ̇_base reaches ≈ {:.0} N m on a falling pulse edge at ω_target against τ_EM^max = {} N m, so the EM layer works on every edge",
            if base.kd_filter_tau > 0.0 { format!("the derivative filtered over {:.3} s", base.kd_filter_tau) } else { "the raw derivative".to_string() },
            falling_edge_derivative_term(base, r.t_wall_mean),
            base.tau_em_max
        ),
    ));
    claims.push(Claim::judged(
        "walls",
        &[r.t_wall_mean],
        format!(
            "final-quarter mean wall temperature {:.1} °C (coldest {:.1} °C)",
            r.t_wall_mean, r.t_wall_min
        ),
        format!(
            "final-quarter walls: coldest {:.1} °C, mean {:.1} °C (settled-wall estimate {:.1} °C)",
            r.t_wall_min,
            r.t_wall_mean,
            crate::model::analytic::equilibrium_temperatures(base).0
        ),
    ));
    claims.push(Claim::judged(
        "core",
        &[r.t_core_final],
        format!("final core temperature {:.1} °C", r.t_core_final),
        format!(
            "final core {:.1} °C (settled estimate {:.1} °C)",
            r.t_core_final,
            crate::model::analytic::equilibrium_temperatures(base).1
        ),
    ));

    // 10.2: the source sweep, 300..700 °C in steps of 10; the core starts with the walls.
    let src_base = Params {
        t_core0: None,
        ..base.clone()
    };
    let src = sweep_of(&src_base, vec![axis("t_source", steps(300.0, 700.0, 10.0))]);
    let GridRuns {
        records: src_rec,
        regimes: src_reg,
        ..
    } = run_grid(&src, th, backend)?;
    let ts = &src.axes[0].values;
    let lowest_alive = ts
        .iter()
        .zip(&src_reg)
        .find(|(_, &g)| g != Regime::ThermalCollapse)
        .map(|(&t, _)| t);
    let collapsed_below: Vec<f64> = ts
        .iter()
        .zip(&src_reg)
        .filter(|(_, &g)| g == Regime::ThermalCollapse)
        .map(|(&t, _)| t)
        .collect();
    claims.push(Claim::judged(
        "collapse",
        &[if collapsed_below.is_empty() { f64::NAN } else { lowest_alive.unwrap_or(f64::NAN) }],
        match lowest_alive {
            Some(t) if !collapsed_below.is_empty() => format!("collapse up to {} °C, none from {t} °C", collapsed_below.last().unwrap()),
            _ => "no thermal collapse anywhere in 300–700 °C".into(),
        },
        {
            let cold = Params {
                t_source: 300.0,
                ..src_base.clone()
            };
            // The coldest walls the 10.1 claim allows (420 − 15 °C).
            let walls_low = WALLS.0 - WALLS.1;
            format!(
                "with k_input = {} W/K and k_cw = {} W/K the settled walls at a 300 °C source sit at {:.0} °C against t_min = {} °C; the settled-wall estimate reaches t_min at a {:.0} °C source. In the settled heat balance the walls gain at most 1 °C per °C of source (dT_w/dT_s = {:.2} here, ≤ 1 for every parameter set: `analytic::wall_source_slope`), so walls at ≥ {walls_low} °C with a {} °C source stay above t_min = {} °C for every source above {:.0} °C: collapse near 350 °C and walls near 420 °C exclude each other whatever the open values",
                base.k_input,
                base.k_cw,
                crate::model::analytic::equilibrium_temperatures(&cold).0,
                base.t_min,
                crate::model::analytic::collapse_source_temperature(base),
                crate::model::analytic::wall_source_slope(base),
                base.t_source,
                base.t_min,
                base.t_source - (walls_low - base.t_min)
            )
        },
    ));
    let band = |lo: f64, hi: f64, want: &dyn Fn(&SummaryRecord, Regime) -> bool| {
        let idx: Vec<usize> = (0..ts.len())
            .filter(|&i| ts[i] >= lo && ts[i] < hi)
            .collect();
        let ok = idx
            .iter()
            .filter(|&&i| want(&src_rec[i], src_reg[i]))
            .count();
        let f = src_rec_fem_range(&src_rec, &idx);
        (ok, idx.len(), f)
    };
    let regimes_in = |lo: f64, hi: f64| {
        let band: Vec<Regime> = (0..ts.len())
            .filter(|&i| ts[i] >= lo && ts[i] < hi)
            .map(|i| src_reg[i])
            .collect();
        regime_counts(&band)
    };
    let (ok, n, (fl, fh)) = band(350.0, 450.0, &|r, g| g == Regime::Steady && r.f_em() > 0.40);
    claims.push(Claim::judged(
        "source_mid",
        &[ok as f64 / n as f64],
        format!("{ok} of {n} points steady with f_EM > 0.40 (f_EM {fl:.2}–{fh:.2})"),
        format!(
            "regimes in 350–450 °C: {}; f_EM {fl:.2}–{fh:.2}",
            regimes_in(350.0, 450.0)
        ),
    ));
    let (ok, n, (fl, fh)) = band(450.0, 701.0, &|r, g| g == Regime::Steady && r.f_em() < 0.35);
    claims.push(Claim::judged(
        "source_high",
        &[ok as f64 / n as f64],
        format!("{ok} of {n} points steady with f_EM < 0.35 (f_EM {fl:.2}–{fh:.2})"),
        format!(
            "regimes from 450 °C up: {}; f_EM {fl:.2}–{fh:.2}",
            regimes_in(450.0, 701.0)
        ),
    ));

    // 10.3: the load sweep, 0.5..9 N m in steps of 0.25, and its bisected stall boundary.
    let load = sweep_of(base, vec![axis("tau0", steps(0.5, 9.0, 0.25))]);
    let GridRuns {
        records: load_rec,
        predicates: load_pred,
        ..
    } = run_grid(&load, th, backend)?;
    let bounds = find_boundaries(&load, &load_pred, th, backend, &[0])?;
    let first_stall = bounds.stall.first_crossings().next();
    let stall = first_stall.map(|p| p.refined);
    claims.push(Claim::judged(
        "stall",
        &[stall.unwrap_or(f64::NAN)],
        stall.map_or("no stall up to 9 N m".into(), |s| {
            format!("bisected stall boundary tau0* = {s:.2} N m (analytic condition (40): {:.2} N m)", first_stall.map_or(f64::NAN, |p| p.analytic))
        }),
        format!(
            "τ_EM^max = {} N m; the analytic condition (40), τ̄_th + τ_EM^max < τ0 at the settled walls, puts the boundary at {:.2} N m",
            base.tau_em_max,
            first_stall.map_or(crate::model::analytic::stall_load(base), |b| b.analytic)
        ),
    ));
    let tau = &load.axes[0].values;
    // Efficiency net of the flywheel (η_settled): eq. (37) passes 1 near stall.
    let eta: Vec<f64> = load_rec.iter().map(|r| r.eta_settled()).collect();
    let eta37: Vec<f64> = load_rec.iter().map(|r| r.eta_load()).collect();
    let fem: Vec<f64> = load_rec.iter().map(|r| r.f_em()).collect();
    let pick = |lo: f64, hi: f64| -> Vec<usize> {
        (0..tau.len())
            .filter(|&i| tau[i] >= lo && tau[i] <= hi)
            .collect()
    };
    let below = pick(0.5, 3.0);
    let decrease: f64 = below
        .windows(2)
        .map(|w| (eta[w[0]] - eta[w[1]]).max(0.0))
        .sum();
    let rising = decrease == 0.0;
    claims.push(Claim::judged(
        "eta_rising",
        &[decrease],
        format!(
            "η_settled from {:.3} at 0.5 N m to {:.3} at 3 N m, {}",
            eta[below[0]],
            eta[*below.last().unwrap()],
            if rising { "monotone" } else { "not monotone" }
        ),
        format!(
            "η_settled by load over 0.5–3 N m: {}",
            below
                .iter()
                .map(|&i| format!("{:.3}", eta[i]))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ));
    let mid = pick(3.0, 6.0);
    let peak = (0..tau.len())
        .filter(|&i| !load_pred[i].stalled)
        .max_by(|&a, &b| eta[a].total_cmp(&eta[b]))
        .unwrap_or(0);
    let (fl, fh) = src_rec_fem_range(&load_rec, &mid);
    claims.push(Claim::judged(
        "eta_peak",
        &[tau[peak], fh - fl],
        format!("η_settled peaks at tau0 = {} N m ({:.3}; eq. (37) there: {:.3}); f_EM {fl:.3}–{fh:.3} over 3–6 N m", tau[peak], eta[peak], eta37[peak]),
        format!(
            "η_settled peaks at {} N m; the EM layer, whose energy counts in its denominator, is at its cap {:.0} % of the final quarter at 6 N m",
            tau[peak],
            100.0 * load_rec[tau.iter().position(|&t| t >= 6.0).unwrap_or(0)].em_saturated_fraction
        ),
    ));
    let i6 = tau.iter().position(|&t| t >= 6.0).unwrap_or(0);
    let last_running = (0..tau.len())
        .rev()
        .find(|&i| !load_pred[i].stalled)
        .unwrap_or(i6);
    let rise = fem[last_running] - fem[i6];
    claims.push(Claim::judged(
        "f_em_rise",
        &[rise],
        format!("f_EM {:.3} at 6 N m, {:.3} at {} N m (the last load that does not stall): +{rise:.3}", fem[i6], fem[last_running], tau[last_running]),
        format!(
            "f_EM is already {:.2} at 6 N m: the EM layer is at its cap {:.0} % of the final quarter there",
            fem[i6],
            100.0 * load_rec[i6].em_saturated_fraction
        ),
    ));

    // 10.4: the 9 × 8 gain grid's knee, on the front of the feasible (steady) gain pairs; the
    // front of every pair is shown beside it where its knee differs.
    let (kp_values, kd_values) = gain_axes();
    let gains = sweep_of(base, vec![axis("kp", kp_values), axis("kd", kd_values)]);
    let gain_runs = run_grid(&gains, th, backend)?;
    let all_points = FrontPoint::of_records(&gain_runs.records, 0);
    let steady: Vec<FrontPoint> = all_points
        .iter()
        .filter(|p| gains.is_feasible(gain_runs.regimes[p.index]))
        .copied()
        .collect();
    let front = pareto_front(&steady);
    let unfiltered = pareto_front(&all_points);
    let k = knee(&front).map(|k| gains.values(k.index));
    let k_all = knee(&unfiltered);
    let unfiltered_note = match (knee(&front), k_all) {
        (Some(a), Some(b)) if a.index == b.index => String::new(),
        (_, Some(b)) => {
            let v = gains.values(b.index);
            format!(
                "; the front of every pair, infeasible included, would put it at Kp = {}, Kd = {} ({})",
                v[0], v[1], gain_runs.regimes[b.index]
            )
        }
        _ => String::new(),
    };
    claims.push(Claim::judged(
        "knee",
        &k.as_ref().map_or([f64::NAN; 2], |v| [v[0], v[1]]),
        match &k {
            None => format!(
                "no steady gain pair, so no feasible front{unfiltered_note}"
            ),
            Some(v) => format!(
                "knee of the steady pairs at Kp = {}, Kd = {} (front of {}, {} of 72 steady){unfiltered_note}",
                v[0],
                v[1],
                front.len(),
                steady.len()
            ),
        },
        format!(
            "the steady front runs from Kp = {}, Kd = {} (least E_EM) to Kp = {}, Kd = {} (least ε_ω); regimes of the 72 pairs: {}",
            front.first().map_or(f64::NAN, |p| gains.values(p.index)[0]),
            front.first().map_or(f64::NAN, |p| gains.values(p.index)[1]),
            front.last().map_or(f64::NAN, |p| gains.values(p.index)[0]),
            front.last().map_or(f64::NAN, |p| gains.values(p.index)[1]),
            regime_counts(&gain_runs.regimes)
        ),
    ));

    controller_claims(base, th, backend, &mut claims)?;

    // 6.4: the recommended gains.
    let regime = classify(&r, base, th);
    claims.push(Claim::judged(
        "recommended",
        &[truth(regime == Regime::Steady), r.f_em()],
        format!("{regime}, f_EM = {:.3}", r.f_em()),
        format!("the run is {regime} with an EM share of {:.2}", r.f_em()),
    ));

    // 7.2: slope vs proportional distribution, with and without a per-coil cap.
    let cap = base.tau_em_max * COIL_CAP_FRACTION;
    let variant = |d: Distribution, c: Option<f64>| Params {
        distribution: d,
        tau_coil_max: c,
        ..base.clone()
    };
    let runs = backend.run(&[
        variant(Distribution::Slope, Some(cap)),
        variant(Distribution::Proportional, Some(cap)),
        variant(Distribution::Slope, None),
        variant(Distribution::Proportional, None),
    ])?;
    let (s, p) = (&runs[0], &runs[1]);
    claims.push(Claim::judged(
        "capped_slope",
        &[s.e_em / p.e_em - 1.0, s.eps_omega / p.eps_omega - 1.0],
        format!(
            "cap {cap:.2} N m: slope E_EM {:.1} J, ε_ω {:.3} rad/s; proportional E_EM {:.1} J, ε_ω {:.3} rad/s",
            s.e_em, s.eps_omega, p.e_em, p.eps_omega
        ),
        format!(
            "slope − proportional: E_EM {:+.1} J, ε_ω {:+.3} rad/s; under a cap the slope rule puts the falling-edge torque on the one declining coil, where the cap clips it",
            s.e_em - p.e_em,
            s.eps_omega - p.eps_omega
        ),
    ));
    let same_motion = runs[2].omega_final == runs[3].omega_final
        && runs[2].e_em == runs[3].e_em
        && runs[2].eps_omega == runs[3].eps_omega;
    claims.push(Claim::judged(
        "uncapped_same",
        &[truth(same_motion)],
        format!(
            "final ω {} vs {} rad/s, E_EM {} vs {} J; per-coil EM energy max {:.1} vs {:.1} J",
            runs[2].omega_final,
            runs[3].omega_final,
            runs[2].e_em,
            runs[3].e_em,
            runs[2].e_coil_max,
            runs[3].e_coil_max
        ),
        "the two distributions differ in the run's records".into(),
    ));
    Ok(claims)
}

/// The horizon of the settled-speed claim (Proposition 6.2): ω* is a settled value, so the
/// runs go on well past the paper's 8 s transient.
pub const SETTLED_HORIZON: f64 = 30.0;

/// The paper's qualitative controller claims, each on a sweep built for it: 6.4 (Kp too large
/// oscillates, Kd too large is sluggish), 9.2 (Kd small relative to Kp oscillates) and
/// Proposition 6.2 (ω* approaches ω_target as Kω grows).
fn controller_claims(
    base: &Params,
    th: &RegimeThresholds,
    backend: &Backend,
    claims: &mut Vec<Claim>,
) -> Result<(), GpuError> {
    let swing = |r: &SummaryRecord, p: &Params| crate::model::record::detrended_swing(r, p.t_end);
    // 6.4, Kp: the detrended final-quarter swing along Kp at the baseline's Kd and Kω.
    let kp_sweep = sweep_of(base, vec![axis("kp", steps(0.4, 4.0, 0.4))]);
    let kp_runs = run_grid(&kp_sweep, th, backend)?;
    let kps = &kp_sweep.axes[0].values;
    let swings: Vec<f64> = (0..kps.len())
        .map(|i| swing(&kp_runs.records[i], &kp_sweep.point(i)))
        .collect();
    let oscillating_kp: Vec<f64> = (0..kps.len())
        .filter(|&i| kp_runs.predicates[i].oscillating && kps[i] > base.kp)
        .map(|i| kps[i])
        .collect();
    let at_base = kps.iter().position(|&k| (k - base.kp).abs() < 1e-9);
    let last = kps.len() - 1;
    let grows = at_base.is_some_and(|b| swings[last] > swings[b]);
    claims.push(Claim::judged(
        "kp_oscillation",
        &[truth(!oscillating_kp.is_empty()), truth(grows)],
        format!(
            "detrended final-quarter swing of ω {:.2} rad/s at Kp = {}, {:.2} rad/s at Kp = {}; oscillatory above Kp = {}: {}",
            at_base.map_or(f64::NAN, |b| swings[b]),
            base.kp,
            swings[last],
            kps[last],
            base.kp,
            if oscillating_kp.is_empty() { "none".to_string() } else { format!("Kp = {}", oscillating_kp.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ")) }
        ),
        format!(
            "regimes along Kp 0.4..4 (Kd = {}, Kω = {}): {}",
            base.kd,
            base.kw,
            regime_counts(&kp_runs.regimes)
        ),
    ));

    // 6.4, Kd: the rise time (first t with ω ≥ ω_target − speed_band) along Kd, from traces.
    let kd_values = [0.0, 0.1, 0.2, 0.4, 0.8, 1.6];
    let rise: Vec<f64> = kd_values
        .iter()
        .map(|&kd| {
            let p = Params { kd, ..base.clone() };
            let trace = simulate_traced(&p, backend.precision(), 10);
            trace
                .samples
                .iter()
                .find(|s| s.omega >= p.omega_target - th.speed_band)
                .map_or(f64::INFINITY, |s| s.t)
        })
        .collect();
    let at = |kd: f64| kd_values.iter().position(|&k| k == kd).map(|i| rise[i]);
    let (rise_base, rise_max) = (at(base.kd).unwrap_or(rise[2]), rise[kd_values.len() - 1]);
    let show = |t: f64| {
        if t.is_finite() {
            format!("{t:.2} s")
        } else {
            "never".into()
        }
    };
    claims.push(Claim::judged(
        "kd_sluggish",
        &[truth(rise_max >= 1.1 * rise_base)],
        format!(
            "rise time to ω_target − {} rad/s: {} at Kd = {}, {} at Kd = {}",
            th.speed_band,
            show(rise_base),
            base.kd,
            show(rise_max),
            kd_values[kd_values.len() - 1]
        ),
        format!(
            "rise times along Kd {}: {}",
            kd_values.map(|k| k.to_string()).join(", "),
            rise.iter().map(|&t| show(t)).collect::<Vec<_>>().join(", ")
        ),
    ));

    // 9.2: Kp × Kd, oscillation where Kd is small relative to Kp.
    let osc_sweep = sweep_of(
        base,
        vec![
            axis("kp", vec![0.8, 1.6, 2.4, 3.2]),
            axis("kd", vec![0.0, 0.05, 0.1, 0.2, 0.4]),
        ],
    );
    let osc_runs = run_grid(&osc_sweep, th, backend)?;
    let ratio = |i: usize| {
        let v = osc_sweep.values(i);
        v[1] / v[0]
    };
    let osc: Vec<usize> = (0..osc_sweep.len())
        .filter(|&i| osc_runs.predicates[i].oscillating)
        .collect();
    let calm: Vec<usize> = (0..osc_sweep.len())
        .filter(|&i| !osc_runs.predicates[i].oscillating)
        .collect();
    let max_osc_ratio = osc
        .iter()
        .map(|&i| ratio(i))
        .fold(f64::NEG_INFINITY, f64::max);
    let min_calm_ratio = calm.iter().map(|&i| ratio(i)).fold(f64::INFINITY, f64::min);
    claims.push(Claim::judged(
        "kd_small_oscillation",
        &[truth(!osc.is_empty()), truth(max_osc_ratio < min_calm_ratio)],
        if osc.is_empty() {
            "no oscillatory run on Kp 0.8..3.2 × Kd 0..0.4".into()
        } else {
            format!(
                "{} of {} runs oscillatory, at Kd/Kp up to {:.3}; the runs that do not oscillate start at Kd/Kp = {:.3}",
                osc.len(),
                osc_sweep.len(),
                max_osc_ratio,
                min_calm_ratio
            )
        },
        format!(
            "regimes on Kp 0.8..3.2 × Kd 0..0.4: {}",
            regime_counts(&osc_runs.regimes)
        ),
    ));

    // Proposition 6.2: the settled offset |ω* − ω_target| along Kω, on long runs.
    let long = Params {
        t_end: SETTLED_HORIZON,
        ..base.clone()
    };
    let kw_sweep = sweep_of(&long, vec![axis("kw", vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0])]);
    let kw_runs = run_grid(&kw_sweep, th, backend)?;
    let offsets: Vec<f64> = kw_runs
        .records
        .iter()
        .map(|r| (r.omega_mean - base.omega_target).abs())
        .collect();
    let kws = &kw_sweep.axes[0].values;
    let falling = offsets.windows(2).all(|w| w[1] <= w[0] + 0.01);
    let n = offsets.len() - 1;
    claims.push(Claim::judged(
        "kw_droop",
        &[truth(falling), truth(offsets[n] <= 0.5 * offsets[0])],
        format!(
            "settled offset |mean ω − ω_target| over the final quarter of {} s runs: {:.3} rad/s at Kω = {}, {:.3} rad/s at Kω = {}{}",
            SETTLED_HORIZON,
            offsets[0],
            kws[0],
            offsets[n],
            kws[n],
            if falling { ", non-increasing" } else { ", not monotone" }
        ),
        format!(
            "offsets along Kω {}: {} rad/s; regimes: {}",
            kws.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
            offsets.iter().map(|o| format!("{o:.3}")).collect::<Vec<_>>().join(", "),
            regime_counts(&kw_runs.regimes)
        ),
    ));
    Ok(())
}

/// kd·|τ̇_base| on a falling pulse edge at ω_target with walls at `t_wall`: kd times the
/// steepest descent of P·f(φ)·a·r, |f'| ≈ 0.74 at φ ≈ 0.65, times dφ/dt = ω/θ_pw.
fn falling_edge_derivative_term(p: &Params, t_wall: f64) -> f64 {
    let steepest = (0..1000)
        .map(|i| {
            let phi = 0.3 + 0.7 * i as f64 / 1000.0;
            let h = 1e-6;
            (crate::model::pulse::pulse_f64(phi + h) - crate::model::pulse::pulse_f64(phi - h))
                / (2.0 * h)
        })
        .fold(0.0f64, |m, d| m.max(-d));
    let scale = crate::model::analytic::peak_pressure(p, t_wall) * p.a_vane * p.r_rotor;
    p.kd * scale * steepest * p.omega_target / p.theta_pw()
}

/// "45 steady, 27 underspeed": the regimes of a grid, counted.
fn regime_counts(regimes: &[Regime]) -> String {
    let mut c: BTreeMap<Regime, usize> = BTreeMap::new();
    for &r in regimes {
        *c.entry(r).or_default() += 1;
    }
    c.iter()
        .map(|(r, n)| format!("{n} {r}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn src_rec_fem_range(records: &[SummaryRecord], idx: &[usize]) -> (f64, f64) {
    idx.iter()
        .map(|&i| records[i].f_em())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), f| {
            (l.min(f), h.max(f))
        })
}
