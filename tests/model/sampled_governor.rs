//! The governor as a sampled controller (MODEL.md, `t_s`): with t_s = dt every record is the
//! paper governor's bit for bit; with n_s = 4 a record is the contract's step computed
//! independently (`reference_step`), on every backend; the dense trace holds the command
//! between samples and moves the integral only at them; a t_s that is not a whole multiple of
//! dt is refused naming `t_s`.

use crate::common;
use crate::reference_step::local_run;

use common::{baseline, rel_diff, same_bits, Backend};
use fre::cpu::simulate_traced;
use fre::model::{validate, Params, Precision};

/// A governor with every part the sample period touches: integral action with its hold (a
/// heavy load saturates the command while the rotor spins up), a filtered derivative.
fn sampled(t_s: Option<f64>, t_end: f64) -> Params {
    Params {
        t_source: 500.0,
        t_core0: None,
        tau0: 4.0,
        ki: 0.5,
        kd: 0.2,
        kd_filter_tau: 0.05,
        t_s,
        t_end,
        ..baseline()
    }
}

/// t_s = dt (and t_s within the contract's 1e-9 of dt) is the paper governor: the same bits on
/// every backend, for the raw and the filtered derivative, with and without integral action.
fn equal_to_dt_is_the_paper_governor(backend: Backend) {
    let mut designs = Vec::new();
    for (ki, filter) in [(0.0, 0.0), (0.5, 0.0), (0.0, 0.05), (0.5, 0.05)] {
        let p = Params {
            ki,
            kd_filter_tau: filter,
            ..sampled(None, 2.0)
        };
        designs.push(p.clone());
        designs.push(Params {
            t_s: Some(p.dt),
            ..p.clone()
        });
        designs.push(Params {
            t_s: Some(p.dt * (1.0 + 5e-10)),
            ..p
        });
    }
    let records = backend.run(&designs);
    for (chunk, p) in records.chunks(3).zip(designs.iter().step_by(3)) {
        for r in &chunk[1..] {
            assert!(
                same_bits(&chunk[0], r),
                "{backend:?}: ki {} kd_filter_tau {}",
                p.ki,
                p.kd_filter_tau
            );
        }
    }
}
for_each_backend!(t_s_equal_to_dt, equal_to_dt_is_the_paper_governor);

/// The record of a governor sampled every 4 steps against the contract's step written in the
/// test: f64 within 1e-12 relative (the two round their reciprocals differently; measured 1e-15), f32 and the
/// GPU within 1e-4 relative and one sample step of each count. Over 2 s of spin-up, when the
/// loop is not yet amplifying rounding, and far from the same design sampled every step.
fn sampled_every_four_steps_is_the_contract_s_step(backend: Backend) {
    let p = sampled(Some(0.004), 2.0);
    assert_eq!(p.steps_per_sample(), 4);
    let fre = backend.run_one(&p);
    let local = local_run(&p, true);
    let every_step = local_run(&sampled(None, 2.0), true);
    let (tol, count_tol) = match backend {
        Backend::CpuF64 => (1e-12, 0.0),
        Backend::CpuF32 | Backend::Gpu => (1e-4, 1.0),
    };
    let fields = [
        ("e_em", fre.e_em, local.e_em, every_step.e_em),
        ("i_final", fre.i_final, local.i_final, every_step.i_final),
        (
            "eps_omega",
            fre.eps_omega,
            local.eps_omega,
            every_step.eps_omega,
        ),
        (
            "omega_final",
            fre.omega_final,
            local.omega_final,
            every_step.omega_final,
        ),
    ];
    for (name, got, want, unsampled) in fields {
        println!("{backend:?} {name}: fre {got} local {want} every step {unsampled}");
        assert!(
            rel_diff(got, want) <= tol,
            "{backend:?} {name}: fre {got}, the contract's step {want}"
        );
        assert!(
            rel_diff(unsampled, want) > 10.0 * tol,
            "{name}: sampling every 4 steps must matter here ({unsampled} vs {want})"
        );
    }
    let n_steps = p.n_steps() as f64;
    let samples = n_steps / 4.0;
    let final_quarter = n_steps / 4.0;
    for (name, got, want, per) in [
        (
            "integrator_held_fraction",
            fre.integrator_held_fraction,
            local.integrator_held_fraction,
            samples,
        ),
        (
            "em_saturated_fraction",
            fre.em_saturated_fraction,
            local.em_saturated_fraction,
            final_quarter,
        ),
    ] {
        println!("{backend:?} {name}: fre {got} local {want}");
        assert!(
            ((got - want) * per).abs() <= count_tol + 1e-9,
            "{backend:?} {name}: fre {got}, the contract's step {want} (of {per} steps)"
        );
    }
    assert!(
        local.integrator_held_fraction > 0.05,
        "the hold acts: {}",
        local.integrator_held_fraction
    );
}
for_each_backend!(
    sampled_every_four_steps,
    sampled_every_four_steps_is_the_contract_s_step
);

/// In the dense trace of a governor sampled every 4 steps, the command changes only at sample
/// steps, the integral only after them, and the hold is flagged only on them; the trace's
/// command and integral are the test's own step's, row by row.
#[test]
fn the_trace_holds_the_command_between_samples_and_integrates_only_at_them() {
    let p = sampled(Some(0.004), 2.0);
    let local = local_run(&p, true);
    for precision in [Precision::F64, Precision::F32] {
        let trace = simulate_traced(&p, precision, 1);
        let rows = &trace.samples[..trace.samples.len() - 1];
        assert_eq!(rows.len(), local.commands.len());
        let mut held_samples = 0;
        for (k, row) in rows.iter().enumerate() {
            // Row k holds the start of step k: the command of the last sample step, and the
            // integral after step k − 1, which moves it only if k − 1 was a sample step.
            if k % 4 != 0 {
                assert_eq!(row.command, rows[k - 1].command, "{precision:?} step {k}");
                assert!(!row.integrator_held, "{precision:?} step {k}");
            }
            if k > 0 && (k - 1) % 4 != 0 {
                assert_eq!(row.integral, rows[k - 1].integral, "{precision:?} step {k}");
            }
            held_samples += row.integrator_held as usize;
            if precision == Precision::F64 {
                let (c, i) = (local.commands[k], local.integrals[k]);
                assert!(
                    (row.command - c).abs() <= 1e-9 * c.abs().max(1.0),
                    "step {k}: command {} vs {c}",
                    row.command
                );
                assert!(
                    (row.integral - i).abs() <= 1e-9 * i.abs().max(1.0),
                    "step {k}: integral {} vs {i}",
                    row.integral
                );
            }
        }
        let fraction = held_samples as f64 / (rows.len() / 4) as f64;
        assert_eq!(trace.record.integrator_held_fraction, fraction);
    }
}

/// t_s must be a whole multiple n_s ≥ 1 of dt within 1e-9·t_s, and no longer than the run:
/// anything else is refused naming `t_s`.
#[test]
fn a_sample_period_that_is_not_a_whole_multiple_of_dt_is_refused_naming_t_s() {
    let at = |t_s: f64, dt: f64| {
        validate(&Params {
            t_s: Some(t_s),
            dt,
            ..sampled(None, 2.0)
        })
    };
    for (t_s, dt, why) in [
        (0.0015, 1e-3, "whole multiple"),
        (0.0025, 1e-3, "whole multiple"),
        (0.001 * (1.0 + 1e-8), 1e-3, "whole multiple"),
        (0.0004, 1e-3, "at least dt"),
        (3.0, 1e-3, "must not exceed t_end"),
    ] {
        let e = at(t_s, dt).expect_err(&format!("t_s {t_s}, dt {dt}"));
        assert_eq!(e.field, "t_s", "{e}");
        assert!(e.to_string().contains(why), "{e}");
    }
    for (t_s, dt) in [
        (0.001, 1e-3),
        (0.004, 1e-3),
        (0.001, 2.5e-4),
        (0.001, 1e-3 / 3.0),
    ] {
        assert!(at(t_s, dt).is_ok(), "t_s {t_s}, dt {dt}");
    }
    for bad in [0.0, -0.001, f64::NAN, f64::INFINITY] {
        assert_eq!(at(bad, 1e-3).unwrap_err().field, "t_s", "t_s {bad}");
    }
}

/// With the governor held at 1 kHz, refining only the plant's step converges: on a grid of
/// 27 P-D designs and loads, 80 s each (settled or nearly), the median change of E_EM and ε_ω
/// between dt = 0.5 and 0.25 ms is within the 5e-4 relative and 2e-3 rad/s, and the
/// largest within [`E_EM_CONVERGED_MAX`] and [`EPS_OMEGA_CONVERGED_MAX`] (measured, AMD EPYC,
/// f64: medians 1.1e-4 and 2.9e-4 rad/s, largest 1.0e-3 and 9.6e-3 rad/s, a few cells near a
/// regime's edge; the bounds are about twice the largest; the median of E_EM does not shrink
/// from the 1 → 0.5 ms step to this one: a floor near 1e-4 whose source this test does not
/// separate). With dt also the governor's period
/// (no `t_s`), halving dt moves the median record tens of times more: the controller's rate,
/// not the integration, is what that "dt/2" changed.
#[test]
fn with_the_governor_s_rate_held_the_records_converge_as_the_plant_s_step_is_refined() {
    let designs: Vec<Params> = [0.6, 0.9, 1.2]
        .iter()
        .flat_map(|&kp| [0.0, 0.2, 0.35].map(move |kd| (kp, kd)))
        .flat_map(|(kp, kd)| [1.0, 2.5, 4.0].map(move |tau0| (kp, kd, tau0)))
        .map(|(kp, kd, tau0)| Params {
            kp,
            kd,
            tau0,
            t_source: 500.0,
            t_core0: None,
            t_end: 80.0,
            ..baseline()
        })
        .collect();
    let at = |dt: f64, t_s: Option<f64>| {
        let ps: Vec<Params> = designs
            .iter()
            .map(|p| Params {
                dt,
                t_s,
                ..p.clone()
            })
            .collect();
        fre::cpu::run_ensemble(&ps, Precision::F64)
    };
    // (median, largest) change of E_EM (relative) and of ε_ω (rad/s) between two runs.
    let change = |a: &[fre::model::SummaryRecord], b: &[fre::model::SummaryRecord]| {
        let stats = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[v.len() - 1])
        };
        let e = stats(
            a.iter()
                .zip(b)
                .map(|(x, y)| rel_diff(x.e_em, y.e_em))
                .collect(),
        );
        let w = stats(
            a.iter()
                .zip(b)
                .map(|(x, y)| (x.eps_omega - y.eps_omega).abs())
                .collect(),
        );
        (e, w)
    };
    let held = [1e-3, 5e-4, 2.5e-4].map(|dt| at(dt, Some(1e-3)));
    let coarse = change(&held[0], &held[1]);
    let fine = change(&held[1], &held[2]);
    let unheld = change(&at(1e-3, None), &at(5e-4, None));
    for (what, ((em, ex), (wm, wx))) in [
        ("t_s held, dt 1 → 0.5 ms", coarse),
        ("t_s held, dt 0.5 → 0.25 ms", fine),
        ("t_s = dt, dt 1 → 0.5 ms", unheld),
    ] {
        println!(
            "{what}: E_EM median {em:.2e} largest {ex:.2e} (relative); ε_ω median {wm:.2e} largest {wx:.2e} rad/s"
        );
    }
    let ((em, ex), (wm, wx)) = fine;
    assert!(em <= 5e-4 && wm <= 2e-3, "medians {em:.2e}, {wm:.2e}");
    assert!(
        ex <= E_EM_CONVERGED_MAX && wx <= EPS_OMEGA_CONVERGED_MAX,
        "largest {ex:.2e}, {wx:.2e}"
    );
    assert!(
        unheld.0 .0 > 10.0 * coarse.0 .0 && unheld.1 .0 > 10.0 * coarse.1 .0,
        "{unheld:?} vs {coarse:?}"
    );
}

/// The largest changes the convergence test allows between dt = 0.5 and 0.25 ms (relative in
/// E_EM, rad/s in ε_ω): about twice the largest it measures.
const E_EM_CONVERGED_MAX: f64 = 2e-3;
const EPS_OMEGA_CONVERGED_MAX: f64 = 2e-2;
