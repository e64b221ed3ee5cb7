#!/usr/bin/env bash
# Regenerates everything under results/ that the README shows, from the shipped scenarios, on
# the CPU backend in f64. Run from the repository root. 4 minutes on the 2-core machine with
# AVX-512, 3 of them the calibration (its two searches took 6 minutes on the AMD machine
# without AVX-512); pass --no-calibrate to keep the committed calibration and scenarios (then
# about a minute, most of it the 117 810-instance design space at 20 s).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
fre=${CARGO_TARGET_DIR:-target}/release/fre  # where cargo build put it
if [[ "${1:-}" != "--no-calibrate" ]]; then
  # Rewrites scenarios/baseline.json and scenarios/amended.json with the best fits.
  "$fre" calibrate scenarios/calibration.json --backend cpu --write-baseline --quiet
fi
"$fre" params --update-readme README.md
"$fre" run --backend cpu
for s in gains source_sweep load_sweep regime_map design_space; do
  "$fre" sweep "scenarios/$s.json" --backend cpu --quiet
done
"$fre" reproduce --backend cpu --update-readme README.md
