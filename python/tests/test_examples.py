"""The examples of python/examples run (as CI runs them, in full), give the results committed
under results/python/ (they are seeded: pymoo, Optuna and SALib draw the same points, and fre
gives the same records), and the README quotes those results.

Two comparisons, because two kinds of arithmetic are in an example's output:

- fre's records are bit-identical on every SIMD path (tests/simd_paths.rs), so the objectives
  fre gives at the committed designs are compared exactly: fre.evaluate of the committed
  (kp, kd) of NSGA-II's front gives the committed (E_ctrl, ε_ω) to the bit.
- The optimisers' own arithmetic (NumPy's and pymoo's, Optuna's samplers, SALib's estimators)
  runs on whatever SIMD path NumPy picks at run time: an AVX-512 and an AVX2 machine differ in
  the last digit of a drawn kp (issue 40). A rerun is compared with the committed file within
  REL_TOL relative (ABS_TOL near zero) in every float, exactly in every count, name and key.
  1e-9 is ~10^7 ulp: room for a few ulp of drift carried through 20 generations of
  selection, and far below any difference a changed seed, sampler or model would make (those
  move the results in the first digits, or change the counts).
"""

import importlib.util
import json
import math

import pytest

import fre

from conftest import REPO

EXAMPLES = REPO / "python" / "examples"
RESULTS = REPO / "results" / "python"


def example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(
    "name, args, file",
    [
        ("nsga2_gains", dict(pop=24, generations=20, seed=1), "nsga2_gains.json"),
        ("optuna_batches", dict(batches=8, batch=16, seed=1), "optuna_batches.json"),
        ("salib_sobol_speed", dict(n=512, seed=1), "sobol_speed.json"),
    ],
)
def test_each_example_gives_its_committed_results(tmp_path, name, args, file):
    pytest.importorskip({"nsga2_gains": "pymoo", "optuna_batches": "optuna"}.get(name, "SALib"))
    example(name).main(tmp_path, **args)
    got = json.loads((tmp_path / file).read_text())
    differences = list(differ(json.loads((RESULTS / file).read_text()), got))
    assert not differences, (
        f"results/python/{file} is not what python/examples/{name}.py gives now "
        f"(beyond {REL_TOL:g} relative): {differences[:5]}; rerun scripts/regenerate-results.sh"
    )


REL_TOL = 1e-9
ABS_TOL = 1e-12


def differ(want, got, at="$"):
    """Where `got` is not `want`: floats within REL_TOL (ABS_TOL near zero), the rest exactly
    (an int is not a float: a count stays a count)."""
    if isinstance(want, float) and isinstance(got, float):
        if not math.isclose(want, got, rel_tol=REL_TOL, abs_tol=ABS_TOL):
            yield f"{at}: {want!r} → {got!r}"
    elif isinstance(want, dict) and isinstance(got, dict):
        if want.keys() != got.keys():
            yield f"{at}: keys {sorted(want)} → {sorted(got)}"
        else:
            for k in want:
                yield from differ(want[k], got[k], f"{at}.{k}")
    elif isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            yield f"{at}: {len(want)} items → {len(got)}"
        else:
            for i, (w, g) in enumerate(zip(want, got)):
                yield from differ(w, g, f"{at}[{i}]")
    elif type(want) is not type(got) or want != got:
        yield f"{at}: {want!r} → {got!r}"


@pytest.mark.parametrize("want, got, same", [
    (1.0, 1.0 + 1e-12, True),
    (1.0, 1.0 + 1e-6, False),
    (0.0, 1e-13, True),
    (3, 3.0, False),
    ({"a": [1, 2.0]}, {"a": [1, 2.0 * (1 + 1e-11)]}, True),
    ({"a": [1, 2.0]}, {"a": [1, 2.0, 3.0]}, False),
    ({"a": 1}, {"b": 1}, False),
    ("steady", "stall", False),
])
def test_the_comparison_tells_drift_from_change(want, got, same):
    assert (not list(differ(want, got))) == same


def test_fre_gives_the_committed_objectives_at_the_committed_designs_exactly():
    r = json.loads((RESULTS / "nsga2_gains.json").read_text())
    front = r["nsga2"]["front_points"]
    assert front, "the committed front is not empty"
    records = fre.evaluate(
        {"kp": [p["kp"] for p in front], "kd": [p["kd"] for p in front]},
        base=REPO / r["scenario"],
    )
    e = records.column("e_em_J").to_pylist()
    eps = records.column("eps_omega_rad_s").to_pylist()
    assert [(p["e"], p["eps"]) for p in front] == list(zip(e, eps))


def test_nsga2_finds_at_least_the_grid_s_front():
    r = json.loads((RESULTS / "nsga2_gains.json").read_text())
    # The search is over the grid's own box; its front should cover the grid's trade-off.
    assert r["nsga2"]["hypervolume"] >= r["grid"]["hypervolume"]


def test_the_readme_quotes_the_examples_results():
    readme = (REPO / "README.md").read_text()
    r = json.loads((RESULTS / "nsga2_gains.json").read_text())
    for side in ("grid", "nsga2"):
        assert f"{r[side]['hypervolume']:.1f}" in readme, side
    s = json.loads((RESULTS / "sobol_speed.json").read_text())
    top = s["indices"][0]
    assert f"`{top['param']}`" in readme and f"{top['ST']:.2f}" in readme
