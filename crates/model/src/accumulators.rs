//! The running sums and extremes of a run, as one table: [`Accumulators`], one field per row
//! with its kind as an attribute, generic over how a backend holds each kind ([`Holding`]). The
//! CPU holds the rows in lanes ([`InLanes`]), the GPU in f32 (`gpu::layout::OnGpu`, whose
//! `GpuAccum` and the WGSL `struct Accum` with its fold come from the same rows), and every
//! backend hands the record the rows widened to f64 ([`Accumulated`]). The Rust step
//! (`model::engine::step`) and the WGSL step (`shaders/engine.wgsl`) are the only other
//! places that name a row: the two implementations of the contract. A new sum is a field here, a
//! line in each step, and its use in the record.
//!
//! Kinds (`#[acc(…)]`):
//! - `sum`: a compensated running sum (CPU: Kahan; GPU: block partials), starts at 0;
//! - `windows`: three sums, one per record window ([0, T/4), [T/4, 5T/8), [5T/8, T]);
//! - `per_chamber`: one sum per chamber (entries 0..N are used);
//! - `min`, `max`: running extremes starting at `init` ([`Initial`]: ±infinity, zero, or the
//!   initial state's ω or core temperature);
//! - `first`: a value the step sets once;
//! - `count`: a per-lane count of steps (or chamber-steps) where a condition held;
//! - `steps`: a count of steps every lane shares.

use fre_derive::AccumulatorTable;

use super::lanes::{gather_lanes, Lanes};
use super::params::MAX_CHAMBERS;
use super::real::Real;
use super::state::State;

/// Running sums and extremes of a run, one field per row of the table, held as `R` holds each
/// kind: in lanes on the CPU ([`InLanes`]), in f32 on the GPU (`gpu::layout::OnGpu`), widened
/// to f64 at the end of a run ([`Accumulated`]). `#[derive(AccumulatorTable)]` gives the rows
/// ([`ACCUMULATORS`]), the initial value ([`Start`]) and the conversion from one holding to
/// another ([`Convert`]).
///
/// `repr(C)`: the GPU holding is a run of 4-byte words that the shader reads as `struct Accum`.
#[derive(Clone, Copy, Debug, Default, PartialEq, AccumulatorTable)]
#[repr(C)]
pub struct Accumulators<R: Holding> {
    #[acc(sum)]
    pub e_th: R::Sum,
    #[acc(sum)]
    pub e_em: R::Sum,
    #[acc(sum)]
    pub e_fr: R::Sum,
    #[acc(sum)]
    pub e_load: R::Sum,
    #[acc(windows)]
    pub e_th_window: R::Windows,
    #[acc(windows)]
    pub e_em_window: R::Windows,
    #[acc(per_chamber)]
    pub e_coil: R::PerChamber,
    /// Heat ledger, J: what the source delivered, what the walls lost to ambient and to
    /// the injected water.
    #[acc(sum)]
    pub heat_input: R::Sum,
    #[acc(sum)]
    pub heat_cool: R::Sum,
    #[acc(sum)]
    pub heat_inj: R::Sum,
    /// Steps of the final quarter [3T/4, T] so far.
    #[acc(steps)]
    pub fq_steps: R::Steps,
    #[acc(sum)]
    pub fq_speed_err_sq: R::Sum,
    #[acc(sum)]
    pub fq_omega_sum: R::Sum,
    /// Σ j·ω_j over the final quarter, j counted from its first step: with Σω it gives
    /// the least-squares slope of ω(t), which tells a drift from an oscillation.
    #[acc(sum)]
    pub fq_omega_moment: R::Sum,
    #[acc(min, init = Infinity)]
    pub fq_omega_min: R::Value,
    #[acc(max, init = NegInfinity)]
    pub fq_omega_max: R::Value,
    #[acc(sum)]
    pub fq_wall_sum: R::Sum,
    #[acc(min, init = Infinity)]
    pub fq_wall_min: R::Value,
    #[acc(count)]
    pub fq_in_arc: R::Count,
    #[acc(count)]
    pub fq_dark: R::Count,
    #[acc(count)]
    pub fq_em_saturated: R::Count,
    #[acc(sum)]
    pub fq_tau_th_sum: R::Sum,
    #[acc(min, init = Infinity)]
    pub fq_tau_th_min: R::Value,
    #[acc(max, init = NegInfinity)]
    pub fq_tau_th_max: R::Value,
    /// E_load and E_th + E_EM over the final quarter, J, and ω at its first step: with
    /// the end-state ω they give the settled efficiency net of the flywheel's energy
    /// change.
    #[acc(sum)]
    pub fq_e_load: R::Sum,
    #[acc(sum)]
    pub fq_e_input: R::Sum,
    #[acc(first, init = Zero)]
    pub fq_omega_start: R::Value,
    /// max |ω − ω_target| over the start-of-step speeds of [5T/8, T] (the record adds
    /// the end state): the measure of the 10.1 claim "within 0.4 rad/s after 5 s".
    #[acc(max, init = Zero)]
    pub late_speed_dev_max: R::Value,
    /// Over the whole run.
    #[acc(max, init = Omega)]
    pub omega_peak: R::Value,
    #[acc(min, init = TCore)]
    pub t_core_min: R::Value,
    /// Steps on which ω' = max(0, ·) clipped: the only steps where the work–energy
    /// balance does not hold to rounding.
    #[acc(count)]
    pub omega_clamp_steps: R::Count,
    /// Steps on which the integrator was held (MODEL.md step 12's anti-windup).
    #[acc(count)]
    pub integrator_held: R::Count,
}

/// How a row of the table combines over the steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Sum,
    Windows,
    PerChamber,
    Min,
    Max,
    First,
    Count,
    Steps,
}

impl Kind {
    /// Whether the row is a compensated sum (one or several).
    pub fn is_sum(self) -> bool {
        matches!(self, Kind::Sum | Kind::Windows | Kind::PerChamber)
    }
}

/// One row of the table, for the generated WGSL and the tests.
#[derive(Clone, Copy, Debug)]
pub struct AccumulatorRow {
    pub name: &'static str,
    pub kind: Kind,
}

/// The number of record windows of `windows` rows.
pub const WINDOWS: usize = 3;

/// Every row of the table, in declaration order.
pub const ACCUMULATORS: &[AccumulatorRow] = Accumulated::ROWS;

/// How a backend holds each kind of row (what `Accumulators<R>`'s fields are).
pub trait Holding {
    /// A compensated running sum.
    type Sum;
    /// One sum per record window.
    type Windows;
    /// One sum per chamber.
    type PerChamber;
    /// A running minimum or maximum, or a value set once.
    type Value;
    /// A per-instance count of steps.
    type Count;
    /// A count of steps every instance of the holding shares.
    type Steps;
}

/// Where a value row (`min`, `max`, `first`) starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Infinity,
    NegInfinity,
    Zero,
    /// The initial state's ω.
    Omega,
    /// The initial state's core temperature.
    TCore,
}

/// A holding a run starts in: each kind's value before the first step of `State`.
pub trait Start: Holding {
    /// The state the initial values read (`Initial::Omega`, `Initial::TCore`).
    type State;
    fn sum() -> Self::Sum;
    fn windows() -> Self::Windows;
    fn per_chamber() -> Self::PerChamber;
    fn value(state: &Self::State, init: Initial) -> Self::Value;
    fn count() -> Self::Count;
    fn steps() -> Self::Steps;
}

/// Takes each kind of row from holding `F` to holding `T` (`Accumulators::convert`).
pub trait Convert<F: Holding, T: Holding> {
    fn sum(&self, x: &F::Sum) -> T::Sum;
    fn windows(&self, x: &F::Windows) -> T::Windows;
    fn per_chamber(&self, x: &F::PerChamber) -> T::PerChamber;
    fn value(&self, x: &F::Value) -> T::Value;
    fn count(&self, x: &F::Count) -> T::Count;
    fn steps(&self, x: &F::Steps) -> T::Steps;
}

/// Builds each kind of row of holding `T` from the same row of several tables of holding `F`
/// (`Accumulators::gather`).
pub trait Gather<F: Holding, T: Holding> {
    fn sum(&self, xs: &[&F::Sum]) -> T::Sum;
    fn windows(&self, xs: &[&F::Windows]) -> T::Windows;
    fn per_chamber(&self, xs: &[&F::PerChamber]) -> T::PerChamber;
    fn value(&self, xs: &[&F::Value]) -> T::Value;
    fn count(&self, xs: &[&F::Count]) -> T::Count;
    fn steps(&self, xs: &[&F::Steps]) -> T::Steps;
}

/// CPU lanes moved between vectors: lane `j` of the new vector is lane `lanes[j]` of the `j`-th
/// table gathered (one entry per lane of the new vector), every value exact (a compensated
/// sum's carry too). The step count every lane shares must agree.
pub struct FromLanes<'a> {
    pub lanes: &'a [usize],
}

impl FromLanes<'_> {
    fn each<V: Lanes>(&self, xs: &[&V]) -> V {
        gather_lanes(xs, self.lanes)
    }

    fn sums<V: Lanes>(&self, xs: &[&CompensatedSum<V>]) -> CompensatedSum<V> {
        CompensatedSum {
            sum: self.each(&xs.iter().map(|x| &x.sum).collect::<Vec<_>>()),
            carry: self.each(&xs.iter().map(|x| &x.carry).collect::<Vec<_>>()),
        }
    }
}

impl<V: Lanes> Gather<InLanes<V>, InLanes<V>> for FromLanes<'_> {
    fn sum(&self, xs: &[&CompensatedSum<V>]) -> CompensatedSum<V> {
        self.sums(xs)
    }
    fn windows(&self, xs: &[&[CompensatedSum<V>; WINDOWS]]) -> [CompensatedSum<V>; WINDOWS] {
        std::array::from_fn(|w| self.sums(&xs.iter().map(|x| &x[w]).collect::<Vec<_>>()))
    }
    fn per_chamber(
        &self,
        xs: &[&[CompensatedSum<V>; MAX_CHAMBERS]],
    ) -> [CompensatedSum<V>; MAX_CHAMBERS] {
        std::array::from_fn(|i| self.sums(&xs.iter().map(|x| &x[i]).collect::<Vec<_>>()))
    }
    fn value(&self, xs: &[&V]) -> V {
        self.each(xs)
    }
    fn count(&self, xs: &[&V::Count]) -> V::Count {
        let counts: Vec<u64> = xs
            .iter()
            .zip(self.lanes)
            .map(|(x, &l)| V::count_lane(**x, l))
            .collect();
        V::counts_from(&counts)
    }
    fn steps(&self, xs: &[&u32]) -> u32 {
        assert!(xs.iter().all(|x| x == &xs[0]), "lanes moved at one step");
        *xs[0]
    }
}

/// One instance's values at the end of its run, in f64 (or an integer count): what every
/// backend hands to `SummaryRecord::from_totals` (through `RunTotals`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wide;

impl Holding for Wide {
    type Sum = f64;
    type Windows = [f64; WINDOWS];
    type PerChamber = Vec<f64>;
    type Value = f64;
    type Count = u64;
    type Steps = u32;
}

/// The rows widened to f64: one instance's end-of-run values.
pub type Accumulated = Accumulators<Wide>;

/// The CPU's holding: the instances of one vector `V`, one per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InLanes<V>(std::marker::PhantomData<V>);

impl<V: Lanes> Holding for InLanes<V> {
    type Sum = CompensatedSum<V>;
    type Windows = [CompensatedSum<V>; WINDOWS];
    type PerChamber = [CompensatedSum<V>; MAX_CHAMBERS];
    type Value = V;
    type Count = V::Count;
    type Steps = u32;
}

impl<V: Lanes> Start for InLanes<V> {
    type State = State<V>;
    fn sum() -> Self::Sum {
        CompensatedSum::default()
    }
    fn windows() -> Self::Windows {
        [CompensatedSum::default(); WINDOWS]
    }
    fn per_chamber() -> Self::PerChamber {
        [CompensatedSum::default(); MAX_CHAMBERS]
    }
    fn value(state: &State<V>, init: Initial) -> V {
        match init {
            Initial::Infinity => V::lit(f64::INFINITY),
            Initial::NegInfinity => V::lit(f64::NEG_INFINITY),
            Initial::Zero => V::lit(0.0),
            Initial::Omega => state.omega,
            Initial::TCore => state.t_core,
        }
    }
    fn count() -> V::Count {
        Default::default()
    }
    fn steps() -> u32 {
        0
    }
}

/// Lane `lane` of a CPU vector, widened; per-chamber rows keep `n_chambers` entries.
struct Lane {
    lane: usize,
    n_chambers: usize,
}

impl<V: Lanes> Convert<InLanes<V>, Wide> for Lane {
    fn sum(&self, x: &CompensatedSum<V>) -> f64 {
        x.value().lane(self.lane).wide()
    }
    fn windows(&self, x: &[CompensatedSum<V>; WINDOWS]) -> [f64; WINDOWS] {
        x.each_ref().map(|s| self.sum(s))
    }
    fn per_chamber(&self, x: &[CompensatedSum<V>; MAX_CHAMBERS]) -> Vec<f64> {
        x[..self.n_chambers].iter().map(|s| self.sum(s)).collect()
    }
    fn value(&self, x: &V) -> f64 {
        x.lane(self.lane).wide()
    }
    fn count(&self, x: &V::Count) -> u64 {
        V::count_lane(*x, self.lane)
    }
    fn steps(&self, x: &u32) -> u32 {
        *x
    }
}

impl<V: Lanes> Accumulators<InLanes<V>> {
    /// Lane `lane`'s values, widened to f64; per-chamber rows keep `n_chambers` entries.
    pub fn lane(&self, lane: usize, n_chambers: usize) -> Accumulated {
        self.convert(&Lane { lane, n_chambers })
    }
}

/// Moves a value by one unit in every entry (`Accumulated::nudged`).
pub trait Nudge {
    fn nudge(&mut self);
}

impl Nudge for f64 {
    fn nudge(&mut self) {
        *self += 1.0;
    }
}

impl Nudge for u64 {
    fn nudge(&mut self) {
        *self += 1;
    }
}

impl Nudge for u32 {
    fn nudge(&mut self) {
        *self += 1;
    }
}

impl<const N: usize> Nudge for [f64; N] {
    fn nudge(&mut self) {
        self.iter_mut().for_each(Nudge::nudge);
    }
}

impl Nudge for Vec<f64> {
    fn nudge(&mut self) {
        self.iter_mut().for_each(Nudge::nudge);
    }
}

/// A compensated (Kahan) running sum per lane.
///
/// Energies and window statistics add 10^4..10^6 small increments to a large total; in f32 a
/// plain sum loses about log2(steps) bits. The compensation keeps the f32 totals within a few
/// ulps of the exact sum. Kahan's form (four operations, no branch) suffices because each
/// increment is small next to the running total.
#[derive(Clone, Copy, Debug, Default)]
pub struct CompensatedSum<V> {
    sum: V,
    carry: V,
}

impl<V: Lanes> CompensatedSum<V> {
    #[inline(always)]
    pub fn add(&mut self, x: V) {
        let y = x - self.carry;
        let t = self.sum + y;
        self.carry = (t - self.sum) - y;
        self.sum = t;
    }

    #[inline(always)]
    pub fn value(&self) -> V {
        self.sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::HasLanes;

    #[test]
    fn every_row_starts_where_its_kind_says() {
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let s = State::<<f64 as HasLanes>::Vector>::initial(std::slice::from_ref(&p));
        let a = Accumulators::<InLanes<_>>::initial(&s).lane(0, p.n_chambers as usize);
        assert_eq!(a.e_th, 0.0);
        assert_eq!(a.e_th_window, [0.0; WINDOWS]);
        assert_eq!(a.e_coil, vec![0.0; p.n_chambers as usize]);
        assert_eq!(a.fq_omega_min, f64::INFINITY);
        assert_eq!(a.fq_omega_max, f64::NEG_INFINITY);
        assert_eq!(a.late_speed_dev_max, 0.0);
        assert_eq!(a.omega_peak, p.omega0);
        assert_eq!(a.t_core_min, p.t_core_initial());
        assert_eq!((a.fq_steps, a.fq_in_arc, a.omega_clamp_steps), (0, 0, 0));
    }

    /// Every row reaches the record: moving it moves some column of `records.csv`.
    #[test]
    fn every_row_reaches_a_column_of_the_record() {
        use crate::record::COLUMNS;
        use crate::record::{RunTotals, SummaryRecord};
        use crate::Precision;
        let p = crate::Scenario::builtin_baseline(&[]).unwrap().params;
        let n = p.n_chambers as usize;
        // Every row non-zero, so that a ratio's numerator and denominator both count.
        let mut acc = Accumulated {
            e_coil: vec![0.0; n],
            ..Accumulated::default()
        };
        for row in ACCUMULATORS {
            acc = acc.nudged(row.name).unwrap();
            acc = acc.nudged(row.name).unwrap();
        }
        let totals = |acc: &Accumulated| RunTotals {
            steps_run: p.n_steps(),
            failed_at: None,
            acc: acc.clone(),
            omega: p.omega_target,
            t_core: p.t_core_initial(),
            t_wall: vec![p.t_wall_initial(); n],
            integral: 0.0,
        };
        let columns = |acc: &Accumulated| {
            let r = SummaryRecord::from_totals(&p, Precision::F64, &totals(acc));
            COLUMNS.iter().map(|c| (c.value)(&r)).collect::<Vec<f64>>()
        };
        let before = columns(&acc);
        for row in ACCUMULATORS {
            let after = columns(&acc.nudged(row.name).unwrap());
            assert!(
                before.iter().zip(&after).any(|(a, b)| a != b),
                "{}: no column of the record moves with it",
                row.name
            );
        }
        assert!(acc.nudged("no_such_row").is_none());
    }

    #[test]
    fn the_table_names_each_row_once() {
        let names: std::collections::BTreeSet<&str> = ACCUMULATORS.iter().map(|r| r.name).collect();
        assert_eq!(names.len(), ACCUMULATORS.len());
        let kind = |n: &str| ACCUMULATORS.iter().find(|r| r.name == n).unwrap().kind;
        assert_eq!(kind("e_coil"), Kind::PerChamber);
        assert_eq!(kind("omega_peak"), Kind::Max);
        assert_eq!(kind("fq_steps"), Kind::Steps);
        assert!(kind("e_em_window").is_sum() && !kind("fq_dark").is_sum());
    }
}
