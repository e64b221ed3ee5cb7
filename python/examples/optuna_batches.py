"""An Optuna ask/tell loop that hands fre each batch of trials as one ensemble: a multi-objective
study of the gains (Kp, Kd) on the gains scenario, minimising (E_ctrl, ε_ω), with infeasible
(not steady) runs told as failed so that the sampler learns where the engine works.

    python3 python/examples/optuna_batches.py         # writes results/python/optuna_batches.json
"""

import argparse
import json
from pathlib import Path

import numpy as np
import optuna

import fre

REPO = Path(__file__).resolve().parents[2]
GAINS = REPO / "scenarios" / "gains.json"


def main(out: Path, batches: int, batch: int, seed: int) -> dict:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        directions=["minimize", "minimize"],
        sampler=optuna.samplers.NSGAIISampler(population_size=batch, seed=seed),
    )
    ensembles = []
    for _ in range(batches):
        trials = [study.ask() for _ in range(batch)]
        points = {
            "kp": [t.suggest_float("kp", 0.2, 1.8) for t in trials],
            "kd": [t.suggest_float("kd", 0.0, 0.35) for t in trials],
        }
        records = fre.evaluate(points, base=GAINS)  # the whole batch: one fre ensemble
        regimes = records.column("regime").to_pylist()
        e = records.column("e_em_J").to_numpy()
        eps = records.column("eps_omega_rad_s").to_numpy()
        for t, regime, a, b in zip(trials, regimes, e, eps):
            if regime == "steady":
                study.tell(t, [float(a), float(b)])
            else:
                study.tell(t, state=optuna.trial.TrialState.FAIL)
        ensembles.append(regimes.count("steady"))
    best = sorted(study.best_trials, key=lambda t: t.values[0])
    result = {
        "scenario": "scenarios/gains.json",
        "sampler": f"NSGAIISampler(population_size={batch}, seed={seed})",
        "batches": batches,
        "batch": batch,
        "steady_per_batch": ensembles,
        "trials": len(study.trials),
        "pareto_trials": [
            {"kp": t.params["kp"], "kd": t.params["kd"], "e": t.values[0], "eps": t.values[1]}
            for t in best
        ],
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "optuna_batches.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "results" / "python")
    ap.add_argument("--batches", type=int, default=8)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    r = main(a.out, a.batches, a.batch, a.seed)
    print(
        f"{r['trials']} trials in {r['batches']} ensembles of {r['batch']}: steady per batch "
        f"{r['steady_per_batch']}, Pareto front of {len(r['pareto_trials'])}"
    )
