"""``fre.Problem``: a vectorised pymoo ``Problem`` whose every ``_evaluate`` is one fre ensemble.

The variables are parameters of fre's table: their units come from it, and their bounds from
``bounds=``, else from the scenario's sweep axis over that parameter, else from the table's
range where it is finite. The objectives are the Pareto front's, both minimised: the control
effort and ε_ω (``eps_omega_rad_s``), or any record columns named in ``objectives``. The
effort is fre's front's: E_ctrl (``e_em_J``) where every run has one horizon, the settled
window's mean EM power P_ctrl (``p_em_w2_W``) where the scenario's ``sweep.horizon`` runs each
until settled or ``t_end`` is a variable (energy would rank how long a run took). The
constraint is feasibility: a run whose regime is not one of the scenario's feasible regimes
(``sweep.feasible``, default steady) violates it.

With condition axes in the scenario (``sweep.conditions``: the operating envelope a design
must survive), each candidate runs at every condition of that grid, all candidates together in
one ensemble. Its objectives are then the mean over the conditions, and the constraint asks that
at least ``min_share`` of them are feasible: ``G = min_share − share``.
"""

from __future__ import annotations

import itertools
import json
import os
import warnings
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np
from pymoo.core.problem import Problem as _PymooProblem

import fre



class Problem(_PymooProblem):
    """A pymoo problem over fre parameters (module docs).

    After each evaluation, ``last_records`` holds the ensemble's records (a ``pyarrow.Table``).
    """

    def __init__(
        self,
        variables: Sequence[str],
        scenario: Optional[Any] = None,
        *,
        bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
        objectives: Optional[Sequence[str]] = None,
        min_share: float = 1.0,
        set: Optional[Mapping[str, Any]] = None,
        backend: str = "cpu",
        precision: Optional[str] = None,
    ):
        variables = [str(v) for v in variables]
        if not variables:
            raise ValueError("Problem: name at least one variable")
        table = {row["name"]: row for row in fre.params()}
        self.scenario = None if scenario is None else os.fspath(scenario)
        sweep = None
        if self.scenario is not None:
            sweep = json.loads(fre._fre.sweep_json(self.scenario, fre._set_args(set)))
        axes = {a["param"]: a for a in (sweep or {}).get("axes", [])}
        xl, xu = [], []
        if len(dict.fromkeys(variables)) != len(variables):
            raise ValueError("Problem: a variable is named twice: name each once")
        for v in bounds or {}:
            if v not in variables:
                raise ValueError(f"Problem: bounds= names `{v}`, which is not a variable")
        for v in variables:
            # A choice (`distribution`) has its names as its range.
            if v not in table or " | " in table[v]["range"]:
                raise ValueError(f"Problem: variable `{v}` is not a numeric parameter (fre.params() lists them)")
            if table[v].get("whole"):
                raise ValueError(
                    f"Problem: variable `{v}` is a whole number ({table[v]['range']}), and "
                    "pymoo's variables here are real: fix it with set=, or build one Problem "
                    "per value"
                )
            if bounds and v in bounds:
                lo, hi = (float(x) for x in bounds[v])
                pmin, pmax = table[v]["min"], table[v]["max"]
                if (pmin is not None and lo < pmin) or (pmax is not None and hi > pmax):
                    raise ValueError(
                        f"Problem: bounds of `{v}` ({lo}, {hi}) leave its range in fre's table "
                        f"({table[v]['range']}): candidates there would be refused"
                    )
            elif v in axes:
                lo, hi = min(axes[v]["values"]), max(axes[v]["values"])
            else:
                lo, hi = table[v]["min"], table[v]["max"]
                if lo is None or hi is None:
                    raise ValueError(
                        f"Problem: variable `{v}` has the range {table[v]['range']} in fre's "
                        "table: give its bounds=, or sweep it in the scenario"
                    )
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"Problem: variable `{v}`: bounds ({lo}, {hi}) are not an interval")
            xl.append(lo)
            xu.append(hi)
        self.variables = variables
        self.units = {v: table[v]["unit"] for v in variables}
        if objectives is None:
            effort = fre._fre.effort_column(self.scenario, variables, fre._set_args(set))
            objectives = (effort, "eps_omega_rad_s")
        self.objectives = [str(o) for o in objectives]
        known = fre._fre.record_columns()
        for o in self.objectives:
            if o not in known:
                raise ValueError(
                    f"Problem: objective `{o}` is not a record column (they are "
                    f"{', '.join(known)})"
                )
        if not self.objectives:
            raise ValueError("Problem: name at least one objective")
        if not (0.0 < float(min_share) <= 1.0):
            raise ValueError(f"Problem: min_share = {min_share} is not in (0, 1]")
        self.feasible = list((sweep or {}).get("feasible") or ["steady"])
        conditions = [c for c in (sweep or {}).get("conditions", []) if c not in variables]
        self.conditions = conditions
        self.condition_points = list(
            itertools.product(*(axes[c]["values"] for c in conditions))
        ) or [()]
        self.min_share = float(min_share)
        self.set = dict(set or {})
        self.backend = backend
        self.precision = precision
        self.last_records = None
        # The largest feasible share any candidate reached so far, and whether the hint that
        # nothing is feasible was given (once).
        self.best_share = 0.0
        self.best_candidate: Optional[Dict[str, float]] = None
        self._hinted = False
        super().__init__(
            n_var=len(variables),
            n_obj=len(self.objectives),
            n_ieq_constr=1,
            xl=np.array(xl, dtype=float),
            xu=np.array(xu, dtype=float),
            vtype=float,
        )

    def points(self, X: np.ndarray) -> Mapping[str, np.ndarray]:
        """The ensemble of candidates ``X`` (one row each): every candidate at every condition,
        candidate-major, as columns for ``fre.evaluate``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        k = len(self.condition_points)
        cols = {v: np.repeat(X[:, j], k) for j, v in enumerate(self.variables)}
        for j, c in enumerate(self.conditions):
            values = np.array([p[j] for p in self.condition_points], dtype=float)
            cols[c] = np.tile(values, len(X))
        return cols

    def _evaluate(self, X, out, *args, **kwargs):
        records = fre.evaluate(
            self.points(X),
            base=self.scenario,
            set=self.set,
            backend=self.backend,
            precision=self.precision,
        )
        self.last_records = records
        n, k = len(X), len(self.condition_points)
        per = [records.column(o).to_numpy().astype(float).reshape(n, k) for o in self.objectives]
        regime = np.array(records.column("regime").to_pylist()).reshape(n, k)
        ok = np.isin(regime, self.feasible)
        # A run that did not finish has no objective: it counts as the worst.
        F = np.column_stack([np.where(np.isfinite(p), p, np.inf).mean(axis=1) for p in per])
        out["F"] = F
        share = ok.mean(axis=1)
        out["G"] = (self.min_share - share).reshape(n, 1)
        best = int(np.argmax(share))
        if share[best] > self.best_share or self.best_candidate is None:
            self.best_share = float(share[best])
            self.best_candidate = {v: float(X[best, j]) for j, v in enumerate(self.variables)}
        if self.best_share < self.min_share and not self._hinted:
            self._hinted = True
            warnings.warn(self.infeasibility_hint(), stacklevel=2)

    def infeasibility_hint(self) -> str:
        """What to relax when no candidate evaluated so far is feasible: the best share of the
        conditions any candidate held, and at which variables."""
        where = ", ".join(f"{k} = {v:.4g}" for k, v in (self.best_candidate or {}).items())
        k = len(self.condition_points)
        return (
            f"fre.Problem: no candidate so far is feasible ({', '.join(self.feasible)}) at "
            f"min_share = {self.min_share} of its {k} condition(s); the best held "
            f"{self.best_share:.3g} of them ({where}). Lower min_share to at most "
            f"{self.best_share:.3g}, narrow the scenario's conditions, or widen the bounds."
        )
