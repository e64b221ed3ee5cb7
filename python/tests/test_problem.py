"""``fre.Problem`` drives pymoo: its bounds come from the scenario's axes (else fre's table), its
NSGA-II runs, and every point it evaluated has the objectives and constraint that
``fre.evaluate`` of the same point gives; over a scenario's condition axes each candidate is run
at every condition, in one ensemble."""

import numpy as np
import pytest

import fre
from conftest import REPO

pymoo = pytest.importorskip("pymoo")
from pymoo.algorithms.moo.nsga2 import NSGA2  # noqa: E402
from pymoo.optimize import minimize  # noqa: E402

GAINS = REPO / "scenarios" / "gains.json"


def test_bounds_and_units_come_from_the_scenario_and_the_table():
    p = fre.Problem(["kp", "kd"], GAINS)
    assert list(p.xl) == [0.2, 0.0] and list(p.xu) == [1.8, 0.35]
    assert p.units == {"kp": "–", "kd": "s"}
    q = fre.Problem(["n_chambers"])
    assert (q.xl[0], q.xu[0]) == (1.0, 32.0)
    with pytest.raises(ValueError, match="`kp` has the range"):
        fre.Problem(["kp"])
    with pytest.raises(ValueError, match="`distribution` is not a numeric parameter"):
        fre.Problem(["distribution"], bounds={"distribution": (0, 1)})


def test_nsga2_runs_and_its_points_are_fre_evaluate_s():
    problem = fre.Problem(["kp", "kd"], GAINS)
    res = minimize(problem, NSGA2(pop_size=12), ("n_gen", 3), seed=1, verbose=False)
    X, F = res.pop.get("X"), res.pop.get("F")
    assert X.shape == (12, 2) and F.shape == (12, 2)
    records = fre.evaluate({"kp": X[:, 0], "kd": X[:, 1]}, base=GAINS)
    assert np.array_equal(F[:, 0], records.column("e_em_J").to_numpy())
    assert np.array_equal(F[:, 1], records.column("eps_omega_rad_s").to_numpy())
    steady = np.array(records.column("regime").to_pylist()) == "steady"
    assert np.array_equal(res.pop.get("G")[:, 0] <= 0, steady)


def test_condition_axes_run_every_candidate_at_every_condition():
    scenario = REPO / "tests" / "scenarios" / "decision_small.json"
    problem = fre.Problem(["kp", "kd"], scenario, min_share=0.5, set={"t_end": 2.0})
    assert problem.conditions == ["t_source", "tau0"]
    assert len(problem.condition_points) == 12
    X = np.array([[0.8, 0.2], [1.2, 0.0]])
    out = {}
    problem._evaluate(X, out)
    records = problem.last_records
    assert records.num_rows == 24
    ok = np.array(records.column("regime").to_pylist()).reshape(2, 12) == "steady"
    assert np.allclose(out["G"][:, 0], 0.5 - ok.mean(axis=1))
    e = records.column("e_em_J").to_numpy().reshape(2, 12)
    assert np.allclose(out["F"][:, 0], e.mean(axis=1))
