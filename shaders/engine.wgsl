// The engine-model step of MODEL.md for one instance per invocation, in f32.
//
// A transcription of `step` in crates/model/src/engine.rs: the same passes over the chambers, the same
// operations in the same order, the CPU's lane masks written here as plain `if`s. Keep the two
// in step. The structs come from crates/gpu/src/layout.rs; tests/gpu_layout.rs checks every offset.
//
// One dispatch advances every instance of a batch by at most `dispatch.step_count` steps, with the
// state and the sums kept in registers across those steps and in storage between dispatches.
// The kernel is compiled for one chamber count, N_CHAMBERS, with every per-chamber array that
// long; storage holds the instances as a structure of arrays (word w of instance i at
// w·instance_count + i), read and written by the generated load_* and store_* functions, so
// that neighbouring invocations touch neighbouring words.
// The CPU sums with Kahan compensation; this kernel with block partials (see SplitSum): the
// two round differently, both within a few ulps of the exact sums.

// The structs (Params, State, SplitSum, Accum, Dispatch, Later), `fold_all`, the load_* and
// store_* functions, MAX_CHAMBERS, MAX_LATER, LATER_WINDOWS, N_CHAMBERS, WINDOWS,
// WORKGROUP_SIZE and the FLAG_* and STATUS_* constants are not declared here: the host
// generates them from its own definitions (gpu::layout::wgsl_prelude) and prepends them, so
// each is written once. A SplitSum is a running sum kept as the total of completed blocks of
// FOLD_STEPS steps plus the partial sum of the current block. (A compensated sum does not
// survive here: Mesa's NIR optimiser treats float algebra as inexact and folds (t − s) − y to
// zero; block partials need no exact rounding to keep f32 sums accurate over 10^5+ steps.)

@group(0) @binding(0) var<storage, read> params_words: array<u32>;
@group(0) @binding(1) var<storage, read_write> state_words: array<u32>;
@group(0) @binding(2) var<storage, read_write> accum_words: array<u32>;
@group(0) @binding(3) var<uniform> dispatch: Dispatch;
// A continued run's sums for the horizons after the running one (crates/gpu/src/continued.rs);
// untouched where dispatch.later_count is 0.
@group(0) @binding(4) var<storage, read_write> later_words: array<u32>;

// Steps per block of the split sums: small enough that a block's partial sum of same-sign
// increments stays within a few ulps, large enough that the totals take few additions.
const FOLD_STEPS: u32 = 256u;

fn sum_add(k: SplitSum, x: f32) -> SplitSum {
    return SplitSum(k.total, k.partial + x);
}

fn fold(k: SplitSum) -> SplitSum {
    return SplitSum(k.total + k.partial, 0.0);
}

// WGSL has no isfinite(); test the exponent bits, which no compiler may assume away.
fn finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn pulse(phi: f32) -> f32 {
    return 4.0 * phi * (1.0 - phi) * exp(-2.0 * phi);
}

// Per-chamber values that live within one step.
var<private> tau_th_i: array<f32, N_CHAMBERS>;
var<private> drop_i: array<f32, N_CHAMBERS>;
var<private> tau_em_coil: array<f32, N_CHAMBERS>;

// One step; returns the step's thermal and EM energies (e_th, e_em) for the later horizons'
// windows.
fn engine_step(p: Params, s: ptr<function, State>, a: ptr<function, Accum>) -> vec2<f32> {
    let n = N_CHAMBERS;
    let first = (*s).step == 0u;
    let in_final_quarter = (*s).step >= p.final_quarter_start;
    let omega = (*s).omega;

    // Pass 1: thermal torque, slope weights as torque drops, heat flows, wall update.
    var tau_th = 0.0;
    var drop_sum = 0.0;
    var q_cw_sum = 0.0;
    var q_cool_sum = 0.0;
    var q_inj_sum = 0.0;
    var wall_sum = 0.0;
    var wall_min = bitcast<f32>(0x7f800000u);
    for (var i = 0u; i < n; i++) {
        let t_i = (*s).t_wall[i];
        let theta0 = f32(i) * p.delta_theta;
        var dtheta = (*s).theta - theta0;
        if (dtheta < 0.0) {
            dtheta = dtheta + p.two_pi;
        }
        let in_arc = dtheta < p.theta_pw;
        let firing = in_arc && t_i > p.t_min;
        if (in_final_quarter) {
            (*a).fq_in_arc += select(0u, 1u, in_arc);
            (*a).fq_dark += select(0u, 1u, in_arc && t_i <= p.t_min);
        }
        var tau = 0.0;
        var q_inj = 0.0;
        if (firing) {
            let q = p.m_inj * (p.c_water * (t_i - p.t_inj) + p.h_vap);
            let p_peak = min(p.eta_th_over_v_ch * q, p.p_max);
            tau = p_peak * pulse(dtheta * p.inv_theta_pw) * p.a_vane_r_rotor;
            if ((p.flags & FLAG_PER_EVENT) != 0u) {
                q_inj = q * omega * p.inv_theta_pw;
            } else {
                q_inj = q;
            }
        }
        tau_th_i[i] = tau;
        tau_th = tau_th + tau;
        var drop = 0.0;
        if (!first) {
            drop = max((*s).tau_th_prev[i] - tau, 0.0);
        }
        drop_i[i] = drop;
        drop_sum = drop_sum + drop;
        (*s).tau_th_prev[i] = tau;

        let q_cw = p.k_cw * max((*s).t_core - t_i, 0.0);
        let q_cool = p.k_cool * (t_i - p.t_amb);
        q_cw_sum = q_cw_sum + q_cw;
        q_cool_sum = q_cool_sum + q_cool;
        q_inj_sum = q_inj_sum + q_inj;
        wall_sum = wall_sum + t_i;
        wall_min = min(wall_min, t_i);
        (*s).t_wall[i] = t_i + p.dt_over_c_wall * (q_cw - q_cool - q_inj);
    }
    let q_input = p.k_input * (p.t_source - (*s).t_core);

    // Step 4: friction, load, base torque.
    let tau_fr = p.k_drag * omega * abs(omega) + p.k_bearing * omega;
    let tau_load = p.tau0 + p.k_load * omega;
    let tau_base = tau_th - tau_fr - tau_load;

    // Steps 5 and 12 on sample steps only (every step without t_s); between samples the
    // command u of the last sample step is held.
    var tau_em_raw = (*s).command_held;
    if (p.steps_per_sample == 1u || (*s).step % p.steps_per_sample == 0u) {
        // Step 5: controller, its backward difference taken between sample steps.
        var deriv_raw = 0.0;
        if (!first) {
            deriv_raw = (tau_base - (*s).tau_base_prev) * p.inv_t_s;
        }
        let deriv = (*s).deriv_prev + p.deriv_alpha * (deriv_raw - (*s).deriv_prev);
        let speed_error = p.omega_target - omega;
        let proportional = p.kp * (p.tau_target - tau_base) + p.kw * speed_error;
        // Step 12, the integral option (conditional integration), only where ki > 0.
        if ((p.flags & FLAG_INTEGRAL) != 0u) {
            tau_em_raw = proportional + p.ki * (*s).integral - p.kd * deriv;
            let held = (tau_em_raw > p.tau_em_max && speed_error > 0.0)
                || (tau_em_raw < 0.0 && speed_error < 0.0);
            if (held) {
                (*a).integrator_held += 1u;
            } else {
                (*s).integral = (*s).integral + p.t_s * speed_error;
            }
        } else {
            tau_em_raw = proportional - p.kd * deriv;
        }
        (*s).tau_base_prev = tau_base;
        (*s).deriv_prev = deriv;
        (*s).command_held = tau_em_raw;
    }
    let em_saturated = tau_em_raw >= p.tau_em_max;
    let tau_em = min(max(tau_em_raw, 0.0), p.tau_em_max);

    // Step 6, pass 2: coil shares and the per-coil cap.
    let use_slope = (p.flags & FLAG_SLOPE) != 0u && drop_sum > p.slope_eps_dt;
    let use_proportional = tau_th > p.proportional_eps;
    var scale: f32;
    if (use_slope) {
        scale = tau_em / drop_sum;
    } else if (use_proportional) {
        scale = tau_em / tau_th;
    } else {
        scale = tau_em * p.inv_n_chambers;
    }
    var coil_sum = 0.0;
    for (var i = 0u; i < n; i++) {
        var basis = 1.0;
        if (use_slope) {
            basis = drop_i[i];
        } else if (use_proportional) {
            basis = tau_th_i[i];
        }
        let t = min(scale * basis, p.tau_coil_max);
        tau_em_coil[i] = t;
        coil_sum = coil_sum + t;
    }
    var tau_em_acting = tau_em;
    if ((p.flags & FLAG_COIL_CAP) != 0u) {
        tau_em_acting = coil_sum;
    }

    // Step 8: rotor.
    let tau_net = tau_th + tau_em_acting - tau_fr - tau_load;
    var omega_next = omega + p.dt_over_inertia * tau_net;
    if (omega_next < 0.0) {
        omega_next = 0.0;
        (*a).omega_clamp_steps += 1u;
    }
    let dtheta_step = p.half_dt * (omega + omega_next);
    var theta_next = (*s).theta + dtheta_step;
    if (theta_next >= p.two_pi) {
        theta_next = theta_next - p.two_pi;
        (*s).revolutions = (*s).revolutions + 1.0;
        if (theta_next >= p.two_pi) {
            let turns = floor(theta_next / p.two_pi);
            theta_next = theta_next - turns * p.two_pi;
            (*s).revolutions = (*s).revolutions + turns;
        }
    }

    // Step 9: energies as angular integrals; pass 3 for the coils.
    var win = 2u;
    if ((*s).step < p.window1_start) {
        win = 0u;
    } else if ((*s).step < p.window2_start) {
        win = 1u;
    }
    let e_th = tau_th * dtheta_step;
    let e_em = tau_em_acting * dtheta_step;
    (*a).e_th = sum_add((*a).e_th, e_th);
    (*a).e_em = sum_add((*a).e_em, e_em);
    (*a).e_fr = sum_add((*a).e_fr, tau_fr * dtheta_step);
    (*a).e_load = sum_add((*a).e_load, tau_load * dtheta_step);
    (*a).e_th_window[win] = sum_add((*a).e_th_window[win], e_th);
    (*a).e_em_window[win] = sum_add((*a).e_em_window[win], e_em);
    for (var i = 0u; i < n; i++) {
        (*a).e_coil[i] = sum_add((*a).e_coil[i], tau_em_coil[i] * dtheta_step);
    }
    (*a).heat_input = sum_add((*a).heat_input, q_input * p.dt);
    (*a).heat_cool = sum_add((*a).heat_cool, q_cool_sum * p.dt);
    (*a).heat_inj = sum_add((*a).heat_inj, q_inj_sum * p.dt);
    if ((*s).step >= p.window2_start) {
        (*a).late_speed_dev_max = max((*a).late_speed_dev_max, abs(omega - p.omega_target));
    }

    // Step 11: statistics over the start-of-step values.
    if (in_final_quarter) {
        if ((*a).fq_steps == 0u) {
            (*a).fq_omega_start = omega;
        }
        (*a).fq_e_load = sum_add((*a).fq_e_load, tau_load * dtheta_step);
        (*a).fq_e_input = sum_add((*a).fq_e_input, e_th + e_em);
        let err = omega - p.omega_target;
        (*a).fq_speed_err_sq = sum_add((*a).fq_speed_err_sq, err * err);
        (*a).fq_omega_sum = sum_add((*a).fq_omega_sum, omega);
        (*a).fq_omega_moment = sum_add((*a).fq_omega_moment, f32((*a).fq_steps) * omega);
        (*a).fq_steps += 1u;
        (*a).fq_omega_min = min((*a).fq_omega_min, omega);
        (*a).fq_omega_max = max((*a).fq_omega_max, omega);
        (*a).fq_wall_sum = sum_add((*a).fq_wall_sum, wall_sum * p.inv_n_chambers);
        (*a).fq_wall_min = min((*a).fq_wall_min, wall_min);
        (*a).fq_em_saturated += select(0u, 1u, em_saturated);
        (*a).fq_tau_th_sum = sum_add((*a).fq_tau_th_sum, tau_th);
        (*a).fq_tau_th_min = min((*a).fq_tau_th_min, tau_th);
        (*a).fq_tau_th_max = max((*a).fq_tau_th_max, tau_th);
    }

    // Step 10 for the core, and the memory of this step for the next one.
    (*s).t_core = (*s).t_core + p.dt_over_c_core * (q_input - q_cw_sum);
    (*s).omega = omega_next;
    (*s).theta = theta_next;
    (*s).step += 1u;
    (*a).omega_peak = max((*a).omega_peak, omega_next);
    (*a).t_core_min = min((*a).t_core_min, (*s).t_core);
    return vec2<f32>(e_th, e_em);
}

// Step k's energies added to the first two windows of each later horizon of a continued run:
// the same terms a direct run to that horizon adds to its windows, in the same order.
fn later_add(l: ptr<function, Later>, k: u32, e: vec2<f32>) {
    for (var j = 0u; j < dispatch.later_count; j++) {
        let w = select(0u, 1u, k >= (*l).window1_start[j]);
        (*l).e_th_window[j][w] = sum_add((*l).e_th_window[j][w], e.x);
        (*l).e_em_window[j][w] = sum_add((*l).e_em_window[j][w], e.y);
    }
}

fn later_fold(l: ptr<function, Later>) {
    for (var j = 0u; j < dispatch.later_count; j++) {
        for (var w = 0u; w < LATER_WINDOWS; w++) {
            (*l).e_th_window[j][w] = fold((*l).e_th_window[j][w]);
            (*l).e_em_window[j][w] = fold((*l).e_em_window[j][w]);
        }
    }
}

fn state_finite(s: State, n: u32) -> bool {
    var ok = finite(s.omega) && finite(s.theta) && finite(s.t_core) && finite(s.tau_base_prev)
        && finite(s.deriv_prev) && finite(s.integral);
    for (var i = 0u; i < n; i++) {
        ok = ok && finite(s.t_wall[i]);
    }
    return ok;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let index = gid.x;
    if (index >= dispatch.instance_count) {
        return;
    }
    var s = load_state(index);
    if (s.status != STATUS_RUNNING) {
        return;
    }
    let p = load_params(index);
    var a = load_accum(index);
    var later: Later;
    if (dispatch.later_count > 0u) {
        later = load_later(index);
    }
    let end = min(dispatch.first_step + dispatch.step_count, p.n_steps);
    while (s.step < end) {
        let k = s.step;
        let e = engine_step(p, &s, &a);
        later_add(&later, k, e);
        // A continued run's p.n_steps is its last horizon's: the horizons before it end
        // unfolded, as a direct run passes them, and the host folds its copy for their records.
        if (s.step % FOLD_STEPS == 0u || s.step == p.n_steps) {
            fold_all(&a, N_CHAMBERS);
            later_fold(&later);
        }
        if (!state_finite(s, N_CHAMBERS)) {
            s.status = STATUS_NON_FINITE;
            s.failed_step = k;
            break;
        }
    }
    if (s.status == STATUS_RUNNING && s.step >= p.n_steps) {
        s.status = STATUS_DONE;
    }
    store_state(index, s);
    store_accum(index, a);
    if (dispatch.later_count > 0u) {
        store_later(index, later);
    }
}
