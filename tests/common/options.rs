//! Every option of the step, once: the configurations the suites that cover "every option of
//! the kernel" share (`simd_paths.rs`, `gpu/gpu_backend.rs`, `model/record_from_trace.rs`), each
//! adding the shapes its own question needs. A new option of the model is a row here, and so
//! reaches all three.

use fre::model::{Distribution, Injection, Params};

/// Each option as the change it makes to design `b`, named: both injection readings, both
/// distributions, the per-coil cap, the derivative's filter, integral action held at the cap
/// and at zero and with the filter, and the governor sampled every 4 steps (MODEL.md, `t_s`).
/// The values keep each run away from a regime boundary, where the f32 and f64 runs could
/// land apart: per-event injection with 1/20 of the water in 1/20 of the volume (the same
/// flash pressure, about the paper reading's heat draw at 25 rad/s, walls away from t_min);
/// integral action at 4 N m (at 5 N m its holds flip with the rounding).
pub fn options(b: &Params) -> Vec<(&'static str, Params)> {
    vec![
        (
            "per-event injection",
            Params {
                injection: Injection::PerEvent,
                m_inj: b.m_inj / 20.0,
                v_ch: b.v_ch / 20.0,
                ..b.clone()
            },
        ),
        (
            "proportional distribution",
            Params {
                distribution: Distribution::Proportional,
                ..b.clone()
            },
        ),
        (
            "per-coil cap",
            Params {
                tau_coil_max: Some(2.0),
                ..b.clone()
            },
        ),
        (
            "per-coil cap, proportional",
            Params {
                tau_coil_max: Some(2.0),
                distribution: Distribution::Proportional,
                ..b.clone()
            },
        ),
        (
            "kd filter",
            Params {
                kd_filter_tau: 0.02,
                ..b.clone()
            },
        ),
        (
            "integral at the cap",
            Params {
                ki: 0.5,
                tau0: 4.0,
                ..b.clone()
            },
        ),
        (
            "integral at zero",
            Params {
                ki: 2.0,
                t_source: 700.0,
                tau0: 0.3,
                ..b.clone()
            },
        ),
        (
            "integral, filtered",
            Params {
                ki: 1.0,
                kd_filter_tau: 0.2,
                ..b.clone()
            },
        ),
        (
            "sampled governor",
            Params {
                t_s: Some(0.004),
                ki: 0.5,
                tau0: 4.0,
                kd_filter_tau: 0.02,
                ..b.clone()
            },
        ),
    ]
}
