//! Runs a sweep's grid chunk by chunk on a backend, handing each chunk's records to a sink (the
//! streaming CSV writer, and whatever progress display the caller keeps) and keeping only what
//! the analysis needs: per instance its regime, its predicates and its (E_ctrl, ε_ω) pair; the
//! running Pareto fronts (over the feasible runs, and over every run for comparison); and for
//! one-axis sweeps the curve metrics. Memory is bounded by the chunk plus
//! `outcome::BYTES_PER_INSTANCE` per instance.

use std::time::Instant;

use super::horizon::{run_past_first, Extended, Horizon, HorizonCost};
use super::instances::Instances;
use super::outcome::{ContinuedCost, CurvePoint, HorizonOutcome, SweepOutcome};
use super::sweep::Sweep;
use crate::analysis::pareto::{FrontPoint, RunningFront};
use crate::backend::Backend;
use crate::backend::BackendError;
use crate::decision::cells::{cell_of, decision_cell, DecisionCell};
use crate::decision::scores::CellOutcome;
use fre_model::{predicates, settled, Params, Predicates, Regime, RegimeThresholds, SummaryRecord};

/// Instances per chunk: large enough to keep every core (or a GPU) busy, small enough that a
/// chunk's records stay a few tens of MB.
pub const SWEEP_CHUNK: usize = 1 << 16;

/// What the sink sees of one chunk: where it starts in the grid, its parameters (with each
/// record's own horizon as `t_end`), records and predicates (the regime of each is
/// `Predicates::regime`), and with a sweep horizon each record's horizon and stop.
pub struct Chunk<'a> {
    pub start: usize,
    /// The grid index of each row where they are not `start..` in order (a refined map's runs,
    /// scattered over its finest grid).
    pub indices: Option<&'a [usize]>,
    pub params: &'a [Params],
    pub records: &'a [SummaryRecord],
    pub predicates: &'a [Predicates],
    pub horizons: Option<&'a [Horizon]>,
    /// What running the chunk cost (nothing for a chunk taken from a journal or a part).
    pub cost: HorizonCost,
    /// The rows the run continued past the sweep's horizon for its decision, each row's
    /// longer run (`None`: it stopped there), and what that cost; `None` where the run did
    /// not continue any (no such decision, a journal's or a shard's chunk).
    pub continued: Option<(&'a [Option<Extended>], ContinuedCost)>,
}

impl Chunk<'_> {
    /// The grid index of row `k`.
    pub fn index(&self, k: usize) -> usize {
        self.indices.map_or(self.start + k, |ix| ix[k])
    }
}

/// A chunk's records as computed or journaled, with their horizons where the sweep has one.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkRecords {
    pub records: Vec<SummaryRecord>,
    pub horizons: Option<Vec<Horizon>>,
}

/// Errors of a sweep run: the backend's, or the sink's (writing records).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Sink(#[from] anyhow::Error),
}

/// What a sweep keeps of its records while they stream, chunk by chunk in grid order: a run
/// of the grid ([`run_sweep`]) and a merge of its shards' records (`fre merge`) both feed it,
/// so the two leave the same [`SweepOutcome`].
pub struct OutcomeBuilder<'a> {
    sweep: &'a Sweep,
    thresholds: &'a RegimeThresholds,
    next: usize,
    regimes: Vec<Regime>,
    preds: Vec<Predicates>,
    objectives: Vec<(f64, f64)>,
    front: RunningFront,
    front_unfiltered: RunningFront,
    curve: Vec<CurvePoint>,
    settled: Vec<bool>,
    decision_cells: Vec<CellOutcome>,
    continued: Vec<Option<DecisionCell>>,
    continued_cost: ContinuedCost,
    horizon: Option<HorizonOutcome>,
}

impl<'a> OutcomeBuilder<'a> {
    pub fn new(sweep: &'a Sweep, thresholds: &'a RegimeThresholds) -> Self {
        OutcomeBuilder {
            sweep,
            thresholds,
            next: 0,
            regimes: Vec::new(),
            preds: Vec::new(),
            objectives: Vec::new(),
            front: RunningFront::default(),
            front_unfiltered: RunningFront::default(),
            curve: Vec::new(),
            settled: Vec::new(),
            decision_cells: Vec::new(),
            continued: Vec::new(),
            continued_cost: ContinuedCost::default(),
            horizon: sweep.horizon.as_ref().map(|_| HorizonOutcome::default()),
        }
    }

    /// The grid index the next chunk must start at.
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// Adds the records of the grid points `next_index()..` (with their parameters, each
    /// `t_end` its record's horizon, and the horizons where the sweep has them); returns their
    /// predicates.
    pub fn add(
        &mut self,
        params: &[Params],
        records: &[SummaryRecord],
        horizons: Option<&[Horizon]>,
    ) -> Vec<Predicates> {
        let predicates: Vec<Predicates> = records
            .iter()
            .zip(params)
            .map(|(r, p)| predicates(r, p, self.thresholds))
            .collect();
        self.push(&Chunk {
            start: self.next,
            indices: None,
            params,
            records,
            predicates: &predicates,
            horizons,
            cost: HorizonCost::default(),
            continued: None,
        });
        predicates
    }

    /// Adds one chunk, which must start at `next_index()`.
    pub fn push(&mut self, chunk: &Chunk<'_>) {
        let (sweep, start) = (self.sweep, self.next);
        assert!(
            chunk.start == start && chunk.indices.is_none(),
            "chunks come in grid order"
        );
        let (params, records) = (chunk.params, chunk.records);
        let chunk_regimes: Vec<Regime> = chunk.predicates.iter().map(Predicates::regime).collect();
        let points = FrontPoint::of_records(records, start, sweep.effort());
        let feasible: Vec<FrontPoint> = points
            .iter()
            .filter(|q| sweep.is_feasible(chunk_regimes[q.index - start]))
            .copied()
            .collect();
        self.front.add(&feasible);
        self.front_unfiltered.add(&points);
        self.objectives.extend(records.iter().map(|r| {
            if r.is_ok() {
                (sweep.effort().of(r), r.eps_omega)
            } else {
                (f64::NAN, f64::NAN)
            }
        }));
        if sweep.axes.len() == 1 {
            self.curve.extend(
                records
                    .iter()
                    .zip(params)
                    .zip(&chunk_regimes)
                    .enumerate()
                    .map(|(k, ((r, p), &regime))| CurvePoint {
                        value: sweep.values(start + k)[0],
                        f_em: r.f_em(),
                        eta_load: r.eta_load(),
                        eta_settled: r.eta_settled(),
                        speed_error: r.omega_mean - p.omega_target,
                        regime,
                    }),
            );
        }
        if let (Some(h), Some(spec)) = (&mut self.horizon, &sweep.horizon) {
            h.cost.rounds = h.cost.rounds.max(chunk.cost.rounds);
            h.cost.runs += chunk.cost.runs;
            h.cost.instance_steps += chunk.cost.instance_steps;
            let at_max = Params {
                t_end: spec.max_s,
                ..sweep.base.clone()
            };
            h.fixed_at_max_instance_steps += records.len() as u64 * at_max.n_steps() as u64;
            h.count(chunk.horizons.into_iter().flatten());
        }
        self.settled.extend(
            records
                .iter()
                .zip(params)
                .map(|(r, p)| settled(r, p, self.thresholds)),
        );
        if let Some(spec) = &sweep.decision {
            self.decision_cells.extend(
                records
                    .iter()
                    .zip(params)
                    .map(|(r, p)| cell_of(spec, r, p, self.thresholds)),
            );
            // The cells the run continued, as the decision reads them at their own horizons.
            let continued = chunk.continued.map(|(ext, cost)| {
                self.continued_cost.runs += cost.runs;
                self.continued_cost.instance_steps += cost.instance_steps;
                self.continued_cost.seconds += cost.seconds;
                ext
            });
            self.continued.extend((0..records.len()).map(|k| {
                let e = continued?[k].as_ref()?;
                Some(decision_cell(spec, e, &params[k], self.thresholds))
            }));
        }
        self.regimes.extend(chunk_regimes);
        self.preds.extend_from_slice(chunk.predicates);
        self.next += records.len();
    }

    /// The outcome; `seconds` is the wall time it took, of which the grid's (the cells it
    /// continued past the sweep's horizon are the decision's horizon stage, and counted there).
    pub fn finish(self, seconds: f64) -> SweepOutcome {
        let seconds = (seconds - self.continued_cost.seconds).max(0.0);
        SweepOutcome {
            regimes: self.regimes,
            predicates: self.preds,
            objectives: self.objectives,
            front: self.front.front().to_vec(),
            front_unfiltered: self.front_unfiltered.front().to_vec(),
            curve: self.curve,
            settled: self.settled,
            decision_cells: self.decision_cells,
            continued: self.continued,
            continued_cost: self.continued_cost,
            horizon: self.horizon,
            seconds,
        }
    }
}

/// Runs the instances `range` (of a sweep's grid, or a point list) chunk by chunk, handing each
/// chunk to `sink` (records written, progress shown) as it completes. A shard runs its part of
/// the grid this way; [`run_sweep`] runs the whole grid and analyses it on the way.
pub fn run_range(
    instances: &(impl Instances + ?Sized),
    range: std::ops::Range<usize>,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<(), RunError> {
    run_chunks(
        instances,
        range,
        SWEEP_CHUNK,
        thresholds,
        backend,
        None,
        |_, _| Ok(None),
        sink,
    )
}

/// Records of a chunk already computed (a journal's), by its start and length; `None` to run it.
pub trait Journaled: FnMut(usize, usize) -> anyhow::Result<Option<ChunkRecords>> {}
impl<F: FnMut(usize, usize) -> anyhow::Result<Option<ChunkRecords>>> Journaled for F {}

/// A grid run that goes on past its horizon for its decision: each instance whose record at
/// `first_s` has not settled runs on until settled up to `max_s`, continued from its state
/// (`horizon::run_past_first`), so that the decision's horizon stage reruns none of the steps
/// the grid ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PastFirst {
    pub first_s: f64,
    pub max_s: f64,
}

impl PastFirst {
    /// What `sweep`'s decision asks of its grid's run: its unsettled cells run on up to its
    /// `horizon.max_s`, where that is beyond the sweep's horizon.
    pub fn of(sweep: &Sweep) -> Option<PastFirst> {
        let spec = sweep.decision.as_ref()?;
        (sweep.horizon.is_none() && spec.horizon_max_s > sweep.base.t_end).then_some(PastFirst {
            first_s: sweep.base.t_end,
            max_s: spec.horizon_max_s,
        })
    }
}

/// The chunk loop: chunks of `chunk` instances from `range.start`, each taken from `journaled`
/// when it has them, else run on `backend` (continued past its horizon where `past_first`
/// says so and the chunk has one horizon, `first_s`), then handed to `sink`. `fre eval` runs
/// a point list through it with its journal; a sweep's grid goes through
/// [`run_sweep_resuming`].
#[allow(clippy::too_many_arguments)]
pub fn run_chunks(
    instances: &(impl Instances + ?Sized),
    range: std::ops::Range<usize>,
    chunk: usize,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    past_first: Option<PastFirst>,
    mut journaled: impl Journaled,
    mut sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<(), RunError> {
    let mut start = range.start;
    while start < range.end {
        let end = (start + chunk.max(1)).min(range.end);
        let mut params: Vec<Params> = (start..end).map(|i| instances.point(i)).collect();
        let mut cost = HorizonCost::default();
        let mut continued = None;
        let past_first = past_first.filter(|f| {
            instances.horizon().is_none() && params.iter().all(|p| p.t_end == f.first_s)
        });
        let ChunkRecords { records, horizons } = match (journaled(start, end - start)?, past_first)
        {
            (Some(c), _) => c,
            (None, Some(f)) => {
                let t0 = Instant::now();
                let goes_on = |r: &SummaryRecord, p: &Params| !settled(r, p, thresholds);
                let run = run_past_first(&params, f.max_s, thresholds, backend, &goes_on)?;
                let share =
                    run.beyond_instance_steps as f64 / run.cost.instance_steps.max(1) as f64;
                cost = HorizonCost {
                    rounds: 1,
                    runs: params.len(),
                    instance_steps: run.cost.instance_steps - run.beyond_instance_steps,
                };
                let went_on = run.extended.iter().filter(|e| e.is_some()).count();
                continued = Some((
                    run.extended,
                    ContinuedCost {
                        runs: went_on,
                        instance_steps: run.beyond_instance_steps,
                        seconds: t0.elapsed().as_secs_f64() * share,
                    },
                ));
                ChunkRecords {
                    records: run.first,
                    horizons: None,
                }
            }
            (None, None) => {
                let (ran, c) = instances.run_points(&params, thresholds, backend)?;
                cost = c;
                let horizons = instances
                    .horizon()
                    .map(|_| ran.iter().map(|(_, h)| h.expect("a horizon")).collect());
                ChunkRecords {
                    records: ran.into_iter().map(|(r, _)| r).collect(),
                    horizons,
                }
            }
        };
        // Each record is of its own horizon: the classifier reads it from `t_end`.
        if let Some(hs) = &horizons {
            for (p, &(t_end, _)) in params.iter_mut().zip(hs) {
                p.t_end = t_end;
            }
        }
        let predicates: Vec<Predicates> = records
            .iter()
            .zip(&params)
            .map(|(r, p)| predicates(r, p, thresholds))
            .collect();
        sink(Chunk {
            start,
            indices: None,
            params: &params,
            records: &records,
            predicates: &predicates,
            horizons: horizons.as_deref(),
            cost,
            continued: continued.as_ref().map(|(ext, c)| (ext.as_slice(), *c)),
        })?;
        start = end;
    }
    Ok(())
}

/// Runs every grid point of `sweep`.
pub fn run_sweep(
    sweep: &Sweep,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<SweepOutcome, RunError> {
    run_sweep_resuming(
        sweep,
        SWEEP_CHUNK,
        thresholds,
        backend,
        |_, _| Ok(None),
        sink,
    )
}

/// As [`run_sweep`] in chunks of `chunk`, taking the chunks `journaled` has from it instead of
/// running them (`fre sweep --resume`).
pub fn run_sweep_resuming(
    sweep: &Sweep,
    chunk: usize,
    thresholds: &RegimeThresholds,
    backend: &Backend,
    journaled: impl Journaled,
    mut sink: impl FnMut(Chunk<'_>) -> anyhow::Result<()>,
) -> Result<SweepOutcome, RunError> {
    let t0 = Instant::now();
    let mut outcome = OutcomeBuilder::new(sweep, thresholds);
    run_chunks(
        sweep,
        0..sweep.len(),
        chunk,
        thresholds,
        backend,
        PastFirst::of(sweep),
        journaled,
        |c| {
            outcome.push(&c);
            sink(c)
        },
    )?;
    Ok(outcome.finish(t0.elapsed().as_secs_f64()))
}
