"""NSGA-II over the governor's gains (Kp, Kd) on the gains scenario's conditions, against the
grid's Pareto front: does a search find the front the 9 × 8 grid finds, with how many runs?

Each generation is one fre ensemble (``fre.Problem``); the grid is ``fre.sweep`` of the same
scenario. Both fronts are over the feasible (steady) runs, in (E_ctrl, ε_ω), both minimised;
each front's hypervolume is measured against the same reference point (1.1 × the worst of
either front in each objective), so the larger covers more of the trade-off.

    python3 python/examples/nsga2_gains.py            # writes results/python/nsga2_gains.json
"""

import argparse
import json
from pathlib import Path

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

import fre

REPO = Path(__file__).resolve().parents[2]
GAINS = REPO / "scenarios" / "gains.json"


def front(F):
    """The non-dominated rows of F."""
    return F[NonDominatedSorting().do(F, only_non_dominated_front=True)]


def main(out: Path, pop: int, generations: int, seed: int) -> dict:
    grid = fre.sweep(GAINS)
    steady = np.array(grid.column("regime").to_pylist()) == "steady"
    G = np.column_stack([grid.column(c).to_numpy() for c in ("e_em_J", "eps_omega_rad_s")])
    grid_front = front(G[steady])

    problem = fre.Problem(["kp", "kd"], GAINS)
    res = minimize(problem, NSGA2(pop_size=pop), ("n_gen", generations), seed=seed, verbose=False)
    feasible = res.pop.get("G")[:, 0] <= 0
    search_front = front(res.pop.get("F")[feasible])

    both = np.vstack([grid_front, search_front])
    reference = 1.1 * both.max(axis=0)
    hv = HV(ref_point=reference)
    result = {
        "scenario": "scenarios/gains.json",
        "objectives": ["e_em_J", "eps_omega_rad_s"],
        "reference_point": reference.tolist(),
        "grid": {
            "runs": grid.num_rows,
            "feasible": int(steady.sum()),
            "front": len(grid_front),
            "hypervolume": float(hv(grid_front)),
        },
        "nsga2": {
            "runs": int(res.algorithm.evaluator.n_eval),
            "population": pop,
            "generations": generations,
            "seed": seed,
            "front": len(search_front),
            "hypervolume": float(hv(search_front)),
            "front_points": sorted(
                (dict(zip(["kp", "kd"], map(float, x)), e=float(f[0]), eps=float(f[1]))
                 for x, f in zip(res.pop.get("X")[feasible], res.pop.get("F")[feasible])
                 if any(np.array_equal(f, g) for g in search_front)),
                key=lambda r: r["e"],
            ),
        },
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "nsga2_gains.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "results" / "python")
    ap.add_argument("--pop", type=int, default=24)
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    r = main(a.out, a.pop, a.generations, a.seed)
    print(
        f"grid: {r['grid']['runs']} runs, front of {r['grid']['front']}, hypervolume "
        f"{r['grid']['hypervolume']:.4g}; NSGA-II: {r['nsga2']['runs']} runs, front of "
        f"{r['nsga2']['front']}, hypervolume {r['nsga2']['hypervolume']:.4g}"
    )
