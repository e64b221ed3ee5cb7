"""``fre.Problem`` drives pymoo: its bounds come from the scenario's axes (else fre's table), its
NSGA-II runs, and every point it evaluated has the objectives and constraint that
``fre.evaluate`` of the same point gives; over a scenario's condition axes each candidate is run
at every condition, in one ensemble."""

import json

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
    q = fre.Problem(["eta_th"])
    assert (q.xl[0], q.xu[0]) == (0.0, 1.0)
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


@pytest.mark.filterwarnings("ignore:fre.Problem. no candidate:UserWarning")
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


@pytest.mark.filterwarnings("ignore:fre.Problem. no candidate:UserWarning")
def test_the_default_effort_is_power_where_the_horizons_differ(tmp_path):
    # One horizon: E_ctrl. A per-instance horizon until settled, or t_end as a variable: the
    # settled window's power, as fre's own fronts rank them (energy would rank run lengths).
    assert fre.Problem(["kp", "kd"], GAINS).objectives == ["e_em_J", "eps_omega_rad_s"]
    settled = tmp_path / "settled.json"
    settled.write_text(
        '{"name": "s", "extends": %s, "sweep": {"axes": [{"param": "kp", "values": [0.4, 0.8]}],'
        ' "horizon": {"until": "settled", "min_s": 1, "max_s": 4}}}' % json.dumps(str(GAINS))
    )
    problem = fre.Problem(["kp"], settled)
    assert problem.objectives == ["p_em_w2_W", "eps_omega_rad_s"]
    X = np.array([[0.4], [0.8]])
    out = {}
    problem._evaluate(X, out)
    assert np.array_equal(out["F"][:, 0], problem.last_records.column("p_em_w2_W").to_numpy())
    by_t_end = fre.Problem(["kp", "t_end"], GAINS, bounds={"t_end": (2.0, 8.0)})
    assert by_t_end.objectives[0] == "p_em_w2_W"
    # Named objectives are kept as named.
    assert fre.Problem(["kp"], settled, objectives=["e_em_J"]).objectives == ["e_em_J"]


def test_a_problem_is_checked_when_it_is_built():
    """Issue 37, item 6: an integer parameter became a float variable and failed in the first
    generation; bounds outside a parameter's range and an unknown objective failed inside
    ``minimize``. Each is refused by the constructor, naming it."""
    with pytest.raises(ValueError, match="`n_chambers` is a whole number"):
        fre.Problem(["n_chambers", "kp"], GAINS)
    with pytest.raises(ValueError, match=r"bounds of `eta_th` \(0.5, 1.5\) leave its range"):
        fre.Problem(["eta_th"], bounds={"eta_th": (0.5, 1.5)})
    with pytest.raises(ValueError, match="objective `e_em` is not a record column"):
        fre.Problem(["kp", "kd"], GAINS, objectives=["e_em"])
    with pytest.raises(ValueError, match="bounds= names `ki`, which is not a variable"):
        fre.Problem(["kp"], GAINS, bounds={"ki": (0, 1)})
    with pytest.raises(ValueError, match="min_share = 0"):
        fre.Problem(["kp"], GAINS, min_share=0)
    # A record column of any unit is an objective (power, W).
    assert fre.Problem(["kp"], GAINS, objectives=["p_em_w2_W"]).objectives == ["p_em_w2_W"]


def test_nothing_feasible_says_what_to_relax():
    """Issue 37, item 6: on a scenario where no candidate holds every condition NSGA-II found
    nothing, with no hint. The first evaluation with no feasible candidate warns, once, with
    the best share any candidate held and where."""
    scenario = REPO / "tests" / "scenarios" / "decision_small.json"
    problem = fre.Problem(["kp", "kd"], scenario, min_share=1.0)
    out = {}
    with pytest.warns(UserWarning, match="no candidate so far is feasible") as caught:
        problem._evaluate(np.array([[0.8, 0.2], [1.2, 0.0]]), out)
    text = str(caught[0].message)
    # kp 0.8, kd 0.2 holds 8 of the 12 conditions, kp 1.2, kd 0 one.
    assert problem.best_share == pytest.approx(1.0 - out["G"][:, 0].min()) == pytest.approx(8 / 12)
    assert "the best held 0.667 of them (kp = 0.8, kd = 0.2)" in text, text
    assert "Lower min_share to at most 0.667" in text
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        problem._evaluate(np.array([[0.8, 0.2]]), {})  # once only
