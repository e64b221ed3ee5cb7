"""The Numba peer: MODEL.md's step, one instance per iteration of a parallel loop (prange over
instances, each instance stepped to the horizon), in f64. Compiled once per process; the
compilation is not timed.

Written to be as fast as a plain port can be, so that fre's ratio to it means something: each
instance's derived coefficients (1/theta_pw, eta_th/v_ch, dt/c_wall, dt/c_core, dt/inertia,
1/dt, 2π/N) are computed once, before its time loop, as fre's do, and the loop multiplies
instead of dividing (about 18 % faster than dividing, on the development machine). It keeps
fastmath off: fastmath lets the compiler assume no NaN or ∞, which would break the detection
of a non-finite instance, and reassociate the sums, which would make it another function."""

import math

import numba
import numpy as np

from model import COL, COLUMNS, OUT, windows

# Column indices as module constants (P_KP, R_E_TH, ...): Numba compiles them in as literals.
globals().update({f"P_{k.upper()}": v for k, v in COL.items()})
globals().update({f"R_{k.upper()}": v for k, v in OUT.items()})
N_OUT = len(COLUMNS)
TWO_PI = 2.0 * math.pi


@numba.njit(parallel=True, fastmath=False, cache=False)
def run(table, chambers, n_steps, w1, w2, fq_start):
    n_inst = table.shape[0]
    out = np.zeros((n_inst, N_OUT))
    for inst in numba.prange(n_inst):
        p = table[inst]
        n = chambers[inst]
        r_rotor = p[P_R_ROTOR]; theta_pw = p[P_THETA_PW]; a_vane = p[P_A_VANE]
        v_ch = p[P_V_CH]; t_source = p[P_T_SOURCE]; t_amb = p[P_T_AMB]
        t_inj = p[P_T_INJ]; t_min = p[P_T_MIN]; m_inj = p[P_M_INJ]
        k_cw = p[P_K_CW]; k_cool = p[P_K_COOL]; k_input = p[P_K_INPUT]
        c_wall = p[P_C_WALL]; c_core = p[P_C_CORE]; eta_th = p[P_ETA_TH]
        p_max = p[P_P_MAX]; c_water = p[P_C_WATER]; h_vap = p[P_H_VAP]
        inertia = p[P_INERTIA]; k_drag = p[P_K_DRAG]; k_bearing = p[P_K_BEARING]
        tau0 = p[P_TAU0]; k_load = p[P_K_LOAD]; tau_em_max = p[P_TAU_EM_MAX]
        kp = p[P_KP]; kd = p[P_KD]; kw = p[P_KW]; tau_target = p[P_TAU_TARGET]
        omega_target = p[P_OMEGA_TARGET]; dt = p[P_DT]
        alpha = dt / (p[P_KD_FILTER_TAU] + dt)
        # The derived coefficients, once per instance (fre's model/coefficients.rs).
        inv_theta_pw = 1.0 / theta_pw; eta_over_v = eta_th / v_ch; a_r = a_vane * r_rotor
        dt_cw = dt / c_wall; dt_cc = dt / c_core; dt_i = dt / inertia; inv_dt = 1.0 / dt
        d_theta0 = TWO_PI / n; inv_n = 1.0 / n
        cap = p[P_TAU_COIL_MAX]
        per_event = p[P_PER_EVENT] > 0.5
        slope = p[P_SLOPE] > 0.5
        has_cap = p[P_HAS_CAP] > 0.5

        omega = p[P_OMEGA0]; theta = 0.0
        t_wall = np.full(n, p[P_T_WALL0])
        t_core = p[P_T_CORE0]
        tau_prev = np.zeros(n); tau_i = np.zeros(n); drop_i = np.zeros(n)
        e_coil = np.zeros(n); coil = np.zeros(n)
        tau_base_prev = 0.0; d_prev = 0.0
        e_th = e_em = e_fr = e_load = 0.0
        e_th_w = np.zeros(3); e_em_w = np.zeros(3)
        heat_input = heat_cool = heat_inj = 0.0
        fq_n = 0; fq_err2 = 0.0; fq_w_sum = 0.0; fq_om_sum = 0.0
        fq_om_min = math.inf; fq_om_max = -math.inf; fq_w_min = math.inf
        fq_in_arc = 0; fq_dark = 0; fq_sat = 0
        fq_tth_sum = 0.0; fq_tth_min = math.inf; fq_tth_max = -math.inf
        fq_e_load = 0.0; fq_e_input = 0.0; fq_om_start = 0.0
        omega_peak = omega; t_core_min = t_core; clamp_steps = 0; late_dev = 0.0
        steps_run = 0; failed = 0.0
        for k in range(n_steps):
            final_q = k >= fq_start
            # Steps 1-3 and 7 (heat flows) per chamber, at the start-of-step state.
            tau_th = 0.0; drop_sum = 0.0; q_cw_sum = 0.0; q_cool_sum = 0.0; q_inj_sum = 0.0
            wall_sum = 0.0; wall_min = math.inf
            for i in range(n):
                ti = t_wall[i]
                dth = theta - i * d_theta0
                if dth < 0.0:
                    dth += TWO_PI
                in_arc = dth < theta_pw
                active = in_arc and ti > t_min
                if final_q and in_arc:
                    fq_in_arc += 1
                    if not ti > t_min:
                        fq_dark += 1
                tau = 0.0; q_inj = 0.0
                if active:
                    q = m_inj * (c_water * (ti - t_inj) + h_vap)
                    pk = min(eta_over_v * q, p_max)
                    phi = dth * inv_theta_pw
                    tau = pk * (4.0 * phi * (1.0 - phi) * math.exp(-2.0 * phi)) * a_r
                    q_inj = q * omega * inv_theta_pw if per_event else q
                tau_i[i] = tau
                tau_th += tau
                d = 0.0 if k == 0 else max(tau_prev[i] - tau, 0.0)
                drop_i[i] = d
                drop_sum += d
                tau_prev[i] = tau
                q_cw = k_cw * max(t_core - ti, 0.0)
                q_cool = k_cool * (ti - t_amb)
                q_cw_sum += q_cw; q_cool_sum += q_cool; q_inj_sum += q_inj
                wall_sum += ti; wall_min = min(wall_min, ti)
                t_wall[i] = ti + dt_cw * (q_cw - q_cool - q_inj)
            q_input = k_input * (t_source - t_core)
            # Step 4.
            tau_fr = k_drag * omega * abs(omega) + k_bearing * omega
            tau_load = tau0 + k_load * omega
            tau_base = tau_th - tau_fr - tau_load
            # Step 5.
            raw = 0.0 if k == 0 else (tau_base - tau_base_prev) * inv_dt
            d_now = d_prev + alpha * (raw - d_prev)
            cmd = kp * (tau_target - tau_base) + kw * (omega_target - omega) - kd * d_now
            saturated = cmd >= tau_em_max
            tau_em = min(max(cmd, 0.0), tau_em_max)
            # Step 6: the coils' shares (drops Δ_i = w_i·dt; the dt cancels in w_i/Σw).
            acting = 0.0
            for i in range(n):
                if slope and drop_sum > 1e-9 * dt:
                    c = tau_em * drop_i[i] / drop_sum
                elif tau_th > 1e-12:
                    c = tau_em * tau_i[i] / tau_th
                else:
                    c = tau_em / n
                c = min(c, cap)
                coil[i] = c
                acting += c
            if not has_cap:
                acting = tau_em
            # Step 8.
            free = omega + dt_i * (tau_th + acting - tau_fr - tau_load)
            if free < 0.0:
                clamp_steps += 1
                free = 0.0
            dtheta = 0.5 * dt * (omega + free)
            theta = theta + dtheta
            while theta >= TWO_PI:
                theta -= TWO_PI
            # Step 9.
            w = 0 if k < w1 else (1 if k < w2 else 2)
            de_th = tau_th * dtheta; de_em = acting * dtheta
            e_th += de_th; e_em += de_em
            e_fr += tau_fr * dtheta; e_load += tau_load * dtheta
            e_th_w[w] += de_th; e_em_w[w] += de_em
            for i in range(n):
                e_coil[i] += coil[i] * dtheta
            heat_input += q_input * dt; heat_cool += q_cool_sum * dt; heat_inj += q_inj_sum * dt
            if k >= w2:
                late_dev = max(late_dev, abs(omega - omega_target))
            # Step 11.
            if final_q:
                if fq_n == 0:
                    fq_om_start = omega
                fq_e_load += tau_load * dtheta; fq_e_input += de_th + de_em
                fq_err2 += (omega - omega_target) ** 2
                fq_om_sum += omega; fq_n += 1
                fq_om_min = min(fq_om_min, omega); fq_om_max = max(fq_om_max, omega)
                fq_w_sum += wall_sum * inv_n; fq_w_min = min(fq_w_min, wall_min)
                if saturated:
                    fq_sat += 1
                fq_tth_sum += tau_th
                fq_tth_min = min(fq_tth_min, tau_th); fq_tth_max = max(fq_tth_max, tau_th)
            # Step 10 for the core.
            t_core = t_core + dt_cc * (q_input - q_cw_sum)
            omega = free
            tau_base_prev = tau_base; d_prev = d_now
            omega_peak = max(omega_peak, omega); t_core_min = min(t_core_min, t_core)
            steps_run += 1
            ok = math.isfinite(omega) and math.isfinite(theta) and math.isfinite(t_core)
            for i in range(n):
                ok = ok and math.isfinite(t_wall[i])
            if not ok:
                failed = 1.0
                break
        o = out[inst]
        fq = max(fq_n, 1)
        o[R_NON_FINITE] = failed; o[R_STEPS_RUN] = steps_run
        o[R_E_TH] = e_th; o[R_E_EM] = e_em; o[R_E_FR] = e_fr; o[R_E_LOAD] = e_load
        o[R_KE_0] = 0.5 * inertia * p[P_OMEGA0] ** 2; o[R_KE_END] = 0.5 * inertia * omega ** 2
        for j in range(3):
            o[R_E_TH_W0 + j] = e_th_w[j]; o[R_E_EM_W0 + j] = e_em_w[j]
        o[R_HEAT_INPUT] = heat_input; o[R_HEAT_COOL] = heat_cool; o[R_HEAT_INJ] = heat_inj
        o[R_EPS_OMEGA] = math.sqrt(4.0 / n_steps * fq_err2)
        o[R_OMEGA_MEAN] = fq_om_sum / fq
        o[R_OMEGA_MIN] = fq_om_min; o[R_OMEGA_MAX] = fq_om_max
        o[R_T_WALL_MEAN] = fq_w_sum / fq; o[R_T_WALL_MIN] = fq_w_min
        o[R_DARK_FRACTION] = 0.0 if fq_in_arc == 0 else fq_dark / fq_in_arc
        o[R_EM_SATURATED_FRACTION] = fq_sat / fq
        o[R_TAU_TH_MAX] = fq_tth_max; o[R_TAU_TH_MIN] = fq_tth_min
        o[R_TAU_TH_MEAN] = fq_tth_sum / fq
        o[R_OMEGA_PEAK] = omega_peak; o[R_OMEGA_FINAL] = omega
        o[R_T_CORE_FINAL] = t_core; o[R_T_CORE_MIN] = t_core_min
        o[R_E_COIL_MAX] = e_coil.max(); o[R_E_COIL_MIN] = e_coil.min()
        o[R_OMEGA_CLAMP_STEPS] = clamp_steps
        o[R_LATE_SPEED_DEV_MAX] = max(late_dev, abs(omega - omega_target))
        o[R_T_WALL_FINAL_MIN] = t_wall.min(); o[R_T_WALL_FINAL_MAX] = t_wall.max()
        o[R_T_WALL_FINAL_MEAN] = t_wall.mean()
        o[R_E_LOAD_FQ] = fq_e_load; o[R_E_INPUT_FQ] = fq_e_input
        o[R_KE_FQ_START] = 0.5 * inertia * fq_om_start ** 2
    return out


def simulate(table, chambers, n_steps):
    """Records [n, len(COLUMNS)] of the table's instances."""
    w1, w2, fq = windows(n_steps)
    return run(table, chambers, n_steps, w1, w2, fq)
