#!/usr/bin/env bash
# Instructions per instance-step of the CPU backend's time loop, counted by valgrind's callgrind
# (exact and repeatable, unlike a timing on a shared machine; needs `apt-get install valgrind`):
#
#   scripts/step-cost.sh [--set NAME=VALUE ...]
#
# Runs one batch of the baseline grid (as many instances as the batch has lanes) single-threaded
# under callgrind, in f32 and in f64, on the SIMD path this process picks ($FRE_SIMD, else the
# widest that valgrind emulates: AVX2 at most), and divides the instructions executed inside the
# path's batch entry (`integrate_f32`/`integrate_f64`, or `run_batch` for the portable vectors:
# the step loop and all it inlines) by the
# batch's instance-steps. Extra arguments go to `fre bench` (e.g. --set n_chambers=32).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "step-cost.sh: needs valgrind (apt-get install valgrind)" >&2; exit 1; }
cargo build --release --quiet
fre=${CARGO_TARGET_DIR:-target}/release/fre  # where cargo build put it
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for precision in f32 f64; do
    # One batch: as many instances as the path steps side by side, which fre bench records.
    # Probed under valgrind, whose processor (no AVX-512) picks the path the count will run.
    valgrind --tool=none -q "$fre" bench --sizes 1 --cpu "$precision" --gpu no \
        --out "$tmp/probe" "$@" >"$tmp/probe.log" 2>&1 || { cat "$tmp/probe.log" >&2; exit 1; }
    read -r simd lanes < <(python3 -c "import json; p = json.load(open('$tmp/probe/bench.json'))['points'][0]; print(p['simd'], p['batch_lanes'])")
    # The portable path's loop is inlined into run_batch (which then holds only that batch).
    entry=$([ "$simd" = sse2 ] || [ "$simd" = neon ] && echo "SimdPath::run_batch" ||
        echo "$simd::integrate_$precision")
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" \
        "$fre" bench --sizes "$lanes" --cpu "$precision" --gpu no --out "$tmp/b" "$@" \
        >"$tmp/log" 2>&1
    steps=$(python3 -c "import json; print(json.load(open('$tmp/b/bench.json'))['points'][0]['steps'])")
    instructions=$(callgrind_annotate --inclusive=yes "$tmp/cg" 2>/dev/null |
        grep -E "fre::cpu::simd::.*$entry( |$)" | head -1 | awk '{gsub(",", "", $1); print $1}' || true)
    [ -n "$instructions" ] || { echo "step-cost.sh: no count for $entry" >&2; exit 1; }
    python3 -c "print(f'cpu-$precision ($simd): {$instructions / ($lanes * $steps):.1f} instructions per instance-step ({$instructions} over $lanes instances x $steps steps)')"
    rm -f "$tmp/cg"
done
