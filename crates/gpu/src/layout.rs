//! The structs that cross to the shader, as `#[repr(C)]` + `bytemuck::Pod` structs, and the
//! WGSL declarations of the same structs and constants, generated from them
//! ([`wgsl_prelude`], prepended to `shaders/engine.wgsl`, which holds the step alone). Each
//! struct is written once, here, a plain `#[repr(C)]` struct whose `#[derive(GpuStruct)]` gives its
//! WGSL members and their offsets; the coefficients come from
//! `model::coefficients` and the sums from `model::accumulators`' table.
//!
//! All members are 4-byte scalars (f32/u32) or arrays and structs of them, so a struct is a run
//! of 4-byte words, its WGSL layout (alignment 4, no implicit padding) equals `repr(C)`, and a
//! test (`tests/gpu/gpu_layout.rs`) reflects the compiled shader with naga and checks every size
//! and field offset against the Rust structs.
//!
//! In storage the instances are laid out as a structure of arrays ([`to_soa`]): word w of
//! instance i at w·stride + i, so that neighbouring invocations read neighbouring words at the
//! dispatch boundaries. The shader's `load_*`/`store_*` functions between that layout and its
//! private structs are generated here too ([`wgsl_soa_accessors`]). The kernel is compiled per
//! chamber count N ([`wgsl_prelude`]`(n, ..)`): `N_CHAMBERS` is a constant, and the per-chamber
//! arrays of the private structs (the arrays of `MAX_CHAMBERS` entries in Rust) have N entries,
//! so a kernel for six chambers keeps six walls in registers, not 32.

use bytemuck::{Pod, Zeroable};

use fre_derive::GpuStruct;
use fre_model::accumulators::{
    Accumulated, Accumulators, Convert, Holding, Initial, Kind, Start, Wide, ACCUMULATORS, WINDOWS,
};
use fre_model::coefficients::{
    Coefficients, Switches, Windows, COEFFICIENT_COUNT, COEFFICIENT_NAMES,
};
use fre_model::continuation::restart_windows;
use fre_model::params::{Params, MAX_CHAMBERS};
use fre_model::record::RunTotals;

/// A WGSL type a Rust GPU field maps to.
pub trait WgslType {
    /// The type as WGSL writes it.
    fn wgsl() -> String;
}

impl WgslType for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}

impl WgslType for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

impl<T: WgslType, const N: usize> WgslType for [T; N] {
    fn wgsl() -> String {
        format!("array<{}, {N}>", T::wgsl())
    }
}

/// One member of a GPU struct as WGSL sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GpuField {
    pub name: String,
    pub wgsl_type: String,
    /// Byte offset in the Rust struct.
    pub offset: usize,
}

/// A struct shared with the shader.
pub trait GpuStruct: Pod {
    /// Its name in WGSL.
    const WGSL_NAME: &'static str;
    /// Its members in order, flattened where a Rust array stands for named WGSL members.
    fn fields() -> Vec<GpuField>;

    /// The WGSL declaration, its per-chamber arrays sized `N_CHAMBERS`.
    fn wgsl_declaration() -> String {
        let mut out = format!("struct {} {{\n", Self::WGSL_NAME);
        for f in Self::fields() {
            out.push_str(&format!(
                "    {}: {},\n",
                f.name,
                per_chamber_sized(&f.wgsl_type)
            ));
        }
        out.push_str("}\n");
        out
    }

    /// Words (4 bytes) per instance.
    fn words() -> usize {
        std::mem::size_of::<Self>() / 4
    }
}

/// `wgsl_type` with its arrays of `MAX_CHAMBERS` entries (the per-chamber ones) sized by the
/// kernel's constant `N_CHAMBERS`.
fn per_chamber_sized(wgsl_type: &str) -> String {
    wgsl_type.replace(&format!(", {MAX_CHAMBERS}>"), ", N_CHAMBERS>")
}

/// `flags` bit: injection = "per_event".
pub const FLAG_PER_EVENT: u32 = 1;
/// `flags` bit: distribution = "slope".
pub const FLAG_SLOPE: u32 = 2;
/// `flags` bit: a per-coil cap is set.
pub const FLAG_COIL_CAP: u32 = 4;
/// `flags` bit: the governor has integral action (ki > 0).
pub const FLAG_INTEGRAL: u32 = 8;

/// `GpuState::status`: still integrating.
pub const STATUS_RUNNING: u32 = 0;
/// `GpuState::status`: reached the horizon.
pub const STATUS_DONE: u32 = 1;
/// `GpuState::status`: stopped at `failed_step`, where the state went non-finite.
pub const STATUS_NON_FINITE: u32 = 2;

// The flag bits are distinct bits, the statuses distinct values.
const _: () = assert!(
    FLAG_PER_EVENT.is_power_of_two()
        && FLAG_SLOPE.is_power_of_two()
        && FLAG_COIL_CAP.is_power_of_two()
        && FLAG_INTEGRAL.is_power_of_two()
        && (FLAG_PER_EVENT | FLAG_SLOPE | FLAG_COIL_CAP | FLAG_INTEGRAL).count_ones() == 4
        && STATUS_RUNNING != STATUS_DONE
        && STATUS_DONE != STATUS_NON_FINITE
        && STATUS_RUNNING != STATUS_NON_FINITE
);

/// The constants the shader shares with the host: [`wgsl_prelude`] declares them for WGSL.
pub const SHARED_CONSTANTS: [(&str, u32); 11] = [
    ("MAX_CHAMBERS", MAX_CHAMBERS as u32),
    ("WINDOWS", WINDOWS as u32),
    ("MAX_LATER", MAX_LATER as u32),
    ("LATER_WINDOWS", LATER_WINDOWS as u32),
    ("FLAG_PER_EVENT", FLAG_PER_EVENT),
    ("FLAG_SLOPE", FLAG_SLOPE),
    ("FLAG_COIL_CAP", FLAG_COIL_CAP),
    ("FLAG_INTEGRAL", FLAG_INTEGRAL),
    ("STATUS_RUNNING", STATUS_RUNNING),
    ("STATUS_DONE", STATUS_DONE),
    ("STATUS_NON_FINITE", STATUS_NON_FINITE),
];

/// The u32 members of `GpuParams` after the coefficients (`flags` to `steps_per_sample`).
const PARAMS_INTEGER_WORDS: usize = 7;

/// Words of padding that round `GpuParams` up to a 16-byte multiple (1 to 4).
const PARAMS_PAD_WORDS: usize = 4 - (COEFFICIENT_COUNT + PARAMS_INTEGER_WORDS) % 4;

/// One instance's parameters: the same coefficients, rounded once from f64, as the CPU's
/// `LaneParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, GpuStruct)]
#[wgsl(name = "Params")]
pub struct GpuParams {
    /// The coefficients in `COEFFICIENT_NAMES` order, one named WGSL member each.
    #[wgsl(names = COEFFICIENT_NAMES)]
    pub k: [f32; COEFFICIENT_COUNT],
    pub flags: u32,
    pub n_chambers: u32,
    pub n_steps: u32,
    pub window1_start: u32,
    pub window2_start: u32,
    pub final_quarter_start: u32,
    /// n_s: the governor samples on steps k with k mod n_s = 0 (MODEL.md, `t_s`).
    pub steps_per_sample: u32,
    pub _pad: [u32; PARAMS_PAD_WORDS],
}

// PARAMS_INTEGER_WORDS counts the members between the coefficients and the padding.
const _: () = assert!(
    std::mem::size_of::<GpuParams>()
        == 4 * (COEFFICIENT_COUNT + PARAMS_INTEGER_WORDS + PARAMS_PAD_WORDS)
);

impl GpuParams {
    /// The coefficients of `p` cast to f32 (the CPU-f32 lanes round the same f64 values), the
    /// switches as flag bits.
    pub fn new(p: &Params) -> Self {
        let switches = Switches::of(p);
        let mut flags = 0;
        if switches.per_event_injection {
            flags |= FLAG_PER_EVENT;
        }
        if switches.slope_distribution {
            flags |= FLAG_SLOPE;
        }
        if switches.has_coil_cap {
            flags |= FLAG_COIL_CAP;
        }
        if switches.has_integral {
            flags |= FLAG_INTEGRAL;
        }
        let n = p.n_steps();
        let w = Windows::of(n);
        GpuParams {
            k: Coefficients::of(p).map(|x| x as f32).values(),
            flags,
            n_chambers: p.n_chambers,
            n_steps: n,
            window1_start: w.window1_start,
            window2_start: w.window2_start,
            final_quarter_start: w.final_quarter_start,
            steps_per_sample: p.steps_per_sample(),
            _pad: [0; PARAMS_PAD_WORDS],
        }
    }
}

/// One instance's state between dispatches.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, GpuStruct)]
#[wgsl(name = "State")]
pub struct GpuState {
    /// Index of the next step.
    pub step: u32,
    /// `STATUS_RUNNING`, `STATUS_DONE` or `STATUS_NON_FINITE`.
    pub status: u32,
    pub failed_step: u32,
    pub theta: f32,
    pub revolutions: f32,
    pub omega: f32,
    pub t_core: f32,
    /// τ_base at the previous sample step.
    pub tau_base_prev: f32,
    /// The derivative's memory from the previous sample step.
    pub deriv_prev: f32,
    /// The command u of the last sample step, held between samples (MODEL.md, `t_s`).
    pub command_held: f32,
    /// The governor's integral (MODEL.md step 12).
    pub integral: f32,
    pub t_wall: [f32; MAX_CHAMBERS],
    pub tau_th_prev: [f32; MAX_CHAMBERS],
}

impl GpuState {
    pub fn initial(p: &Params) -> Self {
        let mut t_wall = [0.0f32; MAX_CHAMBERS];
        t_wall[..p.n_chambers as usize].fill(p.t_wall_initial() as f32);
        GpuState {
            step: 0,
            status: STATUS_RUNNING,
            failed_step: 0,
            theta: 0.0,
            revolutions: 0.0,
            omega: p.omega0 as f32,
            t_core: p.t_core_initial() as f32,
            tau_base_prev: 0.0,
            deriv_prev: 0.0,
            command_held: 0.0,
            integral: 0.0,
            t_wall,
            tau_th_prev: [0.0; MAX_CHAMBERS],
        }
    }
}

/// A running sum as the total of completed blocks of steps plus the current block's partial
/// (see `sum_add` and `fold` in the shader for why not a compensated sum).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, GpuStruct)]
#[wgsl(name = "SplitSum")]
pub struct SplitSum {
    pub total: f32,
    pub partial: f32,
}

impl SplitSum {
    const ZERO: SplitSum = SplitSum {
        total: 0.0,
        partial: 0.0,
    };

    fn value(&self) -> f64 {
        self.total as f64 + self.partial as f64
    }
}

/// The GPU's holding of the accumulator rows: f32 extremes, u32 counts, sums as [`SplitSum`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OnGpu;

impl Holding for OnGpu {
    type Sum = SplitSum;
    type Windows = [SplitSum; WINDOWS];
    type PerChamber = [SplitSum; MAX_CHAMBERS];
    type Value = f32;
    type Count = u32;
    type Steps = u32;
}

impl Start for OnGpu {
    type State = GpuState;
    fn sum() -> SplitSum {
        SplitSum::ZERO
    }
    fn windows() -> [SplitSum; WINDOWS] {
        [SplitSum::ZERO; WINDOWS]
    }
    fn per_chamber() -> [SplitSum; MAX_CHAMBERS] {
        [SplitSum::ZERO; MAX_CHAMBERS]
    }
    fn value(state: &GpuState, init: Initial) -> f32 {
        match init {
            Initial::Infinity => f32::INFINITY,
            Initial::NegInfinity => f32::NEG_INFINITY,
            Initial::Zero => 0.0,
            Initial::Omega => state.omega,
            Initial::TCore => state.t_core,
        }
    }
    fn count() -> u32 {
        0
    }
    fn steps() -> u32 {
        0
    }
}

/// One instance's sums widened to f64; per-chamber rows keep `n_chambers` entries.
struct Widen {
    n_chambers: usize,
}

impl Convert<OnGpu, Wide> for Widen {
    fn sum(&self, x: &SplitSum) -> f64 {
        x.value()
    }
    fn windows(&self, x: &[SplitSum; WINDOWS]) -> [f64; WINDOWS] {
        x.each_ref().map(SplitSum::value)
    }
    fn per_chamber(&self, x: &[SplitSum; MAX_CHAMBERS]) -> Vec<f64> {
        x[..self.n_chambers].iter().map(SplitSum::value).collect()
    }
    fn value(&self, x: &f32) -> f64 {
        *x as f64
    }
    fn count(&self, x: &u32) -> u64 {
        *x as u64
    }
    fn steps(&self, x: &u32) -> u32 {
        *x
    }
}

/// Every sum folded, every other row as it is ([`GpuAccum::folded`]).
struct Fold;

impl Convert<OnGpu, OnGpu> for Fold {
    fn sum(&self, x: &SplitSum) -> SplitSum {
        x.folded()
    }
    fn windows(&self, x: &[SplitSum; WINDOWS]) -> [SplitSum; WINDOWS] {
        x.map(SplitSum::folded)
    }
    fn per_chamber(&self, x: &[SplitSum; MAX_CHAMBERS]) -> [SplitSum; MAX_CHAMBERS] {
        x.map(SplitSum::folded)
    }
    fn value(&self, x: &f32) -> f32 {
        *x
    }
    fn count(&self, x: &u32) -> u32 {
        *x
    }
    fn steps(&self, x: &u32) -> u32 {
        *x
    }
}

/// The WGSL type of a row of `kind` on the GPU (the type [`OnGpu`] holds it in).
fn wgsl_type_of(kind: Kind) -> String {
    match kind {
        Kind::Sum => <OnGpu as Holding>::Sum::wgsl(),
        Kind::Windows => <OnGpu as Holding>::Windows::wgsl(),
        Kind::PerChamber => <OnGpu as Holding>::PerChamber::wgsl(),
        Kind::Min | Kind::Max | Kind::First => <OnGpu as Holding>::Value::wgsl(),
        Kind::Count => <OnGpu as Holding>::Count::wgsl(),
        Kind::Steps => <OnGpu as Holding>::Steps::wgsl(),
    }
}

/// One instance's running sums and extremes: the accumulator table in the GPU's holding, the
/// shader's `struct Accum`.
#[repr(transparent)]
#[derive(Clone, Copy, Debug)]
pub struct GpuAccum(pub Accumulators<OnGpu>);

// Every type OnGpu holds a row in is a run of 4-byte words (alignment 4, size a multiple of 4),
// so the `repr(C)` table has no padding, and every bit pattern is a valid value.
const _: () = {
    use std::mem::{align_of, size_of};
    assert!(align_of::<SplitSum>() == 4 && size_of::<SplitSum>() == 8);
    assert!(align_of::<f32>() == 4 && align_of::<u32>() == 4);
    assert!(
        align_of::<Accumulators<OnGpu>>() == 4
            && size_of::<Accumulators<OnGpu>>().is_multiple_of(4)
    );
};
// SAFETY: see the assertions above: no padding, and all members (f32, u32, SplitSum and arrays
// of them) are Pod; the all-zero value is valid.
unsafe impl Zeroable for GpuAccum {}
// SAFETY: as for Zeroable; `repr(transparent)` over a `repr(C)` struct of Pod members.
unsafe impl Pod for GpuAccum {}

impl WgslType for GpuAccum {
    fn wgsl() -> String {
        "Accum".into()
    }
}

impl GpuStruct for GpuAccum {
    const WGSL_NAME: &'static str = "Accum";
    fn fields() -> Vec<GpuField> {
        let offsets = Accumulators::<OnGpu>::row_offsets();
        ACCUMULATORS
            .iter()
            .zip(offsets)
            .map(|(row, offset)| GpuField {
                name: row.name.into(),
                wgsl_type: wgsl_type_of(row.kind),
                offset,
            })
            .collect()
    }
}

impl GpuAccum {
    /// The sums and extremes before the first step from `state`.
    pub fn initial(state: &GpuState) -> Self {
        GpuAccum(Accumulators::initial(state))
    }

    /// One instance's values, widened to f64; per-chamber rows keep `n_chambers`.
    pub fn accumulated(&self, n_chambers: usize) -> Accumulated {
        self.0.convert(&Widen { n_chambers })
    }
}

impl GpuAccum {
    /// The totals of one instance, for `SummaryRecord::from_totals`.
    pub fn totals(&self, state: &GpuState, n_chambers: usize) -> RunTotals {
        let failed_at = (state.status == STATUS_NON_FINITE).then_some(state.failed_step);
        RunTotals::at_end(
            state.step,
            failed_at,
            self.accumulated(n_chambers),
            state.omega as f64,
            state.t_core as f64,
            state.t_wall[..n_chambers]
                .iter()
                .map(|&t| t as f64)
                .collect(),
            state.integral as f64,
        )
    }
}

/// The uniform of one dispatch: which steps and how many instances it covers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, GpuStruct)]
#[wgsl(name = "Dispatch")]
pub struct GpuDispatch {
    pub first_step: u32,
    pub step_count: u32,
    pub instance_count: u32,
    /// The later horizons whose first two energy windows this dispatch sums beside the
    /// running one's ([`GpuLater`]); 0 outside a continued run.
    pub later_count: u32,
}

/// The most horizons after the running one whose sums a continued run carries (a schedule
/// from 5 s to 80 s has four; a longer one is continued in segments of this many).
pub const MAX_LATER: usize = 7;

/// The windows of a later horizon summed from step 0 beside the running one's: [0, T/4) and
/// [T/4, 5T/8). Only these of a later horizon's windows begin before the running horizon
/// ends on a continuable schedule (`fre_model::continuation`).
pub const LATER_WINDOWS: usize = 2;

/// One instance's sums for the later horizons of a continued run, slot j the j-th horizon
/// after the running one: each slot's first step of [T/4, 5T/8) and its first two energy
/// windows, summed and folded exactly as a direct run to that horizon sums and folds them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, GpuStruct)]
#[wgsl(name = "Later")]
pub struct GpuLater {
    pub window1_start: [u32; MAX_LATER],
    pub e_th_window: [[SplitSum; LATER_WINDOWS]; MAX_LATER],
    pub e_em_window: [[SplitSum; LATER_WINDOWS]; MAX_LATER],
}

// A later slot's arrays must not be taken for per-chamber ones (`leaves`, `per_chamber_sized`).
const _: () = assert!(MAX_LATER != MAX_CHAMBERS && LATER_WINDOWS != MAX_CHAMBERS);

impl GpuLater {
    /// Slots for the horizons of `steps` (step counts, the first the next horizon), sums zero.
    pub fn initial(steps: &[u32]) -> Self {
        assert!(steps.len() <= MAX_LATER, "{} later horizons", steps.len());
        let mut later = GpuLater::zeroed();
        for (slot, &n) in later.window1_start.iter_mut().zip(steps) {
            *slot = Windows::of(n).window1_start;
        }
        later
    }

    /// The slots after the first, moved down one: what the run carries on past the next
    /// horizon.
    pub fn shifted(&self) -> Self {
        let mut next = GpuLater::zeroed();
        next.window1_start[..MAX_LATER - 1].copy_from_slice(&self.window1_start[1..]);
        next.e_th_window[..MAX_LATER - 1].copy_from_slice(&self.e_th_window[1..]);
        next.e_em_window[..MAX_LATER - 1].copy_from_slice(&self.e_em_window[1..]);
        next
    }
}

impl SplitSum {
    /// The sum with its block partial moved into the total, as the shader's `fold`.
    pub fn folded(self) -> SplitSum {
        SplitSum {
            total: self.total + self.partial,
            partial: 0.0,
        }
    }
}

impl GpuAccum {
    /// Every sum row folded, as the shader's `fold_all` does at the end of a run: the sums a
    /// run continued past this step has not folded, as a direct run ending here would hold
    /// them.
    pub fn folded(&self) -> GpuAccum {
        GpuAccum(self.0.convert(&Fold))
    }

    /// The sums of a continued run at the horizon it passes made those of its next horizon
    /// (`fre_model::continuation::restart_windows`), the next horizon's first two energy
    /// windows taken from slot 0 of `later`.
    pub fn restarted(&self, state: &GpuState, later: &GpuLater) -> GpuAccum {
        let start = GpuAccum::initial(state).0;
        let mut next = start;
        next.e_th_window[..LATER_WINDOWS].copy_from_slice(&later.e_th_window[0]);
        next.e_em_window[..LATER_WINDOWS].copy_from_slice(&later.e_em_window[0]);
        let mut acc = self.0;
        restart_windows(&mut acc, &start, &next);
        GpuAccum(acc)
    }
}

/// WGSL's `fold_all`: moves the block partial of every sum row of the accumulator table into
/// its total (the shader calls it at fixed steps, so that the batching of dispatches cannot
/// change a bit).
fn wgsl_fold_all() -> String {
    let mut out = String::from("fn fold_all(a: ptr<function, Accum>, n: u32) {\n");
    for row in ACCUMULATORS {
        let name = row.name;
        let line = match row.kind {
            Kind::Sum => format!("    (*a).{name} = fold((*a).{name});\n"),
            Kind::Windows => format!(
                "    for (var w = 0u; w < WINDOWS; w++) {{ (*a).{name}[w] = fold((*a).{name}[w]); }}\n"
            ),
            Kind::PerChamber => format!(
                "    for (var i = 0u; i < n; i++) {{ (*a).{name}[i] = fold((*a).{name}[i]); }}\n"
            ),
            Kind::Min | Kind::Max | Kind::First | Kind::Count | Kind::Steps => continue,
        };
        out.push_str(&line);
    }
    out.push_str("}\n");
    out
}

/// Everything the shader shares with the host, as WGSL, for the kernel of `n_chambers`
/// chambers and `workgroup_size` invocations per workgroup: [`SHARED_CONSTANTS`],
/// `N_CHAMBERS`, `WORKGROUP_SIZE`, the structs, the accumulators' fold and the structure-of-
/// arrays accessors. Prepended to `shaders/engine.wgsl`, which declares none of them.
pub fn wgsl_prelude(n_chambers: u32, workgroup_size: u32) -> String {
    let mut out = String::from("// Generated by fre (gpu::layout::wgsl_prelude).\n");
    for (name, value) in SHARED_CONSTANTS.into_iter().chain([
        ("N_CHAMBERS", n_chambers),
        ("WORKGROUP_SIZE", workgroup_size),
    ]) {
        out.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    for declaration in [
        GpuParams::wgsl_declaration(),
        GpuState::wgsl_declaration(),
        SplitSum::wgsl_declaration(),
        GpuAccum::wgsl_declaration(),
        GpuDispatch::wgsl_declaration(),
        GpuLater::wgsl_declaration(),
        wgsl_fold_all(),
        wgsl_soa_accessors::<GpuParams>("params", "params_words", n_chambers, false),
        wgsl_soa_accessors::<GpuState>("state", "state_words", n_chambers, true),
        wgsl_soa_accessors::<GpuAccum>("accum", "accum_words", n_chambers, true),
        wgsl_soa_accessors::<GpuLater>("later", "later_words", n_chambers, true),
    ] {
        out.push('\n');
        out.push_str(&declaration);
    }
    out.push_str("\n// End of the generated prelude.\n\n");
    out
}

/// One 4-byte word of a struct: its WGSL path below the struct (`.t_wall[3]`, `.e_th.total`),
/// scalar type (`f32` or `u32`) and index among the struct's words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Word {
    pub path: String,
    pub scalar: &'static str,
    pub index: usize,
}

/// The words of `S` that the kernel of `n_chambers` chambers uses, in order: every word, except
/// the entries of per-chamber arrays beyond the first `n_chambers`.
pub fn words_of<S: GpuStruct>(n_chambers: u32) -> Vec<Word> {
    let mut out = Vec::new();
    for f in S::fields() {
        leaves(
            &f.wgsl_type,
            &format!(".{}", f.name),
            f.offset / 4,
            n_chambers,
            &mut out,
        );
    }
    out
}

/// The words of a member of WGSL type `ty` at word `index`, for [`words_of`].
fn leaves(ty: &str, path: &str, index: usize, n_chambers: u32, out: &mut Vec<Word>) {
    match ty {
        "f32" | "u32" => out.push(Word {
            path: path.to_string(),
            scalar: if ty == "f32" { "f32" } else { "u32" },
            index,
        }),
        "SplitSum" => {
            for f in SplitSum::fields() {
                leaves(
                    &f.wgsl_type,
                    &format!("{path}.{}", f.name),
                    index + f.offset / 4,
                    n_chambers,
                    out,
                );
            }
        }
        _ => {
            let inner = ty
                .strip_prefix("array<")
                .and_then(|t| t.strip_suffix('>'))
                .unwrap_or_else(|| panic!("a GPU member of type {ty}"));
            let (element, count) = inner.rsplit_once(", ").expect("array<T, K>");
            let count: usize = count.parse().expect("array length");
            let used = if count == MAX_CHAMBERS {
                n_chambers as usize
            } else {
                count
            };
            let mut element_words = Vec::new();
            leaves(element, "", 0, n_chambers, &mut element_words);
            let size = element_words.iter().map(|w| w.index + 1).max().unwrap_or(0);
            for k in 0..used {
                for w in &element_words {
                    out.push(Word {
                        path: format!("{path}[{k}]{}", w.path),
                        scalar: w.scalar,
                        index: index + k * size + w.index,
                    });
                }
            }
        }
    }
}

/// WGSL `load_<name>(i)` (and, when `store`, `store_<name>(i, v)`) between the structure-of-
/// arrays buffer `buffer` (an `array<u32>`: word w of instance i at w·stride + i, stride =
/// `dispatch.instance_count`) and the struct `S`.
pub fn wgsl_soa_accessors<S: GpuStruct>(
    name: &str,
    buffer: &str,
    n_chambers: u32,
    store: bool,
) -> String {
    let ty = S::WGSL_NAME;
    let words = words_of::<S>(n_chambers);
    let at = |w: &Word| format!("{buffer}[{}u * dispatch.instance_count + i]", w.index);
    let mut out = format!("fn load_{name}(i: u32) -> {ty} {{\n    var v: {ty};\n");
    for w in &words {
        let read = at(w);
        let value = if w.scalar == "f32" {
            format!("bitcast<f32>({read})")
        } else {
            read
        };
        out.push_str(&format!("    v{} = {value};\n", w.path));
    }
    out.push_str("    return v;\n}\n");
    if store {
        out.push_str(&format!("fn store_{name}(i: u32, v: {ty}) {{\n"));
        for w in &words {
            let value = if w.scalar == "f32" {
                format!("bitcast<u32>(v{})", w.path)
            } else {
                format!("v{}", w.path)
            };
            out.push_str(&format!("    {} = {value};\n", at(w)));
        }
        out.push_str("}\n");
    }
    out
}

/// Instances as a structure of arrays: word w of instance i at w·len + i.
pub fn to_soa<S: GpuStruct>(items: &[S]) -> Vec<u32> {
    let words = S::words();
    let mut out = vec![0u32; words * items.len()];
    for (i, item) in items.iter().enumerate() {
        let item: &[u32] = bytemuck::cast_slice(std::slice::from_ref(item));
        for (w, &x) in item.iter().enumerate() {
            out[w * items.len() + i] = x;
        }
    }
    out
}

/// The inverse of [`to_soa`] for `count` instances.
pub fn from_soa<S: GpuStruct>(soa: &[u32], count: usize) -> Vec<S> {
    let words = S::words();
    (0..count)
        .map(|i| {
            let item: Vec<u32> = (0..words).map(|w| soa[w * count + i]).collect();
            bytemuck::pod_read_unaligned(bytemuck::cast_slice(&item))
        })
        .collect()
}
