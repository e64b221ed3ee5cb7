//! The structs that cross to the shader, as `#[repr(C)]` + `bytemuck::Pod` mirrors of the
//! declarations in `shaders/engine.wgsl`. This file is their one Rust definition; a test
//! (`tests/gpu_layout.rs`) reflects the shader with naga and checks every size and field offset
//! against these, so a field added on one side only fails the tests.
//!
//! All members are 4-byte scalars (f32/u32) or arrays and structs of them, so WGSL's storage
//! layout (alignment 4, no implicit padding) equals `repr(C)`; explicit `_pad` fields round the
//! structs to 16-byte multiples, which keeps array strides the same under any layout rule.

use bytemuck::{Pod, Zeroable};

use crate::model::engine::{window_start, PROPORTIONAL_EPS, SLOPE_WEIGHT_EPS};
use crate::model::params::{Distribution, Injection, Params, MAX_CHAMBERS};
use crate::model::record::RunTotals;

/// Lists a struct's fields with their offsets, for the layout test.
macro_rules! field_offsets {
    ($ty:ty { $($field:ident),* $(,)? }) => {
        impl $ty {
            /// (name, byte offset) of every field, in declaration order.
            pub const FIELD_OFFSETS: &'static [(&'static str, usize)] =
                &[$((stringify!($field), std::mem::offset_of!($ty, $field))),*];
        }
    };
}

/// `flags` bit: injection = "per_event".
pub const FLAG_PER_EVENT: u32 = 1;
/// `flags` bit: distribution = "slope".
pub const FLAG_SLOPE: u32 = 2;
/// `flags` bit: a per-coil cap is set.
pub const FLAG_COIL_CAP: u32 = 4;

/// `GpuState::status`: still integrating.
pub const STATUS_RUNNING: u32 = 0;
/// `GpuState::status`: reached the horizon.
pub const STATUS_DONE: u32 = 1;
/// `GpuState::status`: stopped at `failed_step`, where the state went non-finite.
pub const STATUS_NON_FINITE: u32 = 2;

/// One instance's parameters: the same values, rounded once from f64, as the CPU's `Coeffs`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuParams {
    pub delta_theta: f32,
    pub two_pi: f32,
    pub theta_pw: f32,
    pub inv_theta_pw: f32,
    pub a_vane_r_rotor: f32,
    pub eta_th_over_v_ch: f32,
    pub t_source: f32,
    pub t_amb: f32,
    pub t_inj: f32,
    pub t_min: f32,
    pub m_inj: f32,
    pub k_cw: f32,
    pub k_cool: f32,
    pub k_input: f32,
    pub p_max: f32,
    pub c_water: f32,
    pub h_vap: f32,
    pub k_drag: f32,
    pub k_bearing: f32,
    pub tau0: f32,
    pub k_load: f32,
    pub tau_em_max: f32,
    pub kp: f32,
    pub kd: f32,
    pub kw: f32,
    pub tau_target: f32,
    pub omega_target: f32,
    /// +∞ when there is no per-coil cap.
    pub tau_coil_max: f32,
    pub deriv_alpha: f32,
    pub dt: f32,
    pub inv_dt: f32,
    pub half_dt: f32,
    pub inv_n_chambers: f32,
    pub dt_over_c_wall: f32,
    pub dt_over_c_core: f32,
    pub dt_over_inertia: f32,
    pub slope_eps_dt: f32,
    pub proportional_eps: f32,
    pub flags: u32,
    pub n_chambers: u32,
    pub n_steps: u32,
    pub window1_start: u32,
    pub window2_start: u32,
    pub final_quarter_start: u32,
    /// Padding to 48 words (192 bytes).
    pub _pad: [u32; 4],
}

field_offsets!(GpuParams {
    delta_theta,
    two_pi,
    theta_pw,
    inv_theta_pw,
    a_vane_r_rotor,
    eta_th_over_v_ch,
    t_source,
    t_amb,
    t_inj,
    t_min,
    m_inj,
    k_cw,
    k_cool,
    k_input,
    p_max,
    c_water,
    h_vap,
    k_drag,
    k_bearing,
    tau0,
    k_load,
    tau_em_max,
    kp,
    kd,
    kw,
    tau_target,
    omega_target,
    tau_coil_max,
    deriv_alpha,
    dt,
    inv_dt,
    half_dt,
    inv_n_chambers,
    dt_over_c_wall,
    dt_over_c_core,
    dt_over_inertia,
    slope_eps_dt,
    proportional_eps,
    flags,
    n_chambers,
    n_steps,
    window1_start,
    window2_start,
    final_quarter_start,
    _pad,
});

impl GpuParams {
    /// Rounds `p` to f32 exactly as the CPU's `Coeffs::new` does (same f64 expressions).
    pub fn new(p: &Params) -> Self {
        let f = |x: f64| x as f32;
        let n = p.n_steps();
        let mut flags = 0;
        if p.injection == Injection::PerEvent {
            flags |= FLAG_PER_EVENT;
        }
        if p.distribution == Distribution::Slope {
            flags |= FLAG_SLOPE;
        }
        if p.tau_coil_max.is_some() {
            flags |= FLAG_COIL_CAP;
        }
        GpuParams {
            delta_theta: f(std::f64::consts::TAU / p.n_chambers as f64),
            two_pi: f(std::f64::consts::TAU),
            theta_pw: f(p.theta_pw()),
            inv_theta_pw: f(1.0 / p.theta_pw()),
            a_vane_r_rotor: f(p.a_vane * p.r_rotor),
            eta_th_over_v_ch: f(p.eta_th / p.v_ch),
            t_source: f(p.t_source),
            t_amb: f(p.t_amb),
            t_inj: f(p.t_inj),
            t_min: f(p.t_min),
            m_inj: f(p.m_inj),
            k_cw: f(p.k_cw),
            k_cool: f(p.k_cool),
            k_input: f(p.k_input),
            p_max: f(p.p_max),
            c_water: f(p.c_water),
            h_vap: f(p.h_vap),
            k_drag: f(p.k_drag),
            k_bearing: f(p.k_bearing),
            tau0: f(p.tau0),
            k_load: f(p.k_load),
            tau_em_max: f(p.tau_em_max),
            kp: f(p.kp),
            kd: f(p.kd),
            kw: f(p.kw),
            tau_target: f(p.tau_target),
            omega_target: f(p.omega_target),
            tau_coil_max: f(p.tau_coil_max.unwrap_or(f64::INFINITY)),
            deriv_alpha: f(p.dt / (p.kd_filter_tau + p.dt)),
            dt: f(p.dt),
            inv_dt: f(1.0 / p.dt),
            half_dt: f(0.5 * p.dt),
            inv_n_chambers: f(1.0 / p.n_chambers as f64),
            dt_over_c_wall: f(p.dt / p.c_wall),
            dt_over_c_core: f(p.dt / p.c_core),
            dt_over_inertia: f(p.dt / p.inertia),
            slope_eps_dt: f(SLOPE_WEIGHT_EPS * p.dt),
            proportional_eps: f(PROPORTIONAL_EPS),
            flags,
            n_chambers: p.n_chambers,
            n_steps: n,
            window1_start: window_start(n, 1, 4),
            window2_start: window_start(n, 5, 8),
            final_quarter_start: window_start(n, 3, 4),
            _pad: [0; 4],
        }
    }
}

/// One instance's state between dispatches.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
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
    pub tau_base_prev: f32,
    pub deriv_prev: f32,
    /// Padding to a 16-byte boundary before the arrays.
    pub _pad: [u32; 3],
    pub t_wall: [f32; MAX_CHAMBERS],
    pub tau_th_prev: [f32; MAX_CHAMBERS],
}

field_offsets!(GpuState {
    step,
    status,
    failed_step,
    theta,
    revolutions,
    omega,
    t_core,
    tau_base_prev,
    deriv_prev,
    _pad,
    t_wall,
    tau_th_prev,
});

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
            _pad: [0; 3],
            t_wall,
            tau_th_prev: [0.0; MAX_CHAMBERS],
        }
    }
}

/// A running sum as the total of completed blocks of steps plus the current block's partial
/// (the shader's `SplitSum`, which says why it is not a SplitSum sum).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct SplitSum {
    pub total: f32,
    pub partial: f32,
}

field_offsets!(SplitSum { total, partial });

/// One instance's running sums and extremes: the GPU side of the summary record.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuAccum {
    pub e_th: SplitSum,
    pub e_em: SplitSum,
    pub e_fr: SplitSum,
    pub e_load: SplitSum,
    pub e_th_window: [SplitSum; 3],
    pub e_em_window: [SplitSum; 3],
    pub heat_input: SplitSum,
    pub heat_cool: SplitSum,
    pub heat_inj: SplitSum,
    pub fq_speed_err_sq: SplitSum,
    pub fq_omega_sum: SplitSum,
    pub fq_omega_moment: SplitSum,
    pub fq_wall_sum: SplitSum,
    pub fq_tau_th_sum: SplitSum,
    pub fq_e_load: SplitSum,
    pub fq_e_input: SplitSum,
    pub fq_omega_min: f32,
    pub fq_omega_max: f32,
    pub fq_wall_min: f32,
    pub fq_tau_th_min: f32,
    pub fq_tau_th_max: f32,
    pub omega_peak: f32,
    pub t_core_min: f32,
    pub fq_steps: u32,
    pub fq_in_arc: u32,
    pub fq_dark: u32,
    pub fq_em_saturated: u32,
    pub omega_clamp_steps: u32,
    pub fq_omega_start: f32,
    pub late_speed_dev_max: f32,
    /// Padding to a 16-byte boundary before the coil sums.
    pub _pad: [u32; 2],
    pub e_coil: [SplitSum; MAX_CHAMBERS],
}

field_offsets!(GpuAccum {
    e_th,
    e_em,
    e_fr,
    e_load,
    e_th_window,
    e_em_window,
    heat_input,
    heat_cool,
    heat_inj,
    fq_speed_err_sq,
    fq_omega_sum,
    fq_omega_moment,
    fq_wall_sum,
    fq_tau_th_sum,
    fq_e_load,
    fq_e_input,
    fq_omega_min,
    fq_omega_max,
    fq_wall_min,
    fq_tau_th_min,
    fq_tau_th_max,
    omega_peak,
    t_core_min,
    fq_steps,
    fq_in_arc,
    fq_dark,
    fq_em_saturated,
    omega_clamp_steps,
    fq_omega_start,
    late_speed_dev_max,
    _pad,
    e_coil,
});

impl GpuAccum {
    pub fn initial(state: &GpuState) -> Self {
        let z = SplitSum::default();
        GpuAccum {
            e_th: z,
            e_em: z,
            e_fr: z,
            e_load: z,
            e_th_window: [z; 3],
            e_em_window: [z; 3],
            heat_input: z,
            heat_cool: z,
            heat_inj: z,
            fq_speed_err_sq: z,
            fq_omega_sum: z,
            fq_omega_moment: z,
            fq_wall_sum: z,
            fq_tau_th_sum: z,
            fq_e_load: z,
            fq_e_input: z,
            fq_omega_min: f32::INFINITY,
            fq_omega_max: f32::NEG_INFINITY,
            fq_wall_min: f32::INFINITY,
            fq_tau_th_min: f32::INFINITY,
            fq_tau_th_max: f32::NEG_INFINITY,
            omega_peak: state.omega,
            t_core_min: state.t_core,
            fq_steps: 0,
            fq_in_arc: 0,
            fq_dark: 0,
            fq_em_saturated: 0,
            omega_clamp_steps: 0,
            fq_omega_start: 0.0,
            late_speed_dev_max: 0.0,
            _pad: [0; 2],
            e_coil: [z; MAX_CHAMBERS],
        }
    }

    /// The totals of one instance, for `SummaryRecord::from_totals`.
    pub fn totals(&self, state: &GpuState, n_chambers: usize) -> RunTotals {
        let w = |x: f32| x as f64;
        let k = |x: &SplitSum| x.total as f64 + x.partial as f64;
        let failed_at = (state.status == STATUS_NON_FINITE).then_some(state.failed_step);
        RunTotals {
            steps_run: failed_at.map_or(state.step, |s| s + 1),
            failed_at,
            e_th: k(&self.e_th),
            e_em: k(&self.e_em),
            e_fr: k(&self.e_fr),
            e_load: k(&self.e_load),
            e_th_window: self.e_th_window.each_ref().map(k),
            e_em_window: self.e_em_window.each_ref().map(k),
            e_coil: self.e_coil[..n_chambers].iter().map(k).collect(),
            heat_input: k(&self.heat_input),
            heat_cool: k(&self.heat_cool),
            heat_inj: k(&self.heat_inj),
            fq_steps: self.fq_steps,
            fq_speed_err_sq: k(&self.fq_speed_err_sq),
            fq_omega_sum: k(&self.fq_omega_sum),
            fq_omega_moment: k(&self.fq_omega_moment),
            fq_omega_min: w(self.fq_omega_min),
            fq_omega_max: w(self.fq_omega_max),
            fq_wall_sum: k(&self.fq_wall_sum),
            fq_wall_min: w(self.fq_wall_min),
            fq_in_arc: self.fq_in_arc as u64,
            fq_dark: self.fq_dark as u64,
            fq_em_saturated: self.fq_em_saturated as u64,
            fq_tau_th_sum: k(&self.fq_tau_th_sum),
            fq_tau_th_min: w(self.fq_tau_th_min),
            fq_tau_th_max: w(self.fq_tau_th_max),
            fq_e_load: k(&self.fq_e_load),
            fq_e_input: k(&self.fq_e_input),
            fq_omega_start: w(self.fq_omega_start),
            late_speed_dev_max: w(self.late_speed_dev_max),
            omega_peak: w(self.omega_peak),
            t_core_min: w(self.t_core_min),
            omega_clamp_steps: self.omega_clamp_steps as u64,
            omega: w(state.omega),
            t_core: w(state.t_core),
            t_wall: state.t_wall[..n_chambers].iter().map(|&t| w(t)).collect(),
        }
    }
}

/// The uniform of one dispatch: which steps and how many instances it covers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuChunk {
    pub first_step: u32,
    pub step_count: u32,
    pub instance_count: u32,
    pub _pad: u32,
}

field_offsets!(GpuChunk {
    first_step,
    step_count,
    instance_count,
    _pad
});
