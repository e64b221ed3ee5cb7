//! The words of `fre reproduce`'s verdicts: for each claim of the paper, what fre measured
//! and, where it is not reproduced, what the measurement shows about why, written from the
//! measurements of `paper::reproduce::evaluate_claims` (the verdict itself is the claims
//! table's). `results/reproduction/REPORT.md` and the command's printout show them.

use std::collections::BTreeMap;

use serde::Serialize;

use fre_explore::analysis::pareto::{knee, pareto_front, Effort, FrontPoint};
use fre_model::{Params, Regime, RegimeThresholds, SummaryRecord};
use fre_paper::claim_records::ClaimRecords;
use fre_paper::claims::{claim, ClaimId};
use fre_paper::experiments::{COIL_CAP_FRACTION, SETTLED_HORIZON};
use fre_paper::reproduce::{falling_edge_derivative_term, Evaluation};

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
    /// The verdict on claim `id` of the table, measured by the table on `records`.
    fn judged(id: ClaimId, records: &ClaimRecords, measured: String, evidence: String) -> Self {
        let spec = claim(id);
        Claim {
            id: id.name(),
            section: spec.section,
            statement: spec.statement,
            measured,
            tolerance: spec.tolerance(),
            reproduced: spec.met_on(records),
            evidence,
        }
    }
}

/// The accepted range of claim `id`'s first part (the claims table's target).
fn accepted(id: ClaimId) -> (f64, f64) {
    claim(id).parts[0].target.accepted()
}

/// Every claim of the paper measured on `evaluation`, judged and put in words.
pub fn claims(evaluation: &Evaluation) -> Vec<Claim> {
    let base = &evaluation.base;
    let th = &evaluation.thresholds;
    let trace = &evaluation.trace;
    let runs = evaluation.runs();
    let r = runs.baseline.0;
    let src_base = Params {
        t_core0: None,
        ..base.clone()
    };
    let first_stall = evaluation.stall.as_ref();
    let cap = base.tau_em_max * COIL_CAP_FRACTION;
    let records = evaluation.claim_records();
    let e = &records;
    let mut claims = Vec::new();

    // 10.1.
    let dev = r.late_speed_dev_max;
    let band = accepted(ClaimId::SpeedBand).1;
    let first_in_band = trace
        .samples
        .iter()
        .rev()
        .find(|s| (s.omega - base.omega_target).abs() > band)
        .map_or(0.0, |s| s.t + trace.every as f64 * base.dt);
    claims.push(Claim::judged(
        ClaimId::SpeedBand,
        e,
        if first_in_band >= base.t_end - base.dt {
            format!("max |ω − ω_target| over [5T/8, T] = {dev:.3} rad/s; never settles within {band} rad/s")
        } else {
            format!("max |ω − ω_target| over [5T/8, T] = {dev:.3} rad/s; within {band} rad/s from t = {first_in_band:.2} s on")
        },
        format!(
            "over the final quarter ω spans {:.2}–{:.2} rad/s around a mean of {:.2} rad/s (slope {:+.2} rad/s²)",
            r.omega_min, r.omega_max, r.omega_mean, r.omega_slope
        ),
    ));
    let f0 = r.f_em_window(0);
    claims.push(Claim::judged(
        ClaimId::FEmStart,
        e,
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
        ClaimId::FEmMiddle,
        e,
        format!("f_EM[T/4, 5T/8) = {f1:.3}"),
        format!(
            "f_EM[T/4, 5T/8) = {f1:.3}; with {} the derivative term kd·τ̇_base reaches ≈ {:.0} N m on a falling pulse edge at ω_target against τ_EM^max = {} N m, so the EM layer works on every edge",
            if base.kd_filter_tau > 0.0 { format!("the derivative filtered over {:.3} s", base.kd_filter_tau) } else { "the raw derivative".to_string() },
            falling_edge_derivative_term(base, r.t_wall_mean),
            base.tau_em_max
        ),
    ));
    claims.push(Claim::judged(
        ClaimId::Walls,
        e,
        format!(
            "final-quarter mean wall temperature {:.1} °C (coldest {:.1} °C)",
            r.t_wall_mean, r.t_wall_min
        ),
        format!(
            "final-quarter walls: coldest {:.1} °C, mean {:.1} °C (settled-wall estimate {:.1} °C)",
            r.t_wall_min,
            r.t_wall_mean,
            fre_model::analytic::equilibrium_temperatures(base).0
        ),
    ));
    claims.push(Claim::judged(
        ClaimId::Core,
        e,
        format!("final core temperature {:.1} °C", r.t_core_final),
        format!(
            "final core {:.1} °C (settled estimate {:.1} °C)",
            r.t_core_final,
            fre_model::analytic::equilibrium_temperatures(base).1
        ),
    ));

    // 10.2.
    let s = &e.source;
    let collapsed: Vec<f64> = (0..s.len())
        .filter(|&i| s.regime(i) == Regime::ThermalCollapse)
        .map(|i| s.at[i])
        .collect();
    let lowest_alive = e.lowest_alive_source();
    claims.push(Claim::judged(
        ClaimId::Collapse,
        e,
        match collapsed.last() {
            Some(t) if lowest_alive.is_finite() => format!("collapse up to {t} °C, none from {lowest_alive} °C"),
            Some(_) => "thermal collapse everywhere in 300–700 °C".into(),
            None => "no thermal collapse anywhere in 300–700 °C".into(),
        },
        {
            let cold = Params {
                t_source: 300.0,
                ..src_base.clone()
            };
            // The coldest walls the 10.1 claim allows.
            let walls_low = accepted(ClaimId::Walls).0;
            format!(
                "with k_input = {} W/K and k_cw = {} W/K the settled walls at a 300 °C source sit at {:.0} °C against t_min = {} °C; the settled-wall estimate reaches t_min at a {:.0} °C source. In the settled heat balance the walls gain at most 1 °C per °C of source (dT_w/dT_s = {:.2} here, ≤ 1 for every parameter set: `analytic::wall_source_slope`), so walls at ≥ {walls_low} °C with a {} °C source stay above t_min = {} °C for every source above {:.0} °C: collapse near 350 °C and walls near 420 °C exclude each other whatever the open values",
                base.k_input,
                base.k_cw,
                fre_model::analytic::equilibrium_temperatures(&cold).0,
                base.t_min,
                fre_model::analytic::collapse_source_temperature(base),
                fre_model::analytic::wall_source_slope(base),
                base.t_source,
                base.t_min,
                base.t_source - (walls_low - base.t_min)
            )
        },
    ));
    let regimes_in = |lo: f64, hi: f64| {
        let band: Vec<Regime> = s.below(lo, hi).into_iter().map(|i| s.regime(i)).collect();
        regime_counts(&band)
    };
    let (ok, n) = e.source_share(350.0, 450.0, |r, g| g == Regime::Steady && r.f_em() > 0.40);
    let (fl, fh) = s.range(&s.below(350.0, 450.0), SummaryRecord::f_em);
    claims.push(Claim::judged(
        ClaimId::SourceMid,
        e,
        format!("{ok} of {n} points steady with f_EM > 0.40 (f_EM {fl:.2}–{fh:.2})"),
        format!(
            "regimes in 350–450 °C: {}; f_EM {fl:.2}–{fh:.2}",
            regimes_in(350.0, 450.0)
        ),
    ));
    let (ok, n) = e.source_share(450.0, 701.0, |r, g| g == Regime::Steady && r.f_em() < 0.35);
    let (fl, fh) = s.range(&s.below(450.0, 701.0), SummaryRecord::f_em);
    claims.push(Claim::judged(
        ClaimId::SourceHigh,
        e,
        format!("{ok} of {n} points steady with f_EM < 0.35 (f_EM {fl:.2}–{fh:.2})"),
        format!(
            "regimes from 450 °C up: {}; f_EM {fl:.2}–{fh:.2}",
            regimes_in(450.0, 701.0)
        ),
    ));

    // 10.3.
    claims.push(Claim::judged(
        ClaimId::Stall,
        e,
        first_stall.map_or("no stall up to 9 N m".into(), |p| {
            format!("bisected stall boundary tau0* = {:.2} N m (analytic condition (40): {:.2} N m)", p.refined, p.analytic)
        }),
        format!(
            "τ_EM^max = {} N m; the analytic condition (40), τ̄_th + τ_EM^max < τ0 at the settled walls, puts the boundary at {:.2} N m",
            base.tau_em_max,
            first_stall.map_or(fre_model::analytic::stall_load(base), |b| b.analytic)
        ),
    ));
    let l = &e.load;
    // Efficiency net of the flywheel (η_settled): eq. (37) passes 1 near stall.
    let eta = |i: usize| l.records[i].eta_settled();
    let fem = |i: usize| l.records[i].f_em();
    let below = l.within(0.5, 3.0);
    let rising = e.eta_decrease_below_3() == 0.0;
    claims.push(Claim::judged(
        ClaimId::EtaRising,
        e,
        format!(
            "η_settled from {:.3} at 0.5 N m to {:.3} at 3 N m, {}",
            eta(below[0]),
            eta(*below.last().unwrap()),
            if rising { "monotone" } else { "not monotone" }
        ),
        format!(
            "η_settled by load over 0.5–3 N m: {}",
            below
                .iter()
                .map(|&i| format!("{:.3}", eta(i)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ));
    let (fl, fh) = l.range(&l.within(3.0, 6.0), SummaryRecord::f_em);
    let i6 = e.load_6();
    claims.push(Claim::judged(
        ClaimId::EtaPeak,
        e,
        match e.eta_peak() {
            Some(peak) => format!(
                "η_settled peaks at tau0 = {} N m ({:.3}; eq. (37) there: {:.3}); f_EM {fl:.3}–{fh:.3} over 3–6 N m",
                l.at[peak],
                eta(peak),
                l.records[peak].eta_load()
            ),
            None => format!("every load stalls; f_EM {fl:.3}–{fh:.3} over 3–6 N m"),
        },
        format!(
            "η_settled peaks at {} N m; the EM layer, whose energy counts in its denominator, is at its cap {:.0} % of the final quarter at 6 N m",
            e.eta_peak().map_or(f64::NAN, |i| l.at[i]),
            100.0 * l.records[i6].em_saturated_fraction
        ),
    ));
    let last_running = e.last_running_load();
    let rise = fem(last_running) - fem(i6);
    claims.push(Claim::judged(
        ClaimId::FEmRise,
        e,
        format!("f_EM {:.3} at 6 N m, {:.3} at {} N m (the last load that does not stall): +{rise:.3}", fem(i6), fem(last_running), l.at[last_running]),
        format!(
            "f_EM is already {:.2} at 6 N m: the EM layer is at its cap {:.0} % of the final quarter there",
            fem(i6),
            100.0 * l.records[i6].em_saturated_fraction
        ),
    ));

    // 10.4: the knee of the feasible (steady) gain pairs' front; the front of every pair is
    // shown beside it where its knee differs.
    let g = &e.gains;
    let (steady, front, k) = e.gain_front();
    let k_all = knee(&pareto_front(&FrontPoint::of_records(
        g.records,
        0,
        Effort::Energy,
    )));
    let unfiltered_note = match (k, k_all) {
        (Some(a), Some(b)) if a.index == b.index => String::new(),
        (_, Some(b)) => {
            let (kp, kd) = g.at[b.index];
            format!(
                "; the front of every pair, infeasible included, would put it at Kp = {kp}, Kd = {kd} ({})",
                g.regime(b.index)
            )
        }
        _ => String::new(),
    };
    let end = |p: Option<&FrontPoint>| p.map_or((f64::NAN, f64::NAN), |p| g.at[p.index]);
    claims.push(Claim::judged(
        ClaimId::Knee,
        e,
        match k {
            None => format!("no steady gain pair, so no feasible front{unfiltered_note}"),
            Some(k) => format!(
                "knee of the steady pairs at Kp = {}, Kd = {} (front of {}, {} of {} steady){unfiltered_note}",
                g.at[k.index].0,
                g.at[k.index].1,
                front.len(),
                steady.len(),
                g.len()
            ),
        },
        format!(
            "the steady front runs from Kp = {}, Kd = {} (least E_EM) to Kp = {}, Kd = {} (least ε_ω); regimes of the {} pairs: {}",
            end(front.first()).0,
            end(front.first()).1,
            end(front.last()).0,
            end(front.last()).1,
            g.len(),
            regime_counts(&g.regimes())
        ),
    ));

    controller_claims(e, th, &mut claims);

    // 6.4: the recommended gains.
    let regime = e.baseline.regime();
    claims.push(Claim::judged(
        ClaimId::Recommended,
        e,
        format!("{regime}, f_EM = {:.3}", r.f_em()),
        format!("the run is {regime} with an EM share of {:.2}", r.f_em()),
    ));

    // 7.2.
    let [s, p] = e.capped;
    claims.push(Claim::judged(
        ClaimId::CappedSlope,
        e,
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
    let [s, p] = e
        .controller
        .as_ref()
        .expect("fre reproduce runs the uncapped distributions")
        .uncapped;
    claims.push(Claim::judged(
        ClaimId::UncappedSame,
        e,
        format!(
            "final ω {} vs {} rad/s, E_EM {} vs {} J; per-coil EM energy max {:.1} vs {:.1} J",
            s.omega_final, p.omega_final, s.e_em, p.e_em, s.e_coil_max, p.e_coil_max
        ),
        "the two distributions differ in the run's records".into(),
    ));
    claims
}

/// The words around the paper's qualitative controller claims, each on a sweep built for it:
/// 6.4 (Kp too large oscillates, Kd too large is sluggish), 9.2 (Kd small relative to Kp
/// oscillates) and Proposition 6.2 (ω* approaches ω_target as Kω grows).
fn controller_claims(e: &ClaimRecords, th: &RegimeThresholds, claims: &mut Vec<Claim>) {
    let base = e.baseline.params;
    let c = e
        .controller
        .as_ref()
        .expect("fre reproduce runs the controller sweeps");

    // 6.4, Kp.
    let kps = &c.kp.at;
    let swings = c.kp_swings();
    let oscillating_kp = c.oscillating_kp_above(base.kp);
    let at_base = kps.iter().position(|&k| (k - base.kp).abs() < 1e-9);
    let last = kps.len() - 1;
    claims.push(Claim::judged(
        ClaimId::KpOscillation,
        e,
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
            regime_counts(&c.kp.regimes())
        ),
    ));

    // 6.4, Kd.
    let (rise_base, rise_max) = c.kd_rise_base_and_max(base.kd);
    let show = |t: f64| {
        if t.is_finite() {
            format!("{t:.2} s")
        } else {
            "never".into()
        }
    };
    claims.push(Claim::judged(
        ClaimId::KdSluggish,
        e,
        format!(
            "rise time to ω_target − {} rad/s: {} at Kd = {}, {} at Kd = {}",
            th.speed_band,
            show(rise_base),
            base.kd,
            show(rise_max),
            c.kd_rise[c.kd_rise.len() - 1].0
        ),
        format!(
            "rise times along Kd {}: {}",
            c.kd_rise
                .iter()
                .map(|(k, _)| k.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            c.kd_rise
                .iter()
                .map(|&(_, t)| show(t))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    ));

    // 9.2.
    let (osc, calm) = c.oscillation_ratios();
    let max_osc_ratio = osc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min_calm_ratio = calm.iter().copied().fold(f64::INFINITY, f64::min);
    claims.push(Claim::judged(
        ClaimId::KdSmallOscillation,
        e,
        if osc.is_empty() {
            "no oscillatory run on Kp 0.8..3.2 × Kd 0..0.4".into()
        } else {
            format!(
                "{} of {} runs oscillatory, at Kd/Kp up to {:.3}; the runs that do not oscillate start at Kd/Kp = {:.3}",
                osc.len(),
                c.oscillation.len(),
                max_osc_ratio,
                min_calm_ratio
            )
        },
        format!(
            "regimes on Kp 0.8..3.2 × Kd 0..0.4: {}",
            regime_counts(&c.oscillation.regimes())
        ),
    ));

    // Proposition 6.2.
    let offsets = c.kw_offsets(base.omega_target);
    let kws = &c.kw.at;
    let falling = offsets.windows(2).all(|w| w[1] <= w[0] + 0.01);
    let n = offsets.len() - 1;
    claims.push(Claim::judged(
        ClaimId::KwDroop,
        e,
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
            regime_counts(&c.kw.regimes())
        ),
    ));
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
