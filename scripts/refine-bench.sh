#!/usr/bin/env bash
# Map refinement measured on the regime map refined 3 levels (51 × 40 → 401 × 313), side by
# side in one run: the full finest grid (`min_level: 3`, every point run) and the refined map
# (`levels: 3`), each at today's fixed 20 s and until settled from 20 s up to 80 s. For each:
# wall time and peak memory of the whole `fre sweep` (GNU time), runs and instance-steps, and
# for the refined maps the share of the finest grid's points whose regime agrees with the full
# grid's at the same horizon, and how many of the rest lie beside a regime change of the full
# grid (one of their 8 neighbours has another regime). Writes results/refine-bench/table.md
# and the refined map's figure (regimes.png); each sweep's folder under runs/, not committed.
#
#   scripts/refine-bench.sh                 # CPU f64 (the full grid until settled takes ~10 min
#                                           # on 2 cores)
#   BACKEND=gpu scripts/refine-bench.sh     # on a GPU
#   TABLE_ONLY=1 scripts/refine-bench.sh    # the table again from the runs already there
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -n "${FRE:-}" ]] || cargo build --release --locked --quiet
fre="${FRE:-${CARGO_TARGET_DIR:-target}/release/fre}"
table="${OUT:-results/refine-bench}"
out="$table/runs"
mkdir -p "$out"
backend="${BACKEND:-cpu}"
settled='{"until": "settled", "min_s": 20, "max_s": 80}'
variants=(
  "full-20|{\"levels\": 3, \"min_level\": 3}|"
  "refined-20|{\"levels\": 3}|"
  "full-settled|{\"levels\": 3, \"min_level\": 3}|$settled"
  "refined-settled|{\"levels\": 3}|$settled"
)
for v in "${variants[@]}"; do
  [[ -z "${TABLE_ONLY:-}" ]] || break
  IFS='|' read -r name refine horizon <<<"$v"
  python3 - "$name" "$refine" "$horizon" "$out" <<'PY'
import json, os, sys
name, refine, horizon, out = sys.argv[1:]
s = json.load(open("scenarios/regime_map.json"))
s["name"] = f"regime_map_{name.replace('-', '_')}"
# Relative to the scenario file, wherever OUT puts it.
s["extends"] = os.path.relpath("scenarios/baseline.json", out)
s["sweep"]["refine"] = json.loads(refine)
if horizon:
    s["sweep"]["horizon"] = json.loads(horizon)
json.dump(s, open(f"{out}/{name}.json", "w"), indent=1)
PY
  /usr/bin/time -f "%e %M" -o "$out/$name.time" \
    "$fre" sweep "$out/$name.json" --backend "$backend" --quiet --out "$out/$name" > /dev/null
done
cp "$out/refined-20/regimes.png" "$table/regimes.png"
python3 - "$out" <<'PY' | tee "$table/table.md"
import csv, json, sys
out = sys.argv[1]

def grid(name):
    rows = list(csv.DictReader(open(f"{out}/{name}/map.csv")))
    xs = sorted({float(r["t_source"]) for r in rows})
    ys = sorted({float(r["tau0"]) for r in rows})
    xi, yi = {v: i for i, v in enumerate(xs)}, {v: j for j, v in enumerate(ys)}
    return {(xi[float(r["t_source"])], yi[float(r["tau0"])]): r["regime"] for r in rows}

def agreement(name, full):
    mine, ref = grid(name), grid(full)
    off = [p for p in ref if mine[p] != ref[p]]
    beside = sum(
        any(ref.get((i + a, j + b), ref[(i, j)]) != ref[(i, j)]
            for a in (-1, 0, 1) for b in (-1, 0, 1))
        for i, j in off)
    return f"{100 * (1 - len(off) / len(ref)):.2f} %", f"{beside} of {len(off)}"

print("| run | wall time | peak memory | runs | instance-steps | share of the whole grid's at the same horizon | agrees with the whole grid | disagreements beside a whole-grid change |")
print("|---|---|---|---|---|---|---|---|")
for name, full in [("full-20", "full-20"), ("refined-20", "full-20"),
                   ("full-settled", "full-settled"), ("refined-settled", "full-settled")]:
    s = json.load(open(f"{out}/{name}/summary.json"))
    r = s["refine"]
    whole = json.load(open(f"{out}/{full}/summary.json"))["refine"]["instance_steps"]
    wall, kb = open(f"{out}/{name}.time").read().split()
    agree, beside = agreement(name, full) if name != full else ("(the reference)", "")
    print(f"| {name} | {float(wall):.1f} s | {int(kb) / 1024:.0f} MiB | {r['runs']} of {r['full_grid_runs']} "
          f"| {r['instance_steps']:.3e} | {100 * r['instance_steps'] / whole:.1f} % | {agree} | {beside} |")
PY
