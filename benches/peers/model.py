"""What both peers share: the grid file, the per-instance parameter table and the record's
columns. Written for fre from MODEL.md (the contract every backend implements), independently of
fre's Rust code: the peers are there to time fre against, and to check it against.

The grid file is what `fre bench --write-grid FILE` writes: {"base": {...fre parameters...},
"kp": [...], "kd": [...]}: instance i is the base with kp[i] and kd[i]. Other per-instance
fields may be given as lists the same way.
"""

import json
import math

import numpy as np

# Per-instance float parameters, in the order of the table's columns.
FIELDS = [
    "r_rotor", "theta_pw", "a_vane", "v_ch", "t_source", "t_amb", "t_inj", "t_min", "m_inj",
    "k_cw", "k_cool", "k_input", "c_wall", "c_core", "eta_th", "p_max", "c_water", "h_vap",
    "inertia", "k_drag", "k_bearing", "tau0", "k_load", "tau_em_max", "kp", "kd", "kw",
    "tau_target", "omega_target", "kd_filter_tau", "omega0", "t_wall0", "t_core0", "dt",
    "t_end", "tau_coil_max", "per_event", "slope", "has_cap",
]
COL = {name: i for i, name in enumerate(FIELDS)}

# The record columns the peers compute, named as in fre's records.csv.
COLUMNS = [
    "non_finite", "steps_run", "e_th", "e_em", "e_fr", "e_load", "ke_0", "ke_end",
    "e_th_w0", "e_th_w1", "e_th_w2", "e_em_w0", "e_em_w1", "e_em_w2", "heat_input",
    "heat_cool", "heat_inj", "eps_omega", "omega_mean", "omega_min", "omega_max",
    "t_wall_mean", "t_wall_min", "dark_fraction", "em_saturated_fraction", "tau_th_max",
    "tau_th_min", "tau_th_mean", "omega_peak", "omega_final", "t_core_final", "t_core_min",
    "e_coil_max", "e_coil_min", "omega_clamp_steps", "late_speed_dev_max",
    "t_wall_final_min", "t_wall_final_max", "t_wall_final_mean", "e_load_fq", "e_input_fq",
    "ke_fq_start",
]
OUT = {name: i for i, name in enumerate(COLUMNS)}


def load_grid(path, limit=None):
    """The grid file as (table [n, len(FIELDS)] float64, n_chambers [n] int64, n_steps)."""
    with open(path) as f:
        grid = json.load(f)
    base = grid["base"]
    lists = {k: v for k, v in grid.items() if k != "base"}
    n = len(next(iter(lists.values()))) if lists else 1
    if limit is not None:
        n = min(n, limit)
    rows = []
    chambers = []
    for i in range(n):
        p = dict(base)
        for k, v in lists.items():
            p[k] = v[i]
        rows.append(row(p))
        chambers.append(int(p["n_chambers"]))
    table = np.array(rows, dtype=np.float64)
    steps = {int(round(r[COL["t_end"]] / r[COL["dt"]])) for r in rows}
    if len(steps) != 1:
        raise ValueError("every instance of a grid must have the same number of steps")
    return table, np.array(chambers, dtype=np.int64), steps.pop()


def row(p):
    """One instance's table row, with MODEL.md's defaults applied."""
    t_wall0 = p.get("t_wall0")
    if t_wall0 is None:
        t_wall0 = 0.8 * p["t_source"]
    t_core0 = p.get("t_core0")
    if t_core0 is None:
        t_core0 = t_wall0
    cap = p.get("tau_coil_max")
    values = dict(p)
    values.update(
        theta_pw=math.radians(p["theta_pw_deg"]),
        t_wall0=t_wall0,
        t_core0=t_core0,
        tau_coil_max=cap if cap is not None else math.inf,
        per_event=1.0 if p.get("injection", "paper") == "per_event" else 0.0,
        slope=1.0 if p.get("distribution", "slope") == "slope" else 0.0,
        has_cap=0.0 if cap is None else 1.0,
        kd_filter_tau=p.get("kd_filter_tau", 0.0),
    )
    return [float(values[name]) for name in FIELDS]


def windows(n_steps):
    """First steps of [T/4, ...), [5T/8, ...) and the final quarter [3T/4, T]."""
    start = lambda num, den: -(-(n_steps * num) // den)  # ceil
    return start(1, 4), start(5, 8), start(3, 4)


def write_csv(path, records):
    with open(path, "w") as f:
        f.write(",".join(COLUMNS) + "\n")
        for r in records:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
