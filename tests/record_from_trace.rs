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
        (
            "stalling load",
            Params {
                tau0: 25.0,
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
            // Partial energies, held to the precision's tolerance of the run's whole input.
            let scale = r.e_th.abs() + r.e_em.abs();
            let near = |what: &str, x: f64, y: f64| {
                assert!(
                    (x - y).abs() <= rel * scale + 1e-9,
                    "{name}: {what}: record {x} vs trace {y}"
                )
            };
            let bounds = [0, w1, w2, n];
            for w in 0..3 {
                let (a, b) = (&rows[bounds[w]], &rows[bounds[w + 1]]);
                near(
                    &format!("E_th window {w}"),
                    r.e_th_window[w],
                    b.e_th - a.e_th,
                );
                near(
                    &format!("E_EM window {w}"),
                    r.e_em_window[w],
                    b.e_em - a.e_em,
                );
            }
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
            close(
                name,
                "KE at the start",
                r.ke_0,
                half_i * rows[0].omega.powi(2),
                10.0 * rel,
            );
            assert_eq!(r.steps_run as usize, n, "{name}");
            let mean_end = end.t_wall.iter().sum::<f64>() / end.t_wall.len() as f64;
            close(name, "mean end wall", r.t_wall_final_mean, mean_end, rel);
            // Heat stored: the walls' and the core's change of temperature times their capacity.
            let walls_change: f64 = end
                .t_wall
                .iter()
                .zip(&rows[0].t_wall)
                .map(|(a, b)| a - b)
                .sum();
            let stored = p.c_wall * walls_change + p.c_core * (end.t_core - rows[0].t_core);
            let flows = r.heat_input.abs() + r.heat_cool.abs();
            assert!(
                (r.heat_stored - stored).abs() <= 1e-4 * flows.max(1.0),
                "{name}: heat stored {} vs {stored}",
                r.heat_stored
            );
            // ω-clamp steps: those whose free update ω + dt·τ_net/I would go below zero.
            let clamps = rows[..n]
                .iter()
                .filter(|s| {
                    let net = s.tau_th + s.tau_em - s.tau_fr - s.tau_load;
                    s.omega + p.dt * net / p.inertia < 0.0
                })
                .count();
            assert_eq!(
                r.omega_clamp_steps as usize, clamps,
                "{name} ({precision:?})"
            );
        }
    }
}

/// MODEL.md step 6's split of the command over the coils, from one trace row's chamber
/// torques and the previous row's: the expected τ_EM,i before any cap.
fn expected_shares(p: &Params, cmd: f64, tau: &[f64], prev: Option<&[f64]>) -> Vec<f64> {
    let n = tau.len();
    let total: f64 = tau.iter().sum();
    let proportional = || -> Vec<f64> {
        if total > 1e-12 {
            tau.iter().map(|t| cmd * t / total).collect()
        } else {
            vec![cmd / n as f64; n]
        }
    };
    if p.distribution == Distribution::Proportional {
        return proportional();
    }
    // Falling-edge weights w_i = max(−(τ_i − τ_i,prev)/dt, 0), 0 on the first step.
    let w: Vec<f64> = match prev {
        None => vec![0.0; n],
        Some(prev) => tau
            .iter()
            .zip(prev)
            .map(|(t, q)| ((q - t) / p.dt).max(0.0))
            .collect(),
    };
    let sum_w: f64 = w.iter().sum();
    if sum_w > 1e-9 {
        w.iter().map(|x| cmd * x / sum_w).collect()
    } else {
        proportional()
    }
}

/// Whether chamber `i` is in its arc at unwrapped angle `theta`.
fn in_arc(p: &Params, theta: f64, i: usize) -> bool {
    let two_pi = std::f64::consts::TAU;
    let theta0 = i as f64 * two_pi / p.n_chambers as f64;
    (theta - theta0).rem_euclid(two_pi) < p.theta_pw()
}

#[test]
fn every_row_keeps_the_torque_bounds_and_the_coils_get_their_own_share() {
    let mut rules_differ = 0usize;
    let mut rows_seen = 0usize;
    for (name, p) in configurations() {
        let trace = simulate_traced(&p, Precision::F64, 1);
        let n = p.n_steps() as usize;
        let cap = p.tau_coil_max.unwrap_or(f64::INFINITY);
        for k in 0..n {
            let s = &trace.samples[k];
            // 0 ≤ τ_EM ≤ τ_EM^max, for the command and for the torque that acts.
            assert!(
                (0.0..=p.tau_em_max).contains(&s.tau_em_cmd),
                "{name} row {k}"
            );
            assert!(
                s.tau_em >= 0.0 && s.tau_em <= p.tau_em_max + 1e-12,
                "{name} row {k}"
            );
            let prev = (k > 0).then(|| trace.samples[k - 1].tau_th_i.as_slice());
            let want = expected_shares(&p, s.tau_em_cmd, &s.tau_th_i, prev);
            for (i, (&got, &w)) in s.tau_em_coil.iter().zip(&want).enumerate() {
                assert!(
                    got <= cap,
                    "{name} row {k} coil {i}: {got} over the cap {cap}"
                );
                let w = w.min(cap);
                assert!(
                    (got - w).abs() <= 1e-12 * (1.0 + w.abs()),
                    "{name} row {k} coil {i}: {got}, MODEL.md step 6 gives {w}"
                );
            }
            let coil_sum: f64 = s.tau_em_coil.iter().sum();
            if p.tau_coil_max.is_some() {
                assert!((s.tau_em - coil_sum).abs() <= 1e-12 * (1.0 + coil_sum));
            } else {
                assert_eq!(
                    s.tau_em, s.tau_em_cmd,
                    "{name} row {k}: no cap, the command acts"
                );
                assert!((coil_sum - s.tau_em_cmd).abs() <= 1e-12 * (1.0 + coil_sum));
            }
            // How often the slope and proportional rules split differently: the test above
            // tells them apart only on such rows.
            if p.distribution == Distribution::Slope && p.tau_coil_max.is_none() {
                let other = expected_shares(
                    &Params {
                        distribution: Distribution::Proportional,
                        ..p.clone()
                    },
                    s.tau_em_cmd,
                    &s.tau_th_i,
                    prev,
                );
                rows_seen += 1;
                if want
                    .iter()
                    .zip(&other)
                    .any(|(a, b)| (a - b).abs() > 1e-6 * (1.0 + a.abs()))
                {
                    rules_differ += 1;
                }
            }
        }
    }
    // Measured: 1 390 of 40 000 rows (the rest carry no command or one active chamber, where
    // the rules agree); each is an exact check of the split, so 100 is plenty to tell them apart.
    assert!(
        rules_differ >= 100,
        "the slope and proportional rules differ on only {rules_differ} of {rows_seen} rows"
    );
}

#[test]
fn per_coil_energies_fractions_and_heat_ledger_follow_from_the_trace() {
    let b = baseline();
    let mut cases = configurations();
    // A cold source, where chambers go dark in their arcs.
    cases.push((
        "cold source",
        Params {
            t_source: 240.0,
            t_core0: None,
            ..b.clone()
        },
    ));
    for (precision, rel) in [(Precision::F64, 1e-9), (Precision::F32, 3e-5)] {
        for (name, p) in &cases {
            let trace = simulate_traced(p, precision, 1);
            let r = &trace.record;
            let n = p.n_steps() as usize;
            let rows = &trace.samples;
            let nc = p.n_chambers as usize;
            // Per-coil energies: Σ τ_EM,i·Δθ with the step's Δθ from the unwrapped angle.
            let mut e_coil = vec![0.0; nc];
            for k in 0..n {
                let dtheta = rows[k + 1].theta - rows[k].theta;
                for (e, t) in e_coil.iter_mut().zip(&rows[k].tau_em_coil) {
                    *e += t * dtheta;
                }
            }
            let emax = e_coil.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let emin = e_coil.iter().copied().fold(f64::INFINITY, f64::min);
            let scale = r.e_em.abs().max(1.0);
            assert!(
                (r.e_coil_max - emax).abs() <= rel * scale,
                "{name}: {} vs {emax}",
                r.e_coil_max
            );
            assert!(
                (r.e_coil_min - emin).abs() <= rel * scale,
                "{name}: {} vs {emin}",
                r.e_coil_min
            );
            // Final quarter: saturated steps (the command at its cap) and dark in-arc time.
            let fq = window_start(n as u32, 3, 4) as usize;
            let quarter = &rows[fq..n];
            let saturated = quarter
                .iter()
                .filter(|s| s.tau_em_cmd >= p.tau_em_max)
                .count();
            assert_eq!(
                r.em_saturated_fraction,
                saturated as f64 / quarter.len() as f64,
                "{name} ({precision:?})"
            );
            let (mut arc, mut dark) = (0usize, 0usize);
            for s in quarter {
                for i in 0..nc {
                    if in_arc(p, s.theta, i) {
                        arc += 1;
                        dark += (s.t_wall[i] <= p.t_min) as usize;
                    }
                }
            }
            let dark_fraction = if arc == 0 {
                0.0
            } else {
                dark as f64 / arc as f64
            };
            assert!(
                (r.dark_fraction - dark_fraction).abs() <= 2e-3,
                "{name}: dark {} vs {dark_fraction}",
                r.dark_fraction
            );
            // The heat ledger's flows, each summed over the steps from its own formula.
            let (mut input, mut cool, mut inj) = (0.0, 0.0, 0.0);
            for s in &rows[..n] {
                input += p.k_input * (p.t_source - s.t_core) * p.dt;
                for i in 0..nc {
                    let t = s.t_wall[i];
                    cool += p.k_cool * (t - p.t_amb) * p.dt;
                    if in_arc(p, s.theta, i) && t > p.t_min {
                        let q = p.m_inj * (p.c_water * (t - p.t_inj) + p.h_vap);
                        let rate = match p.injection {
                            Injection::Paper => q,
                            Injection::PerEvent => q * s.omega / p.theta_pw(),
                        };
                        inj += rate * p.dt;
                    }
                }
            }
            let flows = r.heat_input.abs() + r.heat_cool.abs() + r.heat_inj.abs();
            for (what, record, trace) in [
                ("heat input", r.heat_input, input),
                ("cooling", r.heat_cool, cool),
                ("injection", r.heat_inj, inj),
            ] {
                assert!(
                    (record - trace).abs() <= 1e-4 * flows.max(1.0),
                    "{name} ({precision:?}): {what}: record {record} vs trace {trace}"
                );
            }
            if *name == "cold source" {
                assert!(
                    r.dark_fraction > 0.05,
                    "the cold case goes dark: {}",
                    r.dark_fraction
                );
            }
        }
    }
}

#[test]
fn without_a_cap_the_distributions_move_the_rotor_alike_and_split_the_energy_differently() {
    let slope = baseline();
    let proportional = Params {
        distribution: Distribution::Proportional,
        ..slope.clone()
    };
    let (a, b) = (
        simulate_traced(&slope, Precision::F64, 1),
        simulate_traced(&proportional, Precision::F64, 1),
    );
    assert_eq!(a.record.omega_final, b.record.omega_final);
    assert_eq!(a.record.e_em, b.record.e_em);
    assert_eq!(a.record.eps_omega, b.record.eps_omega);
    // The same total, split differently: the largest coil energy differs.
    let d = (a.record.e_coil_max - b.record.e_coil_max).abs();
    assert!(
        d > 1e-3,
        "per-coil energy max {} vs {}",
        a.record.e_coil_max,
        b.record.e_coil_max
    );
}
