#!/usr/bin/env bash
# One command for a GPU machine: build in release, then time the WGSL kernel on the baseline
# grid at 10^3..10^6 instances (8 s horizon, dt = 1 ms), with the CPU backend (f32) beside it
# for comparison. Prints the table; writes results/bench-gpu/bench.{json,png}.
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
