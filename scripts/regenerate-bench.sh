#!/usr/bin/env bash
# Regenerates the Throughput figures of docs/performance.md (9 minutes on a 2-core development machine with
# AVX-512, about 20 on one without; run it on an idle machine, one step after the other):
#   results/bench/        fre bench: the baseline grid at 10^3..10^6 instances on the SIMD path
#                         this process picks, lavapipe (or the GPU present) at 10^3 and 10^4, and
#                         whole sweeps of 10^4..10^6 instances (wall time, peak memory)
#   results/bench-simd/   every SIMD path this processor has, at 10^4 and 10^5 instances
#   results/peers/        fre against the Numba and NumPy peers of benches/peers/, same grid,
#                         same run (needs python3 with numpy and numba)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
fre=${CARGO_TARGET_DIR:-target}/release/fre  # where cargo build put it
"$fre" bench --sizes 1000,10000,100000,1000000 --gpu auto --gpu-sizes 1000,10000 \
    --scaling 10000,100000,1000000 --repeat 2 --out results/bench
"$fre" bench --sizes 10000,100000 --simd all --gpu no --repeat 2 --out results/bench-simd
python3 benches/peers/bench.py --fre "$fre" --sizes 10000,100000 --out results/peers/peers.json
