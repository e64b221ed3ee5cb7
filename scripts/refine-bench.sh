#!/usr/bin/env bash
# Map refinement measured on the regime map refined 3 levels (51 × 40 → 401 × 313), side by
# side in one run: the full finest grid (`min_level: 3`, every point run) and the refined map
# (`levels: 3`), each at today's fixed 20 s and until settled from 20 s up to 80 s. For each:
# wall time and peak memory of the whole `fre sweep` (GNU time), runs and instance-steps, and
# for the refined maps the share of the finest grid's points whose regime agrees with the full
# grid's at the same horizon, and how many of the rest lie beside a regime change of the full
# grid (one of their 8 neighbours has another regime); and the refined map at 20 s again as two
# shards run at once and merged (refined-20-shards: its records and maps must be the whole
# run's, byte for byte, or the script fails). Writes results/refine-bench/table.md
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
# The refined map as a 2-task job array on this machine: both shards at once into one folder,
# sharing each round's points, then the merge; its products must be the whole run's.
if [[ -z "${TABLE_ONLY:-}" ]]; then
  rm -rf "$out/refined-20-shards"
  /usr/bin/time -f "%e %M" -o "$out/refined-20-shards.time" bash -c '
    for i in 0 1; do "$1" sweep "$2" --backend "$3" --quiet --out "$4" --shard $i/2 > /dev/null & done
    wait
    "$1" merge "$4" --quiet --out "$4/merged" > /dev/null' _ \
    "$fre" "$out/refined-20.json" "$backend" "$out/refined-20-shards"
fi
for f in records.csv map.csv map_boundaries.csv; do
  cmp "$out/refined-20/$f" "$out/refined-20-shards/merged/$f"
done
cp "$out/refined-20/regimes.png" "$table/regimes.png"
python3 - "$out" <<'PY' | tee "$table/table.md"
import csv, json, sys
out = sys.argv[1]

# Where each run's products are (the sharded run's are its merge's).
folder = {"refined-20-shards": "refined-20-shards/merged"}

def grid(name):
    rows = list(csv.DictReader(open(f"{out}/{folder.get(name, name)}/map.csv")))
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
                   ("refined-20-shards", "full-20"),
                   ("full-settled", "full-settled"), ("refined-settled", "full-settled")]:
    s = json.load(open(f"{out}/{folder.get(name, name)}/summary.json"))
    r = s["refine"]
    whole = json.load(open(f"{out}/{full}/summary.json"))["refine"]["instance_steps"]
    wall, kb = open(f"{out}/{name}.time").read().split()
    agree, beside = agreement(name, full) if name != full else ("(the reference)", "")
    print(f"| {name} | {float(wall):.1f} s | {int(kb) / 1024:.0f} MiB | {r['runs']} of {r['full_grid_runs']} "
          f"| {r['instance_steps']:.3e} | {100 * r['instance_steps'] / whole:.1f} % | {agree} | {beside} |")
PY
