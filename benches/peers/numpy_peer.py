"""The NumPy peer: MODEL.md's step vectorised over instances (arrays [instances, chambers]), the
steps a Python loop, in f64. Every instance of a grid must have the same chamber count. A
non-finite instance keeps stepping in its own lanes (NumPy's lanes cannot poison each other)
and is flagged at the end."""

import math

import numpy as np

from model import COL, COLUMNS, OUT, windows

TWO_PI = 2.0 * math.pi


def simulate(table, chambers, n_steps):
    """Records [n, len(COLUMNS)] of the table's instances."""
    n = int(chambers[0])
    if not np.all(chambers == n):
        raise ValueError("the NumPy peer needs one chamber count per grid")
    P = {name: table[:, i] for name, i in COL.items()}
    m = table.shape[0]
    w1, w2, fq_start = windows(n_steps)
    dt = P["dt"]
    alpha = dt / (P["kd_filter_tau"] + dt)
    per_event = P["per_event"] > 0.5
    slope = P["slope"] > 0.5
    has_cap = P["has_cap"] > 0.5
    col = lambda x: x[:, None]
    theta0 = np.arange(n)[None, :] * (TWO_PI / n)

    omega = P["omega0"].copy(); theta = np.zeros(m)
    t_wall = np.repeat(col(P["t_wall0"]), n, axis=1)
    t_core = P["t_core0"].copy()
    tau_prev = np.zeros((m, n)); e_coil = np.zeros((m, n))
    tau_base_prev = np.zeros(m); d_prev = np.zeros(m)
    z = lambda: np.zeros(m)
    e_th, e_em, e_fr, e_load = z(), z(), z(), z()
    e_th_w = np.zeros((3, m)); e_em_w = np.zeros((3, m))
    heat_input, heat_cool, heat_inj = z(), z(), z()
    fq_err2, fq_w_sum, fq_om_sum, fq_e_load, fq_e_input = z(), z(), z(), z(), z()
    fq_om_min = np.full(m, np.inf); fq_om_max = np.full(m, -np.inf); fq_w_min = np.full(m, np.inf)
    fq_in_arc, fq_dark, fq_sat = z(), z(), z()
    fq_tth_sum = z(); fq_tth_min = np.full(m, np.inf); fq_tth_max = np.full(m, -np.inf)
    fq_om_start = z(); omega_peak = omega.copy(); t_core_min = t_core.copy()
    clamp_steps = z(); late_dev = z()
    fq_n = 0
    for k in range(n_steps):
        final_q = k >= fq_start
        dth = col(theta) - theta0
        dth = np.where(dth < 0.0, dth + TWO_PI, dth)
        in_arc = dth < col(P["theta_pw"])
        hot = t_wall > col(P["t_min"])
        active = in_arc & hot
        q = col(P["m_inj"]) * (col(P["c_water"]) * (t_wall - col(P["t_inj"])) + col(P["h_vap"]))
        pk = np.minimum(col(P["eta_th"]) * q / col(P["v_ch"]), col(P["p_max"]))
        phi = dth / col(P["theta_pw"])
        f = 4.0 * phi * (1.0 - phi) * np.exp(-2.0 * phi)
        tau_i = np.where(active, pk * f * col(P["a_vane"] * P["r_rotor"]), 0.0)
        q_inj = np.where(active, np.where(col(per_event), q * col(omega) / col(P["theta_pw"]), q), 0.0)
        tau_th = tau_i.sum(axis=1)
        drop = np.zeros((m, n)) if k == 0 else np.maximum(tau_prev - tau_i, 0.0)
        drop_sum = drop.sum(axis=1)
        tau_prev = tau_i
        q_cw = col(P["k_cw"]) * np.maximum(col(t_core) - t_wall, 0.0)
        q_cool = col(P["k_cool"]) * (t_wall - col(P["t_amb"]))
        q_input = P["k_input"] * (P["t_source"] - t_core)
        tau_fr = P["k_drag"] * omega * np.abs(omega) + P["k_bearing"] * omega
        tau_load = P["tau0"] + P["k_load"] * omega
        tau_base = tau_th - tau_fr - tau_load
        raw = z() if k == 0 else (tau_base - tau_base_prev) / dt
        d_now = d_prev + alpha * (raw - d_prev)
        cmd = P["kp"] * (P["tau_target"] - tau_base) + P["kw"] * (P["omega_target"] - omega) - P["kd"] * d_now
        saturated = cmd >= P["tau_em_max"]
        tau_em = np.minimum(np.maximum(cmd, 0.0), P["tau_em_max"])
        use_slope = slope & (drop_sum > 1e-9 * dt)
        use_prop = tau_th > 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(col(use_slope), drop / col(drop_sum),
                             np.where(col(use_prop), tau_i / col(tau_th), 1.0 / n))
        coil = np.minimum(col(tau_em) * share, col(P["tau_coil_max"]))
        acting = np.where(has_cap, coil.sum(axis=1), tau_em)
        free = omega + dt * (tau_th + acting - tau_fr - tau_load) / P["inertia"]
        clamped = free < 0.0
        clamp_steps += clamped
        free = np.where(clamped, 0.0, free)
        dtheta = 0.5 * dt * (omega + free)
        theta = theta + dtheta
        theta = np.where(theta >= TWO_PI, theta - TWO_PI, theta)
        w = 0 if k < w1 else (1 if k < w2 else 2)
        de_th = tau_th * dtheta; de_em = acting * dtheta
        e_th += de_th; e_em += de_em; e_fr += tau_fr * dtheta; e_load += tau_load * dtheta
        e_th_w[w] += de_th; e_em_w[w] += de_em
        e_coil += coil * col(dtheta)
        heat_input += q_input * dt; heat_cool += q_cool.sum(axis=1) * dt
        heat_inj += q_inj.sum(axis=1) * dt
        if k >= w2:
            late_dev = np.maximum(late_dev, np.abs(omega - P["omega_target"]))
        if final_q:
            if fq_n == 0:
                fq_om_start = omega.copy()
            fq_in_arc += in_arc.sum(axis=1); fq_dark += (in_arc & ~hot).sum(axis=1)
            fq_e_load += tau_load * dtheta; fq_e_input += de_th + de_em
            fq_err2 += (omega - P["omega_target"]) ** 2; fq_om_sum += omega; fq_n += 1
            fq_om_min = np.minimum(fq_om_min, omega); fq_om_max = np.maximum(fq_om_max, omega)
            fq_w_sum += t_wall.sum(axis=1) / n; fq_w_min = np.minimum(fq_w_min, t_wall.min(axis=1))
            fq_sat += saturated
            fq_tth_sum += tau_th
            fq_tth_min = np.minimum(fq_tth_min, tau_th); fq_tth_max = np.maximum(fq_tth_max, tau_th)
        t_wall = t_wall + col(dt) * (q_cw - q_cool - q_inj) / col(P["c_wall"])
        t_core = t_core + dt * (q_input - q_cw.sum(axis=1)) / P["c_core"]
        omega = free
        tau_base_prev = tau_base; d_prev = d_now
        omega_peak = np.maximum(omega_peak, omega); t_core_min = np.minimum(t_core_min, t_core)
    out = np.zeros((m, len(COLUMNS)))
    fq = max(fq_n, 1)
    inertia = P["inertia"]
    values = {
        "non_finite": ~(np.isfinite(omega) & np.isfinite(t_core) & np.isfinite(t_wall).all(axis=1)),
        "steps_run": np.full(m, n_steps), "e_th": e_th, "e_em": e_em, "e_fr": e_fr,
        "e_load": e_load, "ke_0": 0.5 * inertia * P["omega0"] ** 2, "ke_end": 0.5 * inertia * omega ** 2,
        "heat_input": heat_input, "heat_cool": heat_cool, "heat_inj": heat_inj,
        "eps_omega": np.sqrt(4.0 / n_steps * fq_err2), "omega_mean": fq_om_sum / fq,
        "omega_min": fq_om_min, "omega_max": fq_om_max, "t_wall_mean": fq_w_sum / fq,
        "t_wall_min": fq_w_min,
        "dark_fraction": np.where(fq_in_arc == 0, 0.0, fq_dark / np.maximum(fq_in_arc, 1)),
        "em_saturated_fraction": fq_sat / fq, "tau_th_max": fq_tth_max, "tau_th_min": fq_tth_min,
        "tau_th_mean": fq_tth_sum / fq, "omega_peak": omega_peak, "omega_final": omega,
        "t_core_final": t_core, "t_core_min": t_core_min, "e_coil_max": e_coil.max(axis=1),
        "e_coil_min": e_coil.min(axis=1), "omega_clamp_steps": clamp_steps,
        "late_speed_dev_max": np.maximum(late_dev, np.abs(omega - P["omega_target"])),
        "t_wall_final_min": t_wall.min(axis=1), "t_wall_final_max": t_wall.max(axis=1),
        "t_wall_final_mean": t_wall.mean(axis=1), "e_load_fq": fq_e_load,
        "e_input_fq": fq_e_input, "ke_fq_start": 0.5 * inertia * fq_om_start ** 2,
    }
    for j in range(3):
        values[f"e_th_w{j}"] = e_th_w[j]
        values[f"e_em_w{j}"] = e_em_w[j]
    for name, i in OUT.items():
        out[:, i] = values[name]
    return out
