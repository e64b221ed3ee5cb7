"""The examples of python/examples run (as CI runs them, in full), give the results committed
under results/python/ (they are seeded: pymoo, Optuna and SALib draw the same points, and fre
gives the same records), and the README quotes those results."""

import importlib.util
import json

import pytest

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
    assert got == json.loads((RESULTS / file).read_text()), (
        f"results/python/{file} is not what python/examples/{name}.py gives now: "
        "rerun scripts/regenerate-results.sh"
    )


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
