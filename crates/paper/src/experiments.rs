//! The paper's experiments as one plan, which `fre reproduce` and `fre calibrate` both run: the
//! baseline (10.1, 6.4), a source sweep (10.2), a load sweep (10.3), the 9 × 8 gain grid (10.4)
//! and the capped distributions (7.2); reproduction adds the controller sweeps (6.4, 9.2,
//! Proposition 6.2) and the uncapped distributions. Every run of a plan goes into one ensemble
//! (a calibration batches every candidate's); [`Plan::split`] hands each experiment's records
//! back, and [`PlanRuns::claim_records`] gives them to the claims table's measures.
//!
//! The two plans differ in their grids only: reproduction's are fine (10 °C, 0.25 N m) and it
//! bisects the stall boundary; a calibration candidate's are coarse (25 °C, 0.5 N m, no
//! bisection), so that a candidate costs ~100 runs.

use crate::claim_records::{ClaimRecords, ControllerRuns, OffGrid, Run, Scan};
use fre_explore::axis::{Axis, Role};
use fre_explore::sweep::Sweep;
use fre_model::{Distribution, Params, RegimeThresholds, SummaryRecord};

/// A calibration candidate's 10.2 source temperatures, °C: 350–450 holds four points,
/// 450–700 five.
pub const SOURCE_TEMPERATURES: [f64; 12] = [
    275.0, 300.0, 325.0, 350.0, 375.0, 400.0, 425.0, 450.0, 500.0, 550.0, 600.0, 700.0,
];
/// A calibration candidate's 10.3 constant loads, N m; 0.5–3 holds six points, 3–6 four.
pub const LOADS: [f64; 15] = [
    0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0,
];

/// 10.4: the paper's gain axes, Kp 0.2..1.8 by 0.2 (9 values) and Kd 0..0.35 by 0.05 (8).
pub fn gain_axes() -> (Vec<f64>, Vec<f64>) {
    (steps(0.2, 1.8, 0.2), steps(0.0, 0.35, 0.05))
}

/// The (Kp, Kd) pairs of `kp` × `kd`, Kd varying fastest (the order of a sweep's grid).
fn kp_kd_grid(kp: &[f64], kd: &[f64]) -> Vec<(f64, f64)> {
    kp.iter()
        .flat_map(|&p| kd.iter().map(move |&d| (p, d)))
        .collect()
}

/// The 9 × 8 grid of [`gain_axes`], Kd varying fastest.
pub fn gain_grid() -> Vec<(f64, f64)> {
    let (kp, kd) = gain_axes();
    kp_kd_grid(&kp, &kd)
}

/// 7.2: the per-coil cap as a fraction of τ_EM^max.
pub const COIL_CAP_FRACTION: f64 = 1.0 / 3.0;

/// 6.4, Kp: the swing along Kp at the baseline's Kd and Kω.
pub fn kp_swing_axis() -> Vec<f64> {
    steps(0.4, 4.0, 0.4)
}
/// 6.4, Kd: the Kd values of the rise-time scan (dense traces, not in the ensemble).
pub const KD_RISE: [f64; 6] = [0.0, 0.1, 0.2, 0.4, 0.8, 1.6];
/// 9.2: the Kp × Kd grid on which a small Kd relative to Kp oscillates.
pub const OSCILLATION_KP: [f64; 4] = [0.8, 1.6, 2.4, 3.2];
/// See [`OSCILLATION_KP`].
pub const OSCILLATION_KD: [f64; 5] = [0.0, 0.05, 0.1, 0.2, 0.4];

/// The 9.2 grid, [`OSCILLATION_KP`] × [`OSCILLATION_KD`], Kd varying fastest.
pub fn oscillation_grid() -> Vec<(f64, f64)> {
    kp_kd_grid(&OSCILLATION_KP, &OSCILLATION_KD)
}
/// Proposition 6.2: the Kω values of the settled-offset scan.
pub const KW_SCAN: [f64; 6] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
/// The horizon of the settled-speed claim (Proposition 6.2): ω* is a settled value, so the
/// runs go on well past the paper's 8 s transient.
pub const SETTLED_HORIZON: f64 = 30.0;

/// `from`, `from + step`, … up to `to`, each rounded to 9 decimals (so that 0.1·3 is 0.3).
pub fn steps(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    (0..n)
        .map(|i| ((from + i as f64 * step) * 1e9).round() / 1e9)
        .collect()
}

/// Which experiments run, on which grids.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// 10.2: source temperatures, °C (the core starts with the walls).
    pub sources: Vec<f64>,
    /// 10.3: constant loads, N m.
    pub loads: Vec<f64>,
    /// Whether the controller sweeps and the uncapped distributions run too.
    pub controller: bool,
}

impl Plan {
    /// `fre reproduce`'s: sources 300..700 °C by 10, loads 0.5..9 N m by 0.25, every sweep.
    pub fn reproduction() -> Self {
        Plan {
            sources: steps(300.0, 700.0, 10.0),
            loads: steps(0.5, 9.0, 0.25),
            controller: true,
        }
    }

    /// One calibration candidate's: the coarse grids, no controller sweeps.
    pub fn calibration() -> Self {
        Plan {
            sources: SOURCE_TEMPERATURES.to_vec(),
            loads: LOADS.to_vec(),
            controller: false,
        }
    }

    /// Runs per design: baseline, sources, loads, gains, two capped distributions and, with the
    /// controller sweeps, two uncapped ones and the Kp, oscillation and Kω scans.
    pub fn run_count(&self) -> usize {
        let controller = 2 + kp_swing_axis().len() + oscillation_grid().len() + KW_SCAN.len();
        1 + self.sources.len()
            + self.loads.len()
            + gain_grid().len()
            + 2
            + if self.controller { controller } else { 0 }
    }

    /// The load sweep of `base` (its grid, for the stall boundary's bisection).
    pub fn load_sweep(&self, base: &Params) -> Sweep {
        Sweep::new(
            base.clone(),
            vec![axis(Role::Load.param(), self.loads.clone())],
        )
    }

    /// Every run of the plan on design `base`, in the order [`Plan::split`] expects.
    pub fn params(&self, base: &Params) -> Vec<Params> {
        let with = |f: &dyn Fn(&mut Params)| {
            let mut p = base.clone();
            f(&mut p);
            p
        };
        let mut runs = Vec::with_capacity(self.run_count());
        runs.push(base.clone());
        runs.extend(self.sources.iter().map(|&t| {
            with(&|p| {
                p.t_source = t;
                p.t_core0 = None;
            })
        }));
        runs.extend(self.loads.iter().map(|&tau0| with(&|p| p.tau0 = tau0)));
        let gains = |(kp, kd): (f64, f64)| {
            with(&|p| {
                p.kp = kp;
                p.kd = kd;
            })
        };
        runs.extend(gain_grid().into_iter().map(gains));
        let distribution = |d: Distribution, cap: Option<f64>| {
            with(&|p| {
                p.distribution = d;
                p.tau_coil_max = cap;
            })
        };
        let cap = base.tau_em_max * COIL_CAP_FRACTION;
        runs.push(distribution(Distribution::Slope, Some(cap)));
        runs.push(distribution(Distribution::Proportional, Some(cap)));
        if self.controller {
            runs.push(distribution(Distribution::Slope, None));
            runs.push(distribution(Distribution::Proportional, None));
            runs.extend(kp_swing_axis().into_iter().map(|kp| with(&|p| p.kp = kp)));
            runs.extend(oscillation_grid().into_iter().map(gains));
            runs.extend(KW_SCAN.iter().map(|&kw| {
                with(&|p| {
                    p.kw = kw;
                    p.t_end = SETTLED_HORIZON;
                })
            }));
        }
        debug_assert_eq!(runs.len(), self.run_count());
        runs
    }

    /// Splits the records (and parameters) of [`Plan::params`] by experiment.
    pub fn split<'a>(&self, records: &'a [SummaryRecord], params: &'a [Params]) -> PlanRuns<'a> {
        assert_eq!(records.len(), self.run_count());
        assert_eq!(params.len(), self.run_count());
        let mut at = 0;
        let mut take = |n: usize| {
            let span = at..at + n;
            at += n;
            (&records[span.clone()], &params[span])
        };
        let baseline = take(1);
        let source = take(self.sources.len());
        let load = take(self.loads.len());
        let gains = take(gain_grid().len());
        let capped = take(2).0;
        let controller = self.controller.then(|| {
            let uncapped = take(2).0;
            PlanControllerRuns {
                uncapped: [&uncapped[0], &uncapped[1]],
                kp: take(kp_swing_axis().len()),
                oscillation: take(oscillation_grid().len()),
                kw: take(KW_SCAN.len()),
            }
        });
        PlanRuns {
            plan: self.clone(),
            baseline: (&baseline.0[0], &baseline.1[0]),
            source,
            load,
            gains,
            capped: [&capped[0], &capped[1]],
            controller,
        }
    }
}

/// The axis of `param` over `values`, with the parameter's unit.
pub fn axis(param: &str, values: Vec<f64>) -> Axis {
    Axis {
        param: param.to_string(),
        unit: Params::unit_of(param),
        values,
    }
}

/// A scan's records and parameters.
type Slices<'a> = (&'a [SummaryRecord], &'a [Params]);

/// One design's records, by experiment of its plan.
pub struct PlanRuns<'a> {
    pub plan: Plan,
    pub baseline: (&'a SummaryRecord, &'a Params),
    /// Parallel to the plan's sources.
    pub source: Slices<'a>,
    /// Parallel to the plan's loads.
    pub load: Slices<'a>,
    /// Parallel to [`gain_grid`].
    pub gains: Slices<'a>,
    /// The capped slope and proportional runs.
    pub capped: [&'a SummaryRecord; 2],
    pub controller: Option<PlanControllerRuns<'a>>,
}

/// The controller sweeps' records, where the plan runs them.
pub struct PlanControllerRuns<'a> {
    /// The uncapped slope and proportional runs.
    pub uncapped: [&'a SummaryRecord; 2],
    /// Parallel to [`kp_swing_axis`].
    pub kp: Slices<'a>,
    /// Parallel to [`OSCILLATION_KP`] × [`OSCILLATION_KD`], Kd fastest.
    pub oscillation: Slices<'a>,
    /// Parallel to [`KW_SCAN`].
    pub kw: Slices<'a>,
}

/// What a plan's ensemble does not hold and a pipeline may add: the bisected stall boundary
/// and the rise times from dense traces (`fre reproduce`).
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// 10.3: the stall boundary bisected between the load scan's points.
    pub stall_bisected: Option<f64>,
    /// 6.4: (Kd of [`KD_RISE`], rise time in s).
    pub kd_rise: Vec<(f64, f64)>,
}

impl<'a> PlanRuns<'a> {
    /// The records as the claims table measures them, with what the pipeline added; a
    /// boundary off the grid reads as `off_grid` says.
    pub fn claim_records(
        &self,
        th: &RegimeThresholds,
        extras: &Extras,
        off_grid: OffGrid,
    ) -> ClaimRecords<'a> {
        let scan = |at: Vec<f64>, (r, p): Slices<'a>| Scan::new(at, r, p, th);
        ClaimRecords {
            baseline: Run::new(self.baseline.0, self.baseline.1, th),
            source: scan(self.plan.sources.clone(), self.source),
            load: scan(self.plan.loads.clone(), self.load),
            stall_bisected: extras.stall_bisected,
            gains: Scan::new(gain_grid(), self.gains.0, self.gains.1, th),
            capped: self.capped,
            off_grid,
            controller: self.controller.as_ref().map(|c| ControllerRuns {
                kp: scan(kp_swing_axis(), c.kp),
                kd_rise: extras.kd_rise.clone(),
                oscillation: Scan::new(oscillation_grid(), c.oscillation.0, c.oscillation.1, th),
                kw: scan(KW_SCAN.to_vec(), c.kw),
                uncapped: c.uncapped,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plans_lay_out_and_split_every_run_once() {
        let base = fre_model::Scenario::builtin_baseline(&[]).unwrap().params;
        for plan in [Plan::reproduction(), Plan::calibration()] {
            let params = plan.params(&base);
            assert_eq!(params.len(), plan.run_count());
            // Records standing for their run's index: each experiment gets its own runs.
            let records: Vec<SummaryRecord> = (0..params.len())
                .map(|i| {
                    let totals = fre_model::record::RunTotals::default();
                    let mut r =
                        SummaryRecord::from_totals(&base, fre_model::Precision::F64, &totals);
                    r.e_th = i as f64;
                    r
                })
                .collect();
            let runs = plan.split(&records, &params);
            assert_eq!(runs.baseline.0.e_th, 0.0);
            assert_eq!(runs.source.1.len(), plan.sources.len());
            assert_eq!(runs.source.1[0].t_source, plan.sources[0]);
            assert_eq!(runs.source.1[0].t_core0, None);
            assert_eq!(
                runs.load.1.last().unwrap().tau0,
                *plan.loads.last().unwrap()
            );
            assert_eq!((runs.gains.1[1].kp, runs.gains.1[1].kd), gain_grid()[1]);
            match &runs.controller {
                Some(c) => {
                    assert_eq!(c.uncapped[0].e_th, runs.capped[1].e_th + 1.0);
                    assert_eq!(c.kw.1[0].t_end, SETTLED_HORIZON);
                    assert_eq!(c.kw.0.last().unwrap().e_th, (plan.run_count() - 1) as f64);
                }
                None => assert_eq!(runs.capped[1].e_th, (plan.run_count() - 1) as f64),
            }
        }
    }
}
