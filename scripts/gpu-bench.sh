#!/usr/bin/env bash
# One command for a GPU machine: build in release, then time the WGSL kernel on the baseline
# grid at 10^3..10^6 instances (8 s horizon, dt = 1 ms), with the CPU backend (f32) beside it
# for comparison, then the shipped calibration on the GPU. Prints the table; writes
# results/bench-gpu/bench.{json,png} and results/bench-gpu/calibration/.
#
#   scripts/gpu-bench.sh                    # every size, the most capable adapter
#   FRE_ADAPTER=h100 scripts/gpu-bench.sh   # pick an adapter by name
#   SIZES=1000,10000 scripts/gpu-bench.sh   # fewer sizes
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
./target/release/fre bench --gpu yes \
    --sizes "${SIZES:-1000,10000,100000,1000000}" \
    --cpu "${CPU:-f32}" \
    --repeat "${REPEAT:-2}" \
    --out "${OUT:-results/bench-gpu}"

# The shipped calibration of the paper model on the GPU (1.53 million runs; ~5 min on the
# 2-core CPU in f64), timed; CALIBRATE=0 skips it. Writes results/bench-gpu/calibration/.
if [[ "${CALIBRATE:-1}" != "0" ]]; then
  start=$(date +%s)
  ./target/release/fre calibrate --backend gpu --model paper --quiet \
      --out "${OUT:-results/bench-gpu}/calibration" | grep -E "calibrating|best of"
  echo "calibration wall time: $(( $(date +%s) - start )) s"
fi
