//! Continued runs on the GPU (`fre_gpu::continued`, what `until: settled` runs there): each
//! record bit for bit the kernel's direct run to the horizon it stopped at, whatever the
//! batching, the dispatch boundaries or which instances go on; and the horizon runner's cost
//! exactly the steps its records ran.

use crate::common;

use common::{baseline, gpu};
use fre::explore::backend::{Backend, BackendChoice};
use fre::explore::horizon::{run_until_settled, StopReason};
use fre::gpu::{Batching, GpuOptions};
use fre::model::{Params, RegimeThresholds, SummaryRecord};

/// Designs that take every branch a continued run carries across a horizon: integral action
/// (its integral and held count), the governor sampled every 4 steps (the held command), the
/// filtered derivative, per-event injection, and two chamber counts (two kernels, two groups).
fn designs() -> Vec<Params> {
    let b = baseline();
    let mut out = Vec::new();
    for (i, kp) in [0.2, 0.5, 0.9, 1.4].into_iter().enumerate() {
        out.push(Params { kp, ..b.clone() });
        out.push(Params {
            kp,
            ki: 0.5 + 0.5 * i as f64,
            tau0: 4.0,
            ..b.clone()
        });
        out.push(Params {
            kp,
            ki: 0.25,
            t_s: Some(0.004),
            kd_filter_tau: 0.02,
            ..b.clone()
        });
        out.push(Params {
            kp,
            injection: fre::model::Injection::PerEvent,
            m_inj: b.m_inj / 20.0,
            v_ch: b.v_ch / 20.0,
            t_wall0: Some(300.0),
            ..b.clone()
        });
        out.push(Params {
            kp,
            n_chambers: 5,
            ..b.clone()
        });
    }
    out
}

fn text(r: &SummaryRecord) -> String {
    format!("{r:?}")
}

#[test]
fn a_continued_run_gives_each_record_bit_for_bit_the_direct_run_at_its_horizon() {
    let Some(gpu) = gpu() else { return };
    let designs = designs();
    // Doublings, and a last step of 1.6× (the least a continued window allows); tiny batches
    // and a dispatch length that is no divisor of any horizon, so that compaction moves
    // instances between batches and every horizon ends inside a dispatch.
    let horizons = [0.125, 0.25, 0.5, 0.8];
    let stops = |i: usize, h: usize| (i + h).is_multiple_of(4);
    let direct = common::continued::direct_runs(&designs, &horizons, |at| gpu.run(at).unwrap());
    for batching in [
        Batching::default(),
        Batching {
            instances: Some(3),
            steps: Some(37),
        },
    ] {
        let stop = |i: usize, h: usize, _: &SummaryRecord| stops(i, h);
        let got = gpu
            .run_continued(&designs, &horizons, &stop, batching)
            .unwrap();
        common::continued::assert_continued_as_direct(
            &got,
            &direct,
            &horizons,
            stops,
            &format!("{batching:?}"),
        );
        // Every horizon is someone's stop, so each restart and each slot shift was compared.
        for h in 0..horizons.len() {
            assert!(got.iter().any(|(_, k)| *k == h), "horizon {h}");
        }
    }
}

#[test]
fn until_settled_on_the_gpu_continues_and_costs_exactly_its_records_steps() {
    if gpu().is_none() {
        return;
    }
    let backend = Backend::select(BackendChoice::Gpu, None, &GpuOptions::default()).unwrap();
    let th = RegimeThresholds::default();
    // The regime map's cells at a few source temperatures and loads (its stalls among them),
    // from 20 s up to 80 s as its `until: settled` runs, the governor also with integral
    // action and sampled every 4 steps.
    let cell = |t_source: f64, tau0: f64| {
        fre::model::Scenario::builtin_baseline(&[
            "t_core0=null".into(),
            format!("t_source={t_source}"),
            format!("tau0={tau0}"),
            "t_end=20".into(),
        ])
        .unwrap()
        .params
    };
    let mut params = Vec::new();
    for t_source in [300.0, 500.0, 700.0] {
        for tau0 in [2.0, 8.0, 20.0] {
            params.push(cell(t_source, tau0));
        }
        params.push(Params {
            ki: 0.25,
            t_s: Some(0.004),
            ..cell(t_source, 2.0)
        });
    }
    let (ext, cost) = run_until_settled(&params, 80.0, &th, &backend).unwrap();
    let steps: u64 = ext.iter().map(|e| e.record.steps_run as u64).sum();
    assert_eq!(cost.instance_steps, steps, "continued, never rerun");
    assert_eq!(cost.runs, params.len());
    let mut horizons = std::collections::BTreeSet::new();
    for (p, e) in params.iter().zip(&ext) {
        let direct = backend
            .run(&[Params {
                t_end: e.t_end_s,
                ..p.clone()
            }])
            .unwrap()
            .remove(0);
        assert_eq!(text(&e.record), text(&direct), "at {} s", e.t_end_s);
        assert!(e.stop != StopReason::Horizon);
        horizons.insert(e.t_end_s.to_bits());
    }
    assert!(
        horizons.len() >= 3,
        "the designs stop at different horizons: {horizons:?}"
    );
    // The loads no thermal torque can carry stop stalled before the maximum (the test of
    // `explore::horizon` reads the kernel's record as it reads the CPU's).
    assert!(ext
        .iter()
        .any(|e| e.stop == StopReason::Stalled && e.t_end_s < 80.0));
}
