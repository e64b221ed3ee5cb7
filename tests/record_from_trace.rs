//! The summary record against its own run's dense trace: every field the trace carries the
//! data for is recomputed here, with code written from MODEL.md's definitions (windows by
//! start-of-step time, final-quarter statistics, eq. (39), cumulative energies), not from the
//! accumulators. On the baseline and on configurations covering every option, in both
//! precisions.
//!
//! Not covered here (the trace has no per-coil torques, no in-arc flags and no heat flows):
//! the per-coil energies, the dark and saturated fractions, and the heat ledger, which
//! `model_invariants` checks through its balance.

mod common;

use common::baseline;
use fre::cpu::simulate_traced;
use fre::model::engine::window_start;
use fre::model::{Distribution, Injection, Params, Precision};

/// The configurations: the baseline and one per option of the kernel.
fn configurations() -> Vec<(&'static str, Params)> {
    let b = baseline();
    vec![
        ("baseline", b.clone()),
        (
            "per_event injection",
            Params {
                injection: Injection::PerEvent,
                ..b.clone()
            },
        ),
        (
            "proportional",
            Params {
                distribution: Distribution::Proportional,
                ..b.clone()
            },
        ),
        (
            "per-coil cap",
            Params {
                tau_coil_max: Some(b.tau_em_max / 3.0),
                ..b.clone()
            },
        ),
        (
            "kd filter",
            Params {
                kd_filter_tau: 0.05,
                ..b.clone()
            },
        ),
        (
            "N = 1",
            Params {
                n_chambers: 1,
                ..b.clone()
            },
        ),
        (
            "N = 32",
            Params {
                n_chambers: 32,
                theta_pw_deg: 10.0,
                ..b.clone()
            },
        ),
    ]
}

/// |a − b| within `rel` of the larger magnitude (and `abs` near zero).
fn close(name: &str, what: &str, record: f64, trace: f64, rel: f64) {
    let tol = rel * record.abs().max(trace.abs()) + 1e-12;
    assert!(
        (record - trace).abs() <= tol,
        "{name}: {what}: record {record} vs trace {trace} (tolerance {tol:.3e})"
    );
}

#[test]
fn every_traced_field_of_the_record_follows_from_the_trace() {
    for (precision, rel) in [(Precision::F64, 1e-9), (Precision::F32, 2e-5)] {
        for (name, p) in configurations() {
            let trace = simulate_traced(&p, precision, 1);
            let r = &trace.record;
            let n = p.n_steps() as usize;
            // Rows 0..n are the start states of steps 0..n−1; row n is the end state at T.
            assert_eq!(trace.samples.len(), n + 1, "{name}");
            let rows = &trace.samples;
            let start = |num: u64, den: u64| window_start(n as u32, num, den) as usize;
            let (w1, w2, fq) = (start(1, 4), start(5, 8), start(3, 4));
            // The window boundaries are the first steps starting at or after T/4, 5T/8, 3T/4.
            let t_end = n as f64 * p.dt;
            for (k, frac) in [(w1, 0.25), (w2, 0.625), (fq, 0.75)] {
                assert!(rows[k].t >= frac * t_end - 1e-9 && rows[k - 1].t < frac * t_end - 1e-9);
            }
            let end = &rows[n];
            // Energies: the cumulative sums at the window starts and at the end.
            close(name, "E_th", r.e_th, end.e_th, rel);
            close(name, "E_EM", r.e_em, end.e_em, rel);
            close(name, "E_fr", r.e_fr, end.e_fr, rel);
            close(name, "E_load", r.e_load, end.e_load, rel);
            let bounds = [0, w1, w2, n];
            for w in 0..3 {
                let (a, b) = (&rows[bounds[w]], &rows[bounds[w + 1]]);
                let scale = r.e_th.abs() + r.e_em.abs();
                let near = |what: &str, x: f64, y: f64| {
                    assert!(
                        (x - y).abs() <= rel * scale + 1e-9,
                        "{name}: {what} window {w}: record {x} vs trace {y}"
                    )
                };
                near("E_th", r.e_th_window[w], b.e_th - a.e_th);
                near("E_EM", r.e_em_window[w], b.e_em - a.e_em);
            }
            let scale = r.e_th.abs() + r.e_em.abs();
            let near = |what: &str, x: f64, y: f64| {
                assert!(
                    (x - y).abs() <= rel * scale + 1e-9,
                    "{name}: {what}: record {x} vs trace {y}"
                )
            };
            near(
                "E_load over the final quarter",
                r.e_load_fq,
                end.e_load - rows[fq].e_load,
            );
            near(
                "E_th + E_EM over the final quarter",
                r.e_input_fq,
                (end.e_th + end.e_em) - (rows[fq].e_th + rows[fq].e_em),
            );
            // Final-quarter statistics over the start-of-step values of steps fq..n−1.
            let quarter = &rows[fq..n];
            let m = quarter.len() as f64;
            let err_sq: f64 = quarter
                .iter()
                .map(|s| (s.omega - p.omega_target).powi(2))
                .sum();
            // Eq. (39): ε_ω = sqrt((4/T)·Σ e²·dt) over the final quarter.
            close(
                name,
                "ε_ω",
                r.eps_omega,
                (4.0 / t_end * err_sq * p.dt).sqrt(),
                rel,
            );
            let mean = quarter.iter().map(|s| s.omega).sum::<f64>() / m;
            close(name, "mean ω", r.omega_mean, mean, rel);
            let (lo, hi) = quarter
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), s| {
                    (l.min(s.omega), h.max(s.omega))
                });
            close(name, "min ω", r.omega_min, lo, rel);
            close(name, "max ω", r.omega_max, hi, rel);
            // The least-squares slope of ω over time, centred.
            let t_mean = quarter.iter().map(|s| s.t).sum::<f64>() / m;
            let (sxy, sxx) = quarter.iter().fold((0.0, 0.0), |(xy, xx), s| {
                (
                    xy + (s.t - t_mean) * (s.omega - mean),
                    xx + (s.t - t_mean).powi(2),
                )
            });
            let slope = sxy / sxx;
            assert!(
                (r.omega_slope - slope).abs() <= 1e3 * rel * (1.0 + slope.abs()),
                "{name}: slope record {} vs trace {slope}",
                r.omega_slope
            );
            let walls: f64 = quarter
                .iter()
                .map(|s| s.t_wall.iter().sum::<f64>() / s.t_wall.len() as f64)
                .sum::<f64>()
                / m;
            close(name, "mean wall", r.t_wall_mean, walls, rel);
            let coldest = quarter
                .iter()
                .flat_map(|s| s.t_wall.iter().copied())
                .fold(f64::INFINITY, f64::min);
            close(name, "coldest wall", r.t_wall_min, coldest, rel);
            let tau_mean = quarter.iter().map(|s| s.tau_th).sum::<f64>() / m;
            close(name, "mean τ_th", r.tau_th_mean, tau_mean, rel);
            let (tlo, thi) = quarter
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), s| {
                    (l.min(s.tau_th), h.max(s.tau_th))
                });
            close(name, "min τ_th", r.tau_th_min, tlo, rel);
            close(name, "max τ_th", r.tau_th_max, thi, rel);
            // Whole run: peak ω and coldest core over every state, the start and end included.
            let peak = rows
                .iter()
                .map(|s| s.omega)
                .fold(f64::NEG_INFINITY, f64::max);
            close(name, "peak ω", r.omega_peak, peak, rel);
            let core_min = rows.iter().map(|s| s.t_core).fold(f64::INFINITY, f64::min);
            close(name, "coldest core", r.t_core_min, core_min, rel);
            // The end state, and the kinetic energies at the start, the final quarter, the end.
            close(name, "final ω", r.omega_final, end.omega, rel);
            close(name, "final core", r.t_core_final, end.t_core, rel);
            let half_i = 0.5 * p.inertia;
            close(
                name,
                "KE at the final quarter's start",
                r.ke_fq_start,
                half_i * rows[fq].omega.powi(2),
                10.0 * rel,
            );
            close(
                name,
                "KE at the end",
                r.ke_end,
                half_i * end.omega.powi(2),
                10.0 * rel,
            );
        }
    }
}
