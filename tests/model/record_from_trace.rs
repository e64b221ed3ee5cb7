//! The summary record against its own run's dense trace: every field the trace carries the
//! data for is recomputed here, with code written from MODEL.md's definitions (windows by
//! start-of-step time, final-quarter statistics, eq. (39), cumulative energies), not from the
//! accumulators. On the baseline and on configurations covering every option, in both
//! precisions. Every column of the record's table (`fre::model::columns`) that a backend
//! accumulates must be checked here: a new column fails the test until it is. The GPU record
//! reaches the trace through `gpu_backend`, which holds it to CPU-f32 on every column of the
//! same table, on the same options.

use crate::common;

use std::collections::BTreeSet;

use common::baseline;
use fre::cpu::simulate_traced;
use fre::model::coefficients::window_start;
use fre::model::record::{column, COLUMNS};
use fre::model::trace::TraceSample as Sample;
use fre::model::{Distribution, Injection, Params, Precision, SummaryRecord};

/// The configurations: the baseline, every option of the step (`common::options`), and the
/// shapes and loads whose branches the record must also follow.
fn configurations() -> Vec<(&'static str, Params)> {
    let b = baseline();
    let mut out = vec![("baseline", b.clone())];
    out.extend(common::options::options(&b));
    out.extend([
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
        // A cold source, where chambers go dark in their arcs.
        (
            "cold source",
            Params {
                t_source: 240.0,
                t_core0: None,
                ..b.clone()
            },
        ),
    ]);
    out
}

/// One run's record and the columns checked against its trace so far. Each check names the
/// column as the table does and reads the record's value through the table.
struct Check<'a> {
    case: String,
    record: &'a SummaryRecord,
    seen: &'a mut BTreeSet<&'static str>,
}

impl Check<'_> {
    fn value(&mut self, name: &str) -> f64 {
        let c = column(name).unwrap_or_else(|| panic!("no column {name} in the table"));
        self.seen.insert(c.name);
        (c.value)(self.record)
    }

    /// The column within `rel` of the larger magnitude (and 1e-12 near zero).
    fn close(&mut self, name: &str, trace: f64, rel: f64) {
        let record = self.value(name);
        let tol = rel * record.abs().max(trace.abs()) + 1e-12;
        assert!(
            (record - trace).abs() <= tol,
            "{}: {name}: record {record} vs trace {trace} (tolerance {tol:.3e})",
            self.case
        );
    }

    /// The column within `tol` absolute.
    fn within(&mut self, name: &str, trace: f64, tol: f64) {
        let record = self.value(name);
        assert!(
            (record - trace).abs() <= tol,
            "{}: {name}: record {record} vs trace {trace} (tolerance {tol:.3e})",
            self.case
        );
    }
}

#[test]
fn every_accumulated_column_of_the_record_follows_from_the_trace() {
    let mut seen = BTreeSet::new();
    for (precision, rel) in [(Precision::F64, 1e-9), (Precision::F32, 3e-5)] {
        for (name, p) in configurations() {
            let trace = simulate_traced(&p, precision, 1);
            let mut ck = Check {
                case: format!("{name} ({precision:?})"),
                record: &trace.record,
                seen: &mut seen,
            };
            check_windows_and_quarter(&mut ck, &p, &trace.samples, rel);
            check_coils_fractions_and_ledger(&mut ck, &p, &trace.samples, rel);
        }
    }
    let unchecked: Vec<&str> = COLUMNS
        .iter()
        .filter(|c| !c.is_derived() && !seen.contains(c.name))
        .map(|c| c.name)
        .collect();
    assert!(
        unchecked.is_empty(),
        "columns with no check against the trace: {unchecked:?}"
    );
}

/// Energies, windows, final-quarter statistics, whole-run extremes and the end state.
fn check_windows_and_quarter(ck: &mut Check, p: &Params, rows: &[Sample], rel: f64) {
    let name = ck.case.clone();
    let n = p.n_steps() as usize;
    // Rows 0..n are the start states of steps 0..n−1; row n is the end state at T.
    assert_eq!(rows.len(), n + 1, "{name}");
    assert!(rows
        .iter()
        .all(|s| s.omega.is_finite() && s.t_core.is_finite()));
    ck.within("non_finite", 0.0, 0.0);
    ck.within("steps_run", n as f64, 0.0);
    let start = |num: u64, den: u64| window_start(n as u32, num, den) as usize;
    let (w1, w2, fq) = (start(1, 4), start(5, 8), start(3, 4));
    // The window boundaries are the first steps starting at or after T/4, 5T/8, 3T/4.
    let t_end = n as f64 * p.dt;
    for (k, frac) in [(w1, 0.25), (w2, 0.625), (fq, 0.75)] {
        assert!(rows[k].t >= frac * t_end - 1e-9 && rows[k - 1].t < frac * t_end - 1e-9);
    }
    let end = &rows[n];
    // Energies: the cumulative sums at the window starts and at the end.
    ck.close("e_th", end.e_th, rel);
    ck.close("e_em", end.e_em, rel);
    ck.close("e_fr", end.e_fr, rel);
    ck.close("e_load", end.e_load, rel);
    // Partial energies, held to the precision's tolerance of the run's whole input.
    let scale = rel * (ck.record.e_th.abs() + ck.record.e_em.abs()) + 1e-9;
    let bounds = [0, w1, w2, n];
    for w in 0..3 {
        let (a, b) = (&rows[bounds[w]], &rows[bounds[w + 1]]);
        ck.within(&format!("e_th_w{w}"), b.e_th - a.e_th, scale);
        ck.within(&format!("e_em_w{w}"), b.e_em - a.e_em, scale);
    }
    // The control power over the settled window: its EM energy over its duration.
    let settled_s = rows[n].t - rows[w2].t;
    ck.within(
        "p_em_w2",
        (end.e_em - rows[w2].e_em) / settled_s,
        scale / settled_s,
    );
    ck.within("e_load_fq", end.e_load - rows[fq].e_load, scale);
    ck.within(
        "e_input_fq",
        (end.e_th + end.e_em) - (rows[fq].e_th + rows[fq].e_em),
        scale,
    );
    // Final-quarter statistics over the start-of-step values of steps fq..n−1.
    let quarter = &rows[fq..n];
    let m = quarter.len() as f64;
    let err_sq: f64 = quarter
        .iter()
        .map(|s| (s.omega - p.omega_target).powi(2))
        .sum();
    // Eq. (39): ε_ω = sqrt((4/T)·Σ e²·dt) over the final quarter.
    ck.close("eps_omega", (4.0 / t_end * err_sq * p.dt).sqrt(), rel);
    let mean = quarter.iter().map(|s| s.omega).sum::<f64>() / m;
    ck.close("omega_mean", mean, rel);
    let (lo, hi) = extremes(quarter.iter().map(|s| s.omega));
    ck.close("omega_min", lo, rel);
    ck.close("omega_max", hi, rel);
    // The least-squares slope of ω over time, centred.
    let t_mean = quarter.iter().map(|s| s.t).sum::<f64>() / m;
    let (sxy, sxx) = quarter.iter().fold((0.0, 0.0), |(xy, xx), s| {
        (
            xy + (s.t - t_mean) * (s.omega - mean),
            xx + (s.t - t_mean).powi(2),
        )
    });
    let slope = sxy / sxx;
    ck.within("omega_slope", slope, 1e3 * rel * (1.0 + slope.abs()));
    let walls: f64 = quarter
        .iter()
        .map(|s| s.t_wall.iter().sum::<f64>() / s.t_wall.len() as f64)
        .sum::<f64>()
        / m;
    ck.close("t_wall_mean", walls, rel);
    let (coldest, _) = extremes(quarter.iter().flat_map(|s| s.t_wall.iter().copied()));
    ck.close("t_wall_min", coldest, rel);
    ck.close(
        "tau_th_mean",
        quarter.iter().map(|s| s.tau_th).sum::<f64>() / m,
        rel,
    );
    let (tlo, thi) = extremes(quarter.iter().map(|s| s.tau_th));
    ck.close("tau_th_min", tlo, rel);
    ck.close("tau_th_max", thi, rel);
    // Late speed deviation: the window [5T/8, T], its steps' start speeds and the end state.
    let late = rows[w2..=n]
        .iter()
        .map(|s| (s.omega - p.omega_target).abs())
        .fold(0.0, f64::max);
    ck.close("late_speed_dev_max", late, rel);
    // Whole run: peak ω and coldest core over every state, the start and end included.
    let (_, peak) = extremes(rows.iter().map(|s| s.omega));
    ck.close("omega_peak", peak, rel);
    let (core_min, _) = extremes(rows.iter().map(|s| s.t_core));
    ck.close("t_core_min", core_min, rel);
    // The end state, and the kinetic energies at the start, the final quarter, the end.
    ck.close("omega_final", end.omega, rel);
    ck.close("t_core_final", end.t_core, rel);
    // The governor's integral: the end state's, and the share of its sample steps (every
    // n_s-th, n_s = t_s/dt; every step without t_s) it was held.
    ck.close("i_final", end.integral, rel);
    let held = rows[..n].iter().filter(|s| s.integrator_held).count();
    let n_s = p.t_s.map_or(1, |t_s| (t_s / p.dt).round() as usize);
    let samples = (0..n).filter(|k| k % n_s == 0).count();
    ck.within(
        "integrator_held_fraction",
        held as f64 / samples as f64,
        0.0,
    );
    let half_i = 0.5 * p.inertia;
    ck.close("ke_fq_start", half_i * rows[fq].omega.powi(2), 10.0 * rel);
    ck.close("ke_end", half_i * end.omega.powi(2), 10.0 * rel);
    ck.close("ke_0", half_i * rows[0].omega.powi(2), 10.0 * rel);
    let (wmin, wmax) = extremes(end.t_wall.iter().copied());
    ck.close("t_wall_final_min", wmin, rel);
    ck.close("t_wall_final_max", wmax, rel);
    let mean_end = end.t_wall.iter().sum::<f64>() / end.t_wall.len() as f64;
    ck.close("t_wall_final_mean", mean_end, rel);
    // ω-clamp steps: those whose free update ω + dt·τ_net/I would go below zero.
    let clamps = rows[..n]
        .iter()
        .filter(|s| {
            let net = s.tau_th + s.tau_em - s.tau_fr - s.tau_load;
            s.omega + p.dt * net / p.inertia < 0.0
        })
        .count();
    ck.within("omega_clamp_steps", clamps as f64, 0.0);
}

/// Per-coil energies, the dark and saturated fractions of the final quarter, and the heat
/// ledger's flows, each from its own formula.
fn check_coils_fractions_and_ledger(ck: &mut Check, p: &Params, rows: &[Sample], rel: f64) {
    let n = p.n_steps() as usize;
    let nc = p.n_chambers as usize;
    // Per-coil energies: Σ τ_EM,i·Δθ with the step's Δθ from the unwrapped angle.
    let mut e_coil = vec![0.0; nc];
    for k in 0..n {
        let dtheta = rows[k + 1].theta - rows[k].theta;
        for (e, t) in e_coil.iter_mut().zip(&rows[k].tau_em_coil) {
            *e += t * dtheta;
        }
    }
    let (emin, emax) = extremes(e_coil.iter().copied());
    let scale = rel * ck.record.e_em.abs().max(1.0);
    ck.within("e_coil_max", emax, scale);
    ck.within("e_coil_min", emin, scale);
    // Final quarter: saturated steps (the command at its cap) and dark in-arc time.
    let fq = window_start(n as u32, 3, 4) as usize;
    let quarter = &rows[fq..n];
    let saturated = quarter
        .iter()
        .filter(|s| s.tau_em_cmd >= p.tau_em_max)
        .count();
    ck.within(
        "em_saturated_fraction",
        saturated as f64 / quarter.len() as f64,
        0.0,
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
    // The angle in the trace is the unwrapped one, the kernel's the wrapped one: an arc's edge
    // can fall on the other side of one step in a few of the thousands of chamber-steps.
    ck.within("dark_fraction", dark_fraction, 2e-3);
    if ck.case.starts_with("cold source") {
        assert!(
            dark_fraction > 0.05,
            "the cold case goes dark: {dark_fraction}"
        );
    }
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
    let r = ck.record;
    let flows = (r.heat_input.abs() + r.heat_cool.abs() + r.heat_inj.abs()).max(1.0);
    ck.within("heat_input", input, 1e-4 * flows);
    ck.within("heat_cool", cool, 1e-4 * flows);
    ck.within("heat_inj", inj, 1e-4 * flows);
    // Heat stored: the walls' and the core's change of temperature times their capacity.
    let walls_change: f64 = rows[n]
        .t_wall
        .iter()
        .zip(&rows[0].t_wall)
        .map(|(a, b)| a - b)
        .sum();
    let stored = p.c_wall * walls_change + p.c_core * (rows[n].t_core - rows[0].t_core);
    ck.within("heat_stored", stored, 1e-4 * flows);
}

/// (min, max) of the values.
fn extremes(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    })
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
    // Measured: 1 390 of the first eight configurations' 40 000 rows (the rest carry no command
    // or one active chamber, where the rules agree); each is an exact check of the split, so
    // 100 is plenty to tell them apart.
    assert!(
        rules_differ >= 100,
        "the slope and proportional rules differ on only {rules_differ} of {rows_seen} rows"
    );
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
