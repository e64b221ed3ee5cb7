"""Which open parameters move the paper's Section 10.1 speed claim most? A Sobol analysis with
SALib: SALib samples the open parameters (those the paper leaves open, which `fre calibrate`
fitted: provenance "open" in fre's table) within ±10 % of the baseline's calibrated values, fre
evaluates the whole sample as one ensemble, and SALib computes the indices of the claim's
measure, max |ω − ω_target| over [5T/8, T] (``late_speed_dev_max_rad_s``; the claim: ≤ 0.4).

    python3 python/examples/salib_sobol_speed.py      # writes results/python/sobol_speed.{json,md}
"""

import argparse
import json
from pathlib import Path

import numpy as np
from SALib.analyze import sobol as analyze
from SALib.sample import sobol as sample

import fre

REPO = Path(__file__).resolve().parents[2]
MEASURE = "late_speed_dev_max_rad_s"
SPREAD = 0.10


def main(out: Path, n: int, seed: int) -> dict:
    base = fre.base()
    names = [r["name"] for r in fre.params() if r["provenance"] == "open"]
    bounds = [sorted([base[k] * (1 - SPREAD), base[k] * (1 + SPREAD)]) for k in names]
    problem = {"num_vars": len(names), "names": names, "bounds": bounds}
    X = sample.sample(problem, n, calc_second_order=False, seed=seed)
    records = fre.evaluate(X, columns=names)  # the whole sample: one fre ensemble
    Y = records.column(MEASURE).to_numpy()
    if not np.all(np.isfinite(Y)):
        raise SystemExit(f"{int((~np.isfinite(Y)).sum())} runs did not finish")
    S = analyze.analyze(problem, Y, calc_second_order=False, seed=seed)
    rows = sorted(
        (
            {"param": k, "S1": float(S["S1"][i]), "S1_conf": float(S["S1_conf"][i]),
             "ST": float(S["ST"][i]), "ST_conf": float(S["ST_conf"][i]),
             "baseline": base[k], "unit": next(r["unit"] for r in fre.params() if r["name"] == k)}
            for i, k in enumerate(names)
        ),
        key=lambda r: -r["ST"],
    )
    result = {
        "measure": MEASURE,
        "claim": "10.1: after t = 5 s the speed stays within 0.4 rad/s of ω_target",
        "spread": SPREAD,
        "n": n,
        "runs": len(Y),
        "seed": seed,
        "measure_range": [float(Y.min()), float(Y.max())],
        "claim_met_share": float((Y <= 0.4).mean()),
        "indices": rows,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "sobol_speed.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        f"Sobol indices of `{MEASURE}` (the 10.1 speed claim's measure) over the {len(names)} open "
        f"parameters, each within ±{SPREAD:.0%} of the baseline: {len(Y)} runs (N = {n}); the "
        f"claim (≤ 0.4 rad/s) holds in {result['claim_met_share']:.1%} of them.",
        "",
        "| parameter | baseline | S1 | ST |",
        "|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['param']}` | {r['baseline']:.4g} {r['unit']} | {r['S1']:.3f} ± {r['S1_conf']:.3f} "
            f"| {r['ST']:.3f} ± {r['ST_conf']:.3f} |"
        )
    (out / "sobol_speed.md").write_text("\n".join(lines) + "\n")
    return result


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "results" / "python")
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    r = main(a.out, a.n, a.seed)
    top = ", ".join(f"{x['param']} (ST {x['ST']:.2f})" for x in r["indices"][:3])
    print(f"{r['runs']} runs; the claim holds in {r['claim_met_share']:.1%}; most influential: {top}")
