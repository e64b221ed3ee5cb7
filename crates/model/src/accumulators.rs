//! The running sums and extremes of a run, as one table: each row a name and how it combines
//! over the steps. From the table come the CPU's [`Accumulators`] and their initial values, the
//! backend-independent [`Accumulated`] values the record is made of, the GPU's `GpuAccum` with
//! its `initial` and `totals` (`gpu::layout`), and the WGSL `struct Accum` with its fold
//! (`gpu::layout::wgsl_prelude`). The Rust step (`model::engine::step`) and the WGSL step
//! (`crates/gpu/src/engine.wgsl`) are the only other places that name a row: the two implementations
//! of the contract. A new sum is a row here, a line in each step, and its use in the record.
//!
//! Kinds:
//! - `sum`: a compensated running sum (CPU: Kahan; GPU: block partials), starts at 0;
//! - `windows`: three sums, one per record window ([0, T/4), [T/4, 5T/8), [5T/8, T]);
//! - `per_chamber`: one sum per chamber (entries 0..N are used);
//! - `min(init)`, `max(init)`: running extremes starting at `infinity`, `neg_infinity`, `zero`
//!   or the initial state's `start(field)`;
//! - `first(zero)`: a value the step sets once;
//! - `count`: a per-lane count of steps (or chamber-steps) where a condition held;
//! - `steps`: a count of steps every lane shares.

use super::lanes::Lanes;
use super::params::MAX_CHAMBERS;
use super::real::Real;
use super::state::State;

/// Calls `$callback!` with the accumulator table. The one definition of the rows: each backend
/// expands it into its own structs with its own callback.
#[macro_export]
#[doc(hidden)]
macro_rules! with_accumulator_table {
    ($callback:ident) => {
        $callback! {
            e_th: sum;
            e_em: sum;
            e_fr: sum;
            e_load: sum;
            e_th_window: windows;
            e_em_window: windows;
            e_coil: per_chamber;
            /// Heat ledger, J: what the source delivered, what the walls lost to ambient and to
            /// the injected water.
            heat_input: sum;
            heat_cool: sum;
            heat_inj: sum;
            /// Steps of the final quarter [3T/4, T] so far.
            fq_steps: steps;
            fq_speed_err_sq: sum;
            fq_omega_sum: sum;
            /// Σ j·ω_j over the final quarter, j counted from its first step: with Σω it gives
            /// the least-squares slope of ω(t), which tells a drift from an oscillation.
            fq_omega_moment: sum;
            fq_omega_min: min(infinity);
            fq_omega_max: max(neg_infinity);
            fq_wall_sum: sum;
            fq_wall_min: min(infinity);
            fq_in_arc: count;
            fq_dark: count;
            fq_em_saturated: count;
            fq_tau_th_sum: sum;
            fq_tau_th_min: min(infinity);
            fq_tau_th_max: max(neg_infinity);
            /// E_load and E_th + E_EM over the final quarter, J, and ω at its first step: with
            /// the end-state ω they give the settled efficiency net of the flywheel's energy
            /// change.
            fq_e_load: sum;
            fq_e_input: sum;
            fq_omega_start: first(zero);
            /// max |ω − ω_target| over the start-of-step speeds of [5T/8, T] (the record adds
            /// the end state): the measure of the 10.1 claim "within 0.4 rad/s after 5 s".
            late_speed_dev_max: max(zero);
            /// Over the whole run.
            omega_peak: max(start(omega));
            t_core_min: min(start(t_core));
            /// Steps on which ω' = max(0, ·) clipped: the only steps where the work–energy
            /// balance does not hold to rounding.
            omega_clamp_steps: count;
            /// Steps on which the integrator was held (MODEL.md step 12's anti-windup).
            integrator_held: count;
        }
    };
}
pub use crate::with_accumulator_table;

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

/// The table's kinds as types, named as the table writes them, so that each backend's struct
/// takes its field types from them (`<kind::sum as CpuRow<V>>::Cpu`).
#[allow(non_camel_case_types)]
pub mod kind {
    pub struct sum;
    pub struct windows;
    pub struct per_chamber;
    pub struct min;
    pub struct max;
    pub struct first;
    pub struct count;
    pub struct steps;
}

/// A kind's backend-independent value (in f64, or an integer count).
pub trait RowKind {
    const KIND: Kind;
    type Accumulated: Clone + std::fmt::Debug + Default + PartialEq;
}

/// A kind's CPU type for lanes `V`.
pub trait CpuRow<V: Lanes>: RowKind {
    type Cpu: Clone + Copy + std::fmt::Debug;
}

macro_rules! kinds {
    ($($kind:ident $variant:ident: $accumulated:ty, $cpu:ty;)*) => {$(
        impl RowKind for kind::$kind {
            const KIND: Kind = Kind::$variant;
            type Accumulated = $accumulated;
        }
        impl<V: Lanes> CpuRow<V> for kind::$kind {
            type Cpu = $cpu;
        }
    )*};
}

kinds! {
    sum Sum: f64, CompensatedSum<V>;
    windows Windows: [f64; WINDOWS], [CompensatedSum<V>; WINDOWS];
    per_chamber PerChamber: Vec<f64>, [CompensatedSum<V>; MAX_CHAMBERS];
    min Min: f64, V;
    max Max: f64, V;
    first First: f64, V;
    count Count: u64, V::Count;
    steps Steps: u32, u32;
}

/// A value row's initial value: `infinity`, `neg_infinity`, `zero` or `start(field)`, the
/// initial state's `field` (the same name in the CPU's `State` and the GPU's `GpuState`).
#[macro_export]
#[doc(hidden)]
macro_rules! initial_value {
    ($state:ident, $lit:expr, (infinity)) => {
        $lit(f64::INFINITY)
    };
    ($state:ident, $lit:expr, (neg_infinity)) => {
        $lit(f64::NEG_INFINITY)
    };
    ($state:ident, $lit:expr, (zero)) => {
        $lit(0.0)
    };
    ($state:ident, $lit:expr, (start($field:ident))) => {
        $state.$field
    };
}
pub use crate::initial_value;

macro_rules! cpu_accumulators {
    ($($(#[$meta:meta])* $name:ident: $kind:ident $(($($init:tt)*))?;)*) => {
        /// Every row of the table, in declaration order.
        pub const ACCUMULATORS: &[AccumulatorRow] = &[$(AccumulatorRow {
            name: stringify!($name),
            kind: <kind::$kind as RowKind>::KIND,
        }),*];

        /// Running sums and extremes of the instances of one vector, from which the summary
        /// records are made.
        #[derive(Clone, Debug)]
        pub struct Accumulators<V: Lanes> {
            $($(#[$meta])* pub $name: <kind::$kind as CpuRow<V>>::Cpu,)*
        }

        impl<V: Lanes> Accumulators<V> {
            /// The sums and extremes before the first step of the lanes of `state`.
            pub fn new(state: &State<V>) -> Self {
                Accumulators {
                    $($name: cpu_accumulators!(@init state, $kind $(($($init)*))?),)*
                }
            }

            /// Lane `lane`'s values, widened to f64; per-chamber rows keep `n_chambers` entries.
            pub fn lane(&self, lane: usize, n_chambers: usize) -> Accumulated {
                let sum = |v: &CompensatedSum<V>| v.value().lane(lane).wide();
                let value = |v: V| v.lane(lane).wide();
                let count = |v: V::Count| V::count_lane(v, lane);
                Accumulated {
                    $($name: cpu_accumulators!(
                        @lane self.$name, sum, value, count, n_chambers, $kind $(($($init)*))?
                    ),)*
                }
            }
        }

        /// One instance's accumulated values at the end of its run, in f64: what every backend
        /// hands to `SummaryRecord::from_totals` (through `RunTotals`).
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Accumulated {
            $($(#[$meta])* pub $name: <kind::$kind as RowKind>::Accumulated,)*
        }

        impl Accumulated {
            /// A copy with row `name` moved by one unit in every entry (`None`: no such row):
            /// for the test that every row reaches the record.
            pub fn nudged(&self, name: &str) -> Option<Self> {
                let mut out = self.clone();
                match name {
                    $(stringify!($name) => Nudge::nudge(&mut out.$name),)*
                    _ => return None,
                }
                Some(out)
            }
        }
    };
    (@init $state:ident, sum) => { CompensatedSum::default() };
    (@init $state:ident, windows) => { [CompensatedSum::default(); WINDOWS] };
    (@init $state:ident, per_chamber) => { [CompensatedSum::default(); MAX_CHAMBERS] };
    (@init $state:ident, count) => { Default::default() };
    (@init $state:ident, steps) => { 0 };
    (@init $state:ident, $other:ident $init:tt) => { initial_value!($state, V::lit, $init) };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, sum) => { $sum(&$e) };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, windows) => {
        $e.each_ref().map($sum)
    };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, per_chamber) => {
        $e[..$n].iter().map($sum).collect()
    };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, count) => { $count($e) };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, steps) => { $e };
    (@lane $e:expr, $sum:ident, $value:ident, $count:ident, $n:ident, $other:ident $init:tt) => {
        $value($e)
    };
}

with_accumulator_table!(cpu_accumulators);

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
        let a = Accumulators::new(&s).lane(0, p.n_chambers as usize);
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
