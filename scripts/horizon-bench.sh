#!/usr/bin/env bash
# Per-instance horizons measured on the regime map, side by side in one run: today's fixed
# 20 s; every instance to 80 s (`until: horizon`); and `until: settled` up to 80 s from 20 s and
# from 5 s. For each: wall time and peak memory of the whole `fre sweep` (GNU time), the
# instance-steps of the grid's runs (the boundary bisection's are beside them in
# summary.json), the share of cells settled, and how many cells' regimes differ from the 80 s
# fixed run. Writes results/horizon-bench/table.md (each sweep's folder under runs/, not
# committed).
#
#   scripts/horizon-bench.sh                 # CPU f64
#   BACKEND=gpu scripts/horizon-bench.sh     # on a GPU
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -n "${FRE:-}" ]] || cargo build --release --locked --quiet
fre="${FRE:-${CARGO_TARGET_DIR:-target}/release/fre}"
table="${OUT:-results/horizon-bench}"
out="$table/runs"
mkdir -p "$out"
backend="${BACKEND:-cpu}"
variants=(
  "fixed-20|"
  "fixed-80|\"horizon\": {\"until\": \"horizon\", \"max_s\": 80}"
  "settled-20-80|\"horizon\": {\"until\": \"settled\", \"min_s\": 20, \"max_s\": 80}"
  "settled-5-80|\"horizon\": {\"until\": \"settled\", \"min_s\": 5, \"max_s\": 80}"
)
for v in "${variants[@]}"; do
  name="${v%%|*}"; horizon="${v#*|}"
  python3 - "$name" "$horizon" "$out" <<'PY'
import json, os, sys
name, horizon, out = sys.argv[1:]
s = json.load(open("scenarios/regime_map.json"))
s["name"] = f"regime_map_{name.replace('-', '_')}"
# Relative to the scenario file, wherever OUT puts it.
s["extends"] = os.path.relpath("scenarios/baseline.json", out)
if horizon:
    s["sweep"]["horizon"] = json.loads("{" + horizon + "}")["horizon"]
json.dump(s, open(f"{out}/{name}.json", "w"), indent=1)
PY
  /usr/bin/time -f "%e %M" -o "$out/$name.time" \
    "$fre" sweep "$out/$name.json" --backend "$backend" --quiet --out "$out/$name" > /dev/null
done
python3 - "$out" <<'PY' | tee "$table/table.md"
import csv, json, sys
out = sys.argv[1]
names = ["fixed-20", "fixed-80", "settled-20-80", "settled-5-80"]
regimes = {n: [r["regime"] for r in csv.DictReader(open(f"{out}/{n}/records.csv"))] for n in names}
ref = regimes["fixed-80"]
print("| run | wall time | peak memory | instance-steps of the grid | share of fixed 80 s | of the ideal | settled | regimes unlike fixed 80 s |")
print("|---|---|---|---|---|---|---|---|")
for n in names:
    s = json.load(open(f"{out}/{n}/summary.json"))
    wall, kb = open(f"{out}/{n}.time").read().split()
    h = s.get("horizon")
    steps = h["cost"]["instance_steps"] if h else s["instances"] * round(s["horizon_s"] / s["provenance"]["params"]["dt"])
    fixed80 = s["instances"] * round(80 / s["provenance"]["params"]["dt"])
    differ = sum(a != b for a, b in zip(regimes[n], ref))
    # The ideal: each instance exactly its own final horizon's steps (from its record).
    dt = s["provenance"]["params"]["dt"]
    ideal = sum(round(float(r.get("t_end_s") or s["horizon_s"]) / dt) for r in csv.DictReader(open(f"{out}/{n}/records.csv")))
    print(f"| {n} | {float(wall):.1f} s | {int(kb) / 1024:.0f} MiB | {steps:.3e} | {100 * steps / fixed80:.0f} % | {steps / ideal:.2f} × | {100 * s['settled_share']:.1f} % | {differ} of {len(ref)} |")
PY
