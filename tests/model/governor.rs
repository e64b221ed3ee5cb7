//! The integral option of the governor (MODEL.md step 12, `ki`): the integral recomputed from
//! the dense trace row by row, the droop it removes, the windup its hold prevents (against a
//! step written again here without the hold), and every backend agreeing with ki > 0.

use crate::common;
use crate::reference_step::local_run;

use common::{baseline, scenario};
use fre::cpu::simulate_traced;
use fre::model::{classify, Params, Precision};

/// The baseline at 500 °C, the core starting with the walls, for `t_end` s.
fn at_500(t_end: f64) -> Params {
    Params {
        t_source: 500.0,
        t_core0: None,
        t_end,
        ..baseline()
    }
}

/// I after the run is the sum of dt·e_ω over the steps the integrator was not held, and the
/// held steps are exactly those where the command is saturated and the error drives it further
/// out: every row of the dense trace, in both precisions, summed here in the step's own order.
#[test]
fn the_integral_is_the_sum_of_the_unheld_steps_errors_and_the_holds_are_exactly_the_saturated_ones()
{
    // A heavy load and a strong integral: the command saturates at the cap while the rotor
    // spins up; a light load at a hot source: the thermal torque alone overspeeds the rotor
    // and the command sits below zero.
    let upper = Params {
        ki: 1.0,
        kd: 0.0,
        tau0: 4.0,
        ..at_500(8.0)
    };
    let lower = Params {
        t_source: 700.0,
        tau0: 0.3,
        ..upper.clone()
    };
    for (p, precision) in [
        (&upper, Precision::F64),
        (&upper, Precision::F32),
        (&lower, Precision::F64),
        (&lower, Precision::F32),
    ] {
        let trace = simulate_traced(p, precision, 1);
        let rows = &trace.samples[..trace.samples.len() - 1]; // the last row is the end state
        assert_eq!(rows.len() as u32, p.n_steps());
        let round = |x: f64| match precision {
            Precision::F32 => x as f32 as f64,
            Precision::F64 => x,
        };
        let (dt, target, cap) = (round(p.dt), round(p.omega_target), round(p.tau_em_max));
        let mut integral = 0.0f64;
        let (mut held_upper, mut held_lower) = (0, 0);
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(
                row.integral, integral,
                "{precision:?}: step {k}'s starting I"
            );
            let e = round(target - row.omega);
            let upper = row.command > cap && e > 0.0;
            let lower = row.command < 0.0 && e < 0.0;
            assert_eq!(
                row.integrator_held,
                upper || lower,
                "{precision:?}: step {k}"
            );
            held_upper += upper as usize;
            held_lower += lower as usize;
            if !row.integrator_held {
                integral = round(integral + round(dt * e));
            }
        }
        assert_eq!(trace.record.i_final, integral, "{precision:?}");
        assert_eq!(trace.samples.last().unwrap().integral, integral);
        let held = (held_upper + held_lower) as f64 / rows.len() as f64;
        assert_eq!(trace.record.integrator_held_fraction, held);
        let (at_cap, at_zero) = if p.tau0 > 1.0 {
            (held_upper, 0)
        } else {
            (0, held_lower)
        };
        assert!(
            at_cap > 100 || at_zero > 100,
            "{precision:?}: held at the cap {held_upper} and at zero {held_lower} times"
        );
    }
}

#[test]
fn integral_action_removes_the_droop_where_the_p_governor_settles_out_of_the_band() {
    let sc = scenario("scenarios/baseline.json");
    let p = Params {
        kd: 0.0,
        tau0: 4.0,
        ..at_500(20.0)
    };
    let pi = Params {
        ki: 1.0,
        ..p.clone()
    };
    let r = fre::cpu::run_ensemble(&[p.clone(), pi.clone()], Precision::F64);
    let band = sc.regimes.speed_band;
    assert!(
        r[0].omega_mean < p.omega_target - band,
        "the P governor droops below the band: {}",
        r[0].omega_mean
    );
    assert_eq!(classify(&r[0], &p, &sc.regimes).name(), "underspeed");
    assert!(
        (r[1].omega_mean - pi.omega_target).abs() < band,
        "integral action settles within the band: {}",
        r[1].omega_mean
    );
    assert_eq!(classify(&r[1], &pi, &sc.regimes).name(), "steady");
    assert!(r[1].integrator_held_fraction > 0.0 && r[1].integrator_held_fraction < 1.0);
    // Without integral action nothing integrates or holds.
    assert_eq!((r[0].i_final, r[0].integrator_held_fraction), (0.0, 0.0));
}

/// A heavy rotor spinning up against its load holds the command at the cap for seconds. An
/// unheld integrator winds up meanwhile and overshoots past the speed band once the rotor
/// arrives; the contract's conditional integration stays within it.
#[test]
fn the_hold_prevents_the_windup_an_unheld_integrator_gives() {
    let p = Params {
        ki: 0.3,
        kd: 0.0,
        tau0: 4.0,
        inertia: 1.6,
        ..at_500(20.0)
    };
    let held = simulate_traced(&p, Precision::F64, 1);
    let fre_speeds: Vec<f64> = held.samples.iter().map(|s| s.omega).collect();
    // The test's own step with the hold is fre's, to the rounding of its reciprocals, through
    // the spin-up: once the loop has settled, its rounding differences grow about tenfold a
    // second (a closed loop on a pulse train), so the comparison stops at 5 s.
    let local_held = local_run(&p, true).speeds;
    let spin_up = (5.0 / p.dt) as usize;
    for (k, (a, b)) in local_held.iter().zip(&fre_speeds).take(spin_up).enumerate() {
        assert!(
            (a - b).abs() <= 1e-8 * b.abs().max(1.0),
            "step {k}: {a} vs fre's {b}"
        );
    }
    let saturated_steps = held
        .samples
        .iter()
        .filter(|s| s.command > p.tau_em_max)
        .count();
    assert!(
        saturated_steps as f64 * p.dt > 1.0,
        "held at the cap for {} s",
        saturated_steps as f64 * p.dt
    );
    let overshoot =
        |speeds: &[f64]| speeds.iter().copied().fold(f64::MIN, f64::max) - p.omega_target;
    let unheld = local_run(&p, false).speeds;
    let (with_hold, without) = (overshoot(&fre_speeds), overshoot(&unheld));
    println!("overshoot above ω_target: {with_hold:.3} rad/s held, {without:.3} rad/s unheld");
    let band = scenario("scenarios/baseline.json").regimes.speed_band;
    assert!(
        with_hold < band && without > band && without > with_hold + 1.0,
        "held {with_hold:.3} rad/s, unheld {without:.3} rad/s (band {band})"
    );
}

/// ki > 0 on every CPU path and precision against the ensemble in one batch and alone: a
/// record does not depend on the lanes it ran beside (a lane with ki = 0 beside ones with
/// ki > 0 is bit for bit the paper governor's).
#[test]
fn a_record_with_or_without_integral_action_does_not_depend_on_its_batch() {
    let base = at_500(4.0);
    let designs: Vec<Params> = (0..24)
        .map(|i| Params {
            ki: [0.0, 0.5, 2.0][i % 3],
            tau0: [0.3, 4.0, 7.0][(i / 3) % 3],
            kp: 0.4 + 0.1 * i as f64,
            ..base.clone()
        })
        .collect();
    for precision in [Precision::F64, Precision::F32] {
        let together = fre::cpu::run_ensemble(&designs, precision);
        for (p, r) in designs.iter().zip(&together) {
            let alone = fre::cpu::run_ensemble(std::slice::from_ref(p), precision).remove(0);
            assert_eq!(&alone, r, "{precision:?}: ki {} tau0 {}", p.ki, p.tau0);
        }
    }
}
