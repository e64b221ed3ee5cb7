//! The model against what it must satisfy whatever the backend: the work–energy and heat
//! balances, the pulse shape, the frozen-temperature closed forms (Proposition 4.1, stall
//! condition 40), precision agreement and dt convergence.

use crate::common;

use common::{
    assert_columns_agree, baseline, frozen, nudged, rel_diff, scenario, spread_of, Backend,
};
use fre::cpu::simulate_traced;
use fre::model::analytic::{mean_thermal_torque, peak_pressure, thermal_equilibrium_speed};
use fre::model::lanes::Lanes;
use fre::model::pulse::{pulse, pulse_arc_mean, PULSE_PEAK_PHI};
use fre::model::{classify, Params, Precision, Regime, RegimeThresholds, SummaryRecord};

for_each_backend!(
    energy_and_heat_balance_close_on_the_baseline,
    |b: Backend| {
        let r = b.run_one(&baseline());
        assert_eq!(r.omega_clamp_steps, 0, "the baseline never clamps ω at 0");
        println!(
            "{b:?}: energy residual {:.2e}, heat residual {:.2e}",
            r.energy_residual(),
            r.heat_residual()
        );
        assert!(
            r.energy_residual().abs() <= b.balance_tol(),
            "energy residual {:.3e}",
            r.energy_residual()
        );
        assert!(
            r.heat_residual().abs() <= b.balance_tol(),
            "heat residual {:.3e}",
            r.heat_residual()
        );
        // The ledger is not trivially balanced: every term is large.
        assert!(
            r.heat_input > 1e4 && r.heat_inj > 1e4 && r.heat_cool > 1e2,
            "{r:?}"
        );
        assert!(r.e_th > 100.0 && r.e_em > 100.0 && r.e_load > 100.0);
    }
);

/// The kernel's pulse function, evaluated in the lane type the f64 backend uses.
fn kernel_pulse(phi: f64) -> f64 {
    pulse(wide::f64x4::splat(phi)).lane(0)
}

#[test]
fn pulse_peaks_at_one_minus_inverse_sqrt2_with_arc_mean_0_2707() {
    let n = 1_000_000;
    let (mut best_phi, mut best) = (0.0, f64::NEG_INFINITY);
    let mut sum = 0.0;
    for i in 0..n {
        let phi = (i as f64 + 0.5) / n as f64;
        let f = kernel_pulse(phi);
        sum += f;
        if f > best {
            best = f;
            best_phi = phi;
        }
    }
    let mean = sum / n as f64;
    assert!(
        (best_phi - 0.2929).abs() < 1e-4,
        "numerical maximum at φ = {best_phi}"
    );
    assert!((best_phi - PULSE_PEAK_PHI).abs() < 1e-5);
    assert!((mean - 0.2707).abs() < 1e-4, "arc mean {mean}");
    assert!((mean - pulse_arc_mean()).abs() < 1e-9);
}

/// Frozen, uniform temperatures and no EM torque: the rotor coasts on thermal torque alone.
fn thermal_only(mut p: Params) -> Params {
    p = frozen(p);
    p.kp = 0.0;
    p.kd = 0.0;
    p.kw = 0.0;
    p
}

#[test]
fn frozen_thermal_torque_is_periodic_in_theta_and_averages_to_the_closed_form() {
    for precision in [Precision::F64, Precision::F32] {
        let mut p = thermal_only(baseline());
        p.omega0 = 15.0;
        // A fine step, so that the angular quadrature of the pulse (left Riemann sum, error
        // O(Δθ²) because f vanishes at both ends of the arc) is far below the tolerance.
        p.dt = 2e-4;
        p.t_end = 4.0;
        let trace = simulate_traced(&p, precision, 1);
        let t_wall = p.t_wall_initial();
        let scale = peak_pressure(&p, t_wall) * p.a_vane * p.r_rotor;
        let period = std::f64::consts::TAU / p.n_chambers as f64;
        let tol = match precision {
            Precision::F64 => 1e-9,
            Precision::F32 => 2e-5,
        };
        // Periodic with period 2π/N: τ_th is the same function of θ mod 2π/N everywhere.
        let mut worst = 0.0f64;
        for s in &trace.samples {
            let delta = s.theta.rem_euclid(period);
            let phi = delta / p.theta_pw();
            let expected = if phi < 1.0 {
                scale * fre::model::pulse::pulse_f64(phi)
            } else {
                0.0
            };
            worst = worst.max((s.tau_th - expected).abs() / scale);
        }
        assert!(
            worst < tol,
            "{precision:?}: τ_th deviates from the periodic closed form by {worst:.2e}·P·a·r"
        );

        // Cycle average over whole periods: ∫τ dθ / Δθ.
        let start = trace
            .samples
            .iter()
            .position(|s| s.theta >= period)
            .unwrap();
        let periods =
            ((trace.samples.last().unwrap().theta - trace.samples[start].theta) / period).floor();
        let end_theta = trace.samples[start].theta + periods * period;
        let mut integral = 0.0;
        let mut theta_span = 0.0;
        for w in trace.samples[start..].windows(2) {
            if w[1].theta > end_theta {
                break;
            }
            let dtheta = w[1].theta - w[0].theta;
            integral += w[0].tau_th * dtheta;
            theta_span += dtheta;
        }
        let simulated = integral / theta_span;
        let analytic = scale * pulse_arc_mean() * (p.theta_pw() / period);
        assert!((analytic - mean_thermal_torque(&p, t_wall)).abs() < 1e-12 * analytic);
        let err = rel_diff(simulated, analytic);
        println!("{precision:?}: cycle mean {simulated:.6} N m vs analytic {analytic:.6} N m ({err:.1e}), {periods} periods");
        assert!(err < 2e-4, "cycle mean {simulated} vs {analytic}");
    }
}

for_each_backend!(
    proposition_4_1_equilibrium_speed_of_a_thermal_drive,
    |b: Backend| {
        let mut p = thermal_only(baseline());
        p.t_end = 40.0;
        p.omega0 = 10.0;
        let tau_mean = mean_thermal_torque(&p, p.t_wall_initial());
        let omega_star = thermal_equilibrium_speed(&p, tau_mean)
            .expect("the baseline's thermal torque exceeds tau0");
        let r = b.run_one(&p);
        let err = rel_diff(r.omega_mean, omega_star);
        println!(
            "{b:?}: mean speed {:.4} rad/s, Proposition 4.1 root {omega_star:.4} rad/s ({:.2} %)",
            r.omega_mean,
            100.0 * err
        );
        assert_eq!(r.e_em, 0.0, "no EM torque with kp = kd = kw = 0");
        assert!(
            err < 0.01,
            "mean speed {} vs root {omega_star}",
            r.omega_mean
        );
        assert!(
            r.omega_slope.abs() < 0.01,
            "settled: slope {}",
            r.omega_slope
        );
    }
);

for_each_backend!(stall_condition_40_with_frozen_temperatures, |b: Backend| {
    let base = frozen(baseline());
    let tau_mean = mean_thermal_torque(&base, base.t_wall_initial());
    let capacity = tau_mean + base.tau_em_max;
    let thresholds = RegimeThresholds::default();

    // 5 % above the capacity of condition (40): a stall from any start.
    let starts = [0.0, 5.0, 25.0, 50.0];
    let above: Vec<Params> = starts
        .iter()
        .map(|&omega0| Params {
            tau0: 1.05 * capacity,
            omega0,
            t_end: 30.0,
            ..base.clone()
        })
        .collect();
    for (p, r) in above.iter().zip(b.run(&above)) {
        assert!(fre::model::analytic::stalls(p, tau_mean));
        assert_eq!(
            classify(&r, p, &thresholds),
            Regime::Stall,
            "tau0 {} from ω0 = {}: {r:?}",
            p.tau0,
            p.omega0
        );
        assert_eq!(r.omega_final, 0.0);
    }

    // 20 % below, started at ω_target: it keeps turning.
    let below = Params {
        tau0: 0.8 * capacity,
        omega0: base.omega_target,
        t_end: 30.0,
        ..base.clone()
    };
    assert!(!fre::model::analytic::stalls(&below, tau_mean));
    let r = b.run_one(&below);
    let regime = classify(&r, &below, &thresholds);
    println!(
        "{b:?}: 20 % below the stall load: {regime}, mean ω {:.2} rad/s",
        r.omega_mean
    );
    assert_ne!(regime, Regime::Stall);
    assert!(r.omega_min > 0.2 * below.omega_target, "{r:?}");
});

/// Every column of the record, f32 against f64 by the column's sensitivity: means and
/// integrals of the thermal side to a fixed 1e-3; the EM side, which the discrete control loop
/// makes sensitive to rounding, and the point samples and extremes of rippling signals (the
/// final ω, the coldest wall) to the model's own rounding spread, not to a fixed bound that one
/// sample meets by luck.
#[test]
fn f32_agrees_with_f64_on_the_baseline() {
    let p = baseline();
    let r64 = Backend::CpuF64.run_one(&p);
    let r32 = Backend::CpuF32.run_one(&p);
    let spread_runs = Backend::CpuF32.run(&nudged(&p));
    assert_columns_agree(
        "baseline, f32 vs f64",
        &r32,
        &r64,
        |c| spread_of(c, &r32, &spread_runs),
        1e-3,
        |name, d| println!("{name:>22}: rel diff {d:.2e}"),
    );
}

/// A named metric of a record.
type Metric = (&'static str, fn(&SummaryRecord) -> f64);

#[test]
fn headline_metrics_converge_as_dt_halves() {
    // Observed on the calibrated baseline (f64, dt = 1 → 0.5 → 0.25 ms): the energy metrics
    // converge at order ≈ 1.4–1.6 (E_EM differences 2.86 then 0.94 J, E_load 1.40 then 0.53 J,
    // E_th 1.02 then 0.07 J, mean ω 0.081 then 0.029 rad/s). Forward Euler
    // is first order, but the arc gates and the EM clamp switch on the step grid, so each
    // switching time carries an O(dt) error of pseudo-random phase: the temperatures and the
    // final speed need not shrink monotonically but stay within a floor (walls 0.055 then
    // −0.030 °C with the calibrated 18.5 J/K walls; final ω 0.081 then 0.009 rad/s). The test
    // asserts the shrinkage where it holds and the floor elsewhere.
    let p = baseline();
    let runs: Vec<Params> = [1e-3, 5e-4, 2.5e-4]
        .iter()
        .map(|&dt| Params { dt, ..p.clone() })
        .collect();
    let r = Backend::CpuF64.run(&runs);
    let converging: [Metric; 5] = [
        ("omega_mean", |r| r.omega_mean),
        ("e_em", |r| r.e_em),
        ("e_load", |r| r.e_load),
        ("e_th", |r| r.e_th),
        ("f_em", |r| r.f_em()),
    ];
    for (name, f) in converging {
        let (d1, d2) = (f(&r[0]) - f(&r[1]), f(&r[1]) - f(&r[2]));
        println!(
            "{name:>12}: differences {d1:.3e}, {d2:.3e}, observed order {:.2}",
            (d1 / d2).abs().log2()
        );
        assert!(d2.abs() < d1.abs(), "{name}: {d1} then {d2}");
    }
    let floors: [(Metric, f64); 4] = [
        (("t_wall_mean", |r| r.t_wall_mean), 0.1),
        (("t_core_final", |r| r.t_core_final), 0.1),
        (("omega_final", |r| r.omega_final), 0.05),
        (("eps_omega", |r| r.eps_omega), 0.01),
    ];
    for ((name, f), floor) in floors {
        let (d1, d2) = (f(&r[0]) - f(&r[1]), f(&r[1]) - f(&r[2]));
        println!("{name:>12}: differences {d1:.3e}, {d2:.3e} (floor {floor})");
        // The finer difference is within the floor, and the coarser one either is too or shrinks.
        assert!(
            d2.abs() < floor && (d1.abs() < floor || d2.abs() < d1.abs()),
            "{name}: {d1}, {d2}"
        );
    }
}

for_each_backend!(
    a_non_finite_instance_is_flagged_and_leaves_its_neighbours_alone,
    |b: Backend| {
        let p = baseline();
        let blow_up = Params {
            t_source: 1e306,
            ..p.clone()
        };
        // Eight instances: with f32x8 and f64x4 packing the bad one shares a vector with healthy
        // ones; on the GPU, a workgroup.
        let mut batch = vec![p.clone(); 8];
        batch[2] = blow_up.clone();
        let records = b.run(&batch);
        let alone = b.run(std::slice::from_ref(&p)).remove(0);
        for (i, r) in records.iter().enumerate() {
            if i == 2 {
                assert_eq!(
                    r.status,
                    fre::model::RunStatus::NonFinite { step: 0 },
                    "{b:?}: {r:?}"
                );
                // The sums hold the steps up to and including the failing one.
                assert_eq!(r.steps_run, 1, "{b:?}: {r:?}");
                assert_eq!(
                    classify(r, &blow_up, &RegimeThresholds::default()),
                    Regime::Invalid
                );
            } else {
                assert_eq!(
                    r, &alone,
                    "{b:?}: instance {i} was disturbed by its neighbour"
                );
            }
        }
    }
);

#[test]
fn a_traced_run_gives_the_ensembles_record() {
    let p = baseline();
    for precision in [Precision::F32, Precision::F64] {
        let traced = simulate_traced(&p, precision, 7).record;
        let mut batch = vec![p.clone(); 5];
        batch[1].kp = 1.1;
        let in_batch = fre::cpu::run_ensemble(&batch, precision).remove(0);
        assert_eq!(traced, in_batch, "{precision:?}");
    }
}

for_each_backend!(balances_hold_over_80_000_steps, |b: Backend| {
    // Ten times the paper's horizon. Measured with plain f32 sums instead of the compensated
    // ones: energy residual 1.3e-4 and heat residual 3.8e-4 here (4.7e-4 and 4.9e-3 at 800 s),
    // past the 1e-4 bound; with them 1.7e-6 and 4.8e-6 (3.0e-6 and 8.6e-6 at 800 s). On a
    // frozen parameter set (tests/scenarios/balance_80s.json says why not the baseline's).
    let p = Params {
        t_end: 80.0,
        ..scenario("tests/scenarios/balance_80s.json").params
    };
    let r = b.run_one(&p);
    println!(
        "{b:?}: 80 s: energy residual {:.2e}, heat residual {:.2e}",
        r.energy_residual(),
        r.heat_residual()
    );
    assert!(r.energy_residual().abs() <= b.balance_tol());
    assert!(r.heat_residual().abs() <= b.balance_tol());
});

/// The settled walls gain at most 1 °C per °C of source (`wall_source_slope`, the reason the
/// paper's collapse near 350 °C and walls near 420 °C at 500 °C exclude each other): the
/// closed form matches the heat balance's finite difference and stays ≤ 1 over three decades
/// of every conductance, and the simulated walls follow it.
#[test]
fn settled_walls_gain_at_most_one_degree_per_degree_of_source() {
    use fre::model::analytic::{equilibrium_temperatures, wall_source_slope};
    use fre::model::Injection;
    let base = baseline();
    for injection in [Injection::Paper, Injection::PerEvent] {
        for k_cw in [0.3, 3.0, 30.0, 300.0] {
            for k_cool in [0.0, 0.1, 1.0, 10.0] {
                for k_input in [10.0, 100.0, 1000.0, 10000.0] {
                    let p = Params {
                        injection,
                        k_cw,
                        k_cool,
                        k_input,
                        ..base.clone()
                    };
                    let slope = wall_source_slope(&p);
                    let hot = equilibrium_temperatures(&Params {
                        t_source: p.t_source + 1.0,
                        ..p.clone()
                    })
                    .0;
                    let cold = equilibrium_temperatures(&Params {
                        t_source: p.t_source - 1.0,
                        ..p.clone()
                    })
                    .0;
                    assert!(
                        rel_diff(slope, (hot - cold) / 2.0) < 1e-9,
                        "{slope} vs {}",
                        (hot - cold) / 2.0
                    );
                    assert!(
                        slope > 0.0 && slope <= 1.0,
                        "k_cw {k_cw}, k_cool {k_cool}, k_input {k_input}: {slope}"
                    );
                }
            }
        }
    }
    // The simulated final-quarter walls of the shipped baseline at 500 and 400 °C differ by the
    // closed form's slope times 100 °C, within 5 %, once settled: the closed form is the settled
    // heat balance, and at 400 °C this baseline's walls take longer than 8 s to get there.
    let run = |t_source: f64| {
        Backend::CpuF64.run_one(&Params {
            t_source,
            t_core0: None,
            t_end: 30.0,
            ..base.clone()
        })
    };
    let dw = run(500.0).t_wall_mean - run(400.0).t_wall_mean;
    let expected = 100.0 * wall_source_slope(&base);
    assert!(
        dw <= 100.0 && rel_diff(dw, expected) < 0.05,
        "walls moved {dw} °C, closed form {expected}"
    );
}
