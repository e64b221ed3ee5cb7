//! The records every claim is measured from ([`ClaimRecords`]), whichever grids a pipeline ran:
//! `fre reproduce`'s fine grids with a bisected stall boundary and its controller sweeps, or a
//! calibration candidate's coarse grids. Each row of the claims table (`explore::claims`)
//! measures its claim from this one value, so the report's verdict and the calibration's score
//! read the same measure; the methods here are the vocabulary those measures share with the
//! report's words.
//!
//! Where a pipeline's grid cannot place a boundary (nothing stalls, every source collapses),
//! [`OffGrid`] says what the measure reads: the report does not guess, the calibration extends
//! the grid so that its search still sees which way to go.

use fre_explore::analysis::pareto::{knee, pareto_front, Effort, FrontPoint};
use fre_model::analytic::collapse_source_temperature;
use fre_model::record::detrended_swing;
use fre_model::{predicates, Params, Predicates, Regime, RegimeThresholds, SummaryRecord};

/// What a boundary measure reads when the boundary lies off the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OffGrid {
    /// Unknown: NaN, a claim not met (`fre reproduce`, whose verdict must not guess).
    Unknown,
    /// Extended past the grid's end by a stated rule, so that a candidate whose boundary lies
    /// just off the grid scores by how far (the calibration's search needs that gradient).
    Extended,
}

impl OffGrid {
    /// `extended()` when the grid may be extended, NaN otherwise.
    fn read(self, extended: impl FnOnce() -> f64) -> f64 {
        match self {
            OffGrid::Unknown => f64::NAN,
            OffGrid::Extended => extended(),
        }
    }
}

/// One run with its parameters and regime predicates.
pub struct Run<'a> {
    pub record: &'a SummaryRecord,
    pub params: &'a Params,
    pub predicates: Predicates,
}

impl<'a> Run<'a> {
    pub fn new(record: &'a SummaryRecord, params: &'a Params, th: &RegimeThresholds) -> Self {
        Run {
            record,
            params,
            predicates: predicates(record, params, th),
        }
    }

    pub fn regime(&self) -> Regime {
        self.predicates.regime()
    }
}

/// A scan: runs at the points `at` (a swept value or a pair of them), in grid order.
pub struct Scan<'a, X> {
    pub at: Vec<X>,
    pub records: &'a [SummaryRecord],
    pub params: &'a [Params],
    pub predicates: Vec<Predicates>,
}

impl<'a, X: Copy> Scan<'a, X> {
    pub fn new(
        at: Vec<X>,
        records: &'a [SummaryRecord],
        params: &'a [Params],
        th: &RegimeThresholds,
    ) -> Self {
        assert_eq!(at.len(), records.len(), "one record per scan point");
        assert_eq!(params.len(), records.len(), "one parameter set per record");
        let predicates = records
            .iter()
            .zip(params)
            .map(|(r, p)| predicates(r, p, th))
            .collect();
        Scan {
            at,
            records,
            params,
            predicates,
        }
    }

    pub fn len(&self) -> usize {
        self.at.len()
    }

    pub fn is_empty(&self) -> bool {
        self.at.is_empty()
    }

    pub fn regime(&self, i: usize) -> Regime {
        self.predicates[i].regime()
    }

    pub fn regimes(&self) -> Vec<Regime> {
        self.predicates.iter().map(Predicates::regime).collect()
    }
}

impl Scan<'_, f64> {
    /// The points with lo ≤ x < hi.
    pub fn below(&self, lo: f64, hi: f64) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.at[i] >= lo && self.at[i] < hi)
            .collect()
    }

    /// The points with lo ≤ x ≤ hi.
    pub fn within(&self, lo: f64, hi: f64) -> Vec<usize> {
        (0..self.len())
            .filter(|&i| self.at[i] >= lo && self.at[i] <= hi)
            .collect()
    }

    /// (min, max) of `f` over the points `idx`.
    pub fn range(&self, idx: &[usize], f: impl Fn(&SummaryRecord) -> f64) -> (f64, f64) {
        idx.iter()
            .map(|&i| f(&self.records[i]))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            })
    }
}

/// The controller sweeps `fre reproduce` runs for the paper's qualitative controller claims
/// (the calibration does not run them).
pub struct ControllerRuns<'a> {
    /// 6.4: Kp scan at the baseline's Kd and Kω.
    pub kp: Scan<'a, f64>,
    /// 6.4: (Kd, rise time to ω_target − speed_band in s, ∞ when never), from dense traces.
    pub kd_rise: Vec<(f64, f64)>,
    /// 9.2: the (Kp, Kd) scan.
    pub oscillation: Scan<'a, (f64, f64)>,
    /// Proposition 6.2: the Kω scan on settled-horizon runs.
    pub kw: Scan<'a, f64>,
    /// 7.2: the uncapped slope and proportional runs.
    pub uncapped: [&'a SummaryRecord; 2],
}

impl ControllerRuns<'_> {
    /// The detrended final-quarter swing of ω along the Kp scan, rad/s.
    pub fn kp_swings(&self) -> Vec<f64> {
        self.kp
            .records
            .iter()
            .zip(self.kp.params)
            .map(|(r, p)| detrended_swing(r, p.t_end))
            .collect()
    }

    /// The Kp values above `base_kp` whose runs oscillate.
    pub fn oscillating_kp_above(&self, base_kp: f64) -> Vec<f64> {
        (0..self.kp.len())
            .filter(|&i| self.kp.predicates[i].oscillating && self.kp.at[i] > base_kp)
            .map(|i| self.kp.at[i])
            .collect()
    }

    /// The rise time at Kd = `kd` if scanned, else at the scan's third point; and at the largest
    /// Kd.
    pub fn kd_rise_base_and_max(&self, kd: f64) -> (f64, f64) {
        let base = self
            .kd_rise
            .iter()
            .find(|(k, _)| *k == kd)
            .map_or(self.kd_rise[2].1, |&(_, t)| t);
        (base, self.kd_rise[self.kd_rise.len() - 1].1)
    }

    /// Kd/Kp of the oscillating runs and of the others, each in scan order.
    pub fn oscillation_ratios(&self) -> (Vec<f64>, Vec<f64>) {
        let ratio = |i: usize| self.oscillation.at[i].1 / self.oscillation.at[i].0;
        let (osc, calm): (Vec<usize>, Vec<usize>) =
            (0..self.oscillation.len()).partition(|&i| self.oscillation.predicates[i].oscillating);
        (
            osc.into_iter().map(ratio).collect(),
            calm.into_iter().map(ratio).collect(),
        )
    }

    /// |mean ω − ω_target| over the final quarter along the Kω scan, rad/s.
    pub fn kw_offsets(&self, omega_target: f64) -> Vec<f64> {
        self.kw
            .records
            .iter()
            .map(|r| (r.omega_mean - omega_target).abs())
            .collect()
    }
}

/// Everything the claims are measured from.
pub struct ClaimRecords<'a> {
    /// 10.1 and 6.4: the design itself.
    pub baseline: Run<'a>,
    /// 10.2: the source scan (t_source, °C), the core starting with the walls.
    pub source: Scan<'a, f64>,
    /// 10.3: the load scan (tau0, N m).
    pub load: Scan<'a, f64>,
    /// 10.3: the stall boundary bisected between the load scan's points, where a pipeline
    /// bisects (`fre reproduce`); otherwise the measure takes the bracket's midpoint.
    pub stall_bisected: Option<f64>,
    /// 10.4: the (Kp, Kd) gain grid.
    pub gains: Scan<'a, (f64, f64)>,
    /// 7.2: the capped slope and proportional runs.
    pub capped: [&'a SummaryRecord; 2],
    pub off_grid: OffGrid,
    /// The controller sweeps, where the pipeline runs them.
    pub controller: Option<ControllerRuns<'a>>,
}

impl ClaimRecords<'_> {
    /// 10.2: the lowest source that does not collapse. Below the scan (the coldest source
    /// already runs), extended to the analytic collapse source (MODEL.md: settled walls at
    /// t_min) when that is colder; above it (every source collapses), 25 °C past the hottest.
    pub fn lowest_alive_source(&self) -> f64 {
        let s = &self.source;
        match (0..s.len()).find(|&i| s.regime(i) != Regime::ThermalCollapse) {
            Some(0) => self
                .off_grid
                .read(|| s.at[0].min(collapse_source_temperature(&s.params[0]))),
            Some(i) => s.at[i],
            None => self.off_grid.read(|| s.at[s.len() - 1] + 25.0),
        }
    }

    /// 10.2: (points meeting `ok`, points) of the sources in [lo, hi).
    pub fn source_share(
        &self,
        lo: f64,
        hi: f64,
        ok: impl Fn(&SummaryRecord, Regime) -> bool,
    ) -> (usize, usize) {
        let idx = self.source.below(lo, hi);
        let met = idx
            .iter()
            .filter(|&&i| ok(&self.source.records[i], self.source.regime(i)))
            .count();
        (met, idx.len())
    }

    /// 10.3: the bisected stall boundary, or the midpoint between the last running and the
    /// first stalled load. Off the scan: half the first load when that already stalls, half a
    /// step past the last when nothing stalls.
    pub fn stall_boundary(&self) -> f64 {
        if let Some(b) = self.stall_bisected {
            return b;
        }
        let l = &self.load;
        let n = l.len();
        match (0..n).find(|&i| l.predicates[i].stalled) {
            Some(0) => self.off_grid.read(|| l.at[0] / 2.0),
            Some(i) => 0.5 * (l.at[i - 1] + l.at[i]),
            None => self
                .off_grid
                .read(|| l.at[n - 1] + 0.5 * (l.at[n - 1] - l.at[n - 2])),
        }
    }

    /// 10.3: the load of the η_settled peak among the loads that do not stall.
    pub fn eta_peak(&self) -> Option<usize> {
        let l = &self.load;
        (0..l.len())
            .filter(|&i| !l.predicates[i].stalled)
            .max_by(|&a, &b| {
                l.records[a]
                    .eta_settled()
                    .total_cmp(&l.records[b].eta_settled())
            })
    }

    /// 10.3: the first load ≥ 6 N m (the scan's first point if none).
    pub fn load_6(&self) -> usize {
        self.load.at.iter().position(|&t| t >= 6.0).unwrap_or(0)
    }

    /// 10.3: the last load that does not stall ([`load_6`](Self::load_6) if every load stalls).
    pub fn last_running_load(&self) -> usize {
        let l = &self.load;
        (0..l.len())
            .rev()
            .find(|&i| !l.predicates[i].stalled)
            .unwrap_or_else(|| self.load_6())
    }

    /// 10.3: the summed decreases of η_settled between neighbouring loads over 0.5–3 N m.
    pub fn eta_decrease_below_3(&self) -> f64 {
        self.load
            .within(0.5, 3.0)
            .windows(2)
            .map(|w| {
                let eta = |i: usize| self.load.records[i].eta_settled();
                (eta(w[0]) - eta(w[1])).max(0.0)
            })
            .sum()
    }

    /// 10.4: the steady gain pairs, their front and its knee.
    pub fn gain_front(&self) -> (Vec<FrontPoint>, Vec<FrontPoint>, Option<FrontPoint>) {
        let steady: Vec<FrontPoint> = FrontPoint::of_records(self.gains.records, 0, Effort::Energy)
            .into_iter()
            .filter(|q| self.gains.regime(q.index) == Regime::Steady)
            .collect();
        let front = pareto_front(&steady);
        let k = knee(&front);
        (steady, front, k)
    }

    /// The controller claims' measures: NaN parts where the pipeline did not run the sweeps.
    fn controller_measure(
        &self,
        parts: usize,
        f: impl FnOnce(&ControllerRuns, &Params) -> Vec<f64>,
    ) -> Vec<f64> {
        self.controller
            .as_ref()
            .map_or(vec![f64::NAN; parts], |c| f(c, self.baseline.params))
    }

    /// 6.4: [some Kp above the baseline's oscillates, the swing grows from the baseline's Kp to
    /// the largest].
    pub fn kp_oscillation(&self) -> Vec<f64> {
        self.controller_measure(2, |c, base| {
            let swings = c.kp_swings();
            let at_base = c.kp.at.iter().position(|&k| (k - base.kp).abs() < 1e-9);
            let grows = at_base.is_some_and(|b| swings[swings.len() - 1] > swings[b]);
            vec![
                truth(!c.oscillating_kp_above(base.kp).is_empty()),
                truth(grows),
            ]
        })
    }

    /// 6.4: [the rise time at the largest Kd is at least 1.1 × the baseline's].
    pub fn kd_sluggish(&self) -> Vec<f64> {
        self.controller_measure(1, |c, base| {
            let (rise_base, rise_max) = c.kd_rise_base_and_max(base.kd);
            vec![truth(rise_max >= 1.1 * rise_base)]
        })
    }

    /// 9.2: [some run oscillates, every oscillating run has a smaller Kd/Kp than every calm one].
    pub fn kd_small_oscillation(&self) -> Vec<f64> {
        self.controller_measure(2, |c, _| {
            let (osc, calm) = c.oscillation_ratios();
            let max_osc = osc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min_calm = calm.iter().copied().fold(f64::INFINITY, f64::min);
            vec![truth(!osc.is_empty()), truth(max_osc < min_calm)]
        })
    }

    /// Proposition 6.2: [the settled offset does not grow with Kω (0.01 rad/s slack), the
    /// largest Kω at most halves the smallest's].
    pub fn kw_droop(&self) -> Vec<f64> {
        self.controller_measure(2, |c, base| {
            let o = c.kw_offsets(base.omega_target);
            let falling = o.windows(2).all(|w| w[1] <= w[0] + 0.01);
            vec![truth(falling), truth(o[o.len() - 1] <= 0.5 * o[0])]
        })
    }

    /// 7.2: [without a cap, slope and proportional give the same motion, bit for bit].
    pub fn uncapped_same(&self) -> Vec<f64> {
        self.controller_measure(1, |c, _| {
            let [s, p] = c.uncapped;
            vec![truth(
                s.omega_final == p.omega_final && s.e_em == p.e_em && s.eps_omega == p.eps_omega,
            )]
        })
    }
}

/// Measured as 1 when `b` holds, 0 when it does not (a `Target::Holds` part).
pub fn truth(b: bool) -> f64 {
    f64::from(u8::from(b))
}
