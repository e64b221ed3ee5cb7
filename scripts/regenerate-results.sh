#!/usr/bin/env bash
# Regenerates everything under results/ that the README and docs/ show, from the shipped scenarios, on
# the CPU backend in f64 (the Python examples need the package installed, the explorer's picture
# chromium). Run from the repository root. The calibration's two searches take
# minutes (6 on the AMD machine without AVX-512); pass --no-calibrate to keep the committed
# calibration and scenarios. The rest takes about 11 minutes on the AMD machine, most of it the
# 117 810-instance design space and the 118 272-instance structure question, and their
# decisions (every unsettled cell run longer, every design rerun at dt/2).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
fre=${CARGO_TARGET_DIR:-target}/release/fre  # where cargo build put it
if [[ "${1:-}" != "--no-calibrate" ]]; then
  # Rewrites scenarios/baseline.json and scenarios/amended.json with the best fits.
  "$fre" calibrate scenarios/calibration.json --backend cpu --write-baseline --quiet
fi
"$fre" params --update-readme docs/guide.md
"$fre" run --backend cpu
for s in gains source_sweep load_sweep regime_map design_space governors; do
  "$fre" sweep "scenarios/$s.json" --backend cpu --quiet
done
"$fre" reproduce --backend cpu --update-readme docs/reproduction.md
# The Python package's examples (pymoo, Optuna, SALib; seeded), on the installed package
# (pip install ./python -r python/requirements-ci.txt), into results/python/.
for e in nsga2_gains optuna_batches salib_sobol_speed; do
  python3 "python/examples/$e.py"
done
# The README's picture of the explorer: design_space's page, headless.
chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1300,1000 \
  --virtual-time-budget=60000 --user-data-dir="$(mktemp -d)" \
  --screenshot="$PWD/results/design_space/explorer.png" \
  "file://$PWD/results/design_space/explorer.html" 2>/dev/null
# The sections of the README and docs/*.md that quote the sweeps' summaries (the shipped sweeps' table, the
# decision's headline, the maps' boundaries).
"$fre" readme
