#!/usr/bin/env bash
# One command for a GPU machine: build in release, then time the WGSL kernel on the baseline grid
# (8 s horizon, dt = 1 ms) for N = 6 and N = 32 chambers, each workgroup size, and 10^3..10^7
# instances, with the CPU backend (f32, up to 10^5 instances) beside it, then the shipped
# calibration, the per-instance horizons and the refined maps on the GPU. Writes
# results/bench-gpu/n<N>-wg<W>/bench.{json,png} and prints the
# table of instance-steps/s (results/bench-gpu/table.md).
#
#   scripts/gpu-bench.sh                        # everything, the most capable adapter
#   FRE_ADAPTER=h100 scripts/gpu-bench.sh       # pick an adapter by name
#   SIZES=1000,100000 WORKGROUPS=64 scripts/gpu-bench.sh   # fewer points
set -euo pipefail
cd "$(dirname "$0")/.."
[[ -n "${FRE:-}" ]] || cargo build --release --locked
out="${OUT:-results/bench-gpu}"
sizes="${SIZES:-1000,10000,100000,1000000,10000000}"
mkdir -p "$out"
for n in ${CHAMBERS:-6 32}; do
  # Other chamber counts with 9° arcs (the GPU tests' 32-chamber design): narrow enough that
  # arcs do not overlap.
  set_args=()
  if [[ "$n" != 6 ]]; then set_args=(--set "n_chambers=$n" --set "theta_pw_deg=9"); fi
  for wg in ${WORKGROUPS:-32 64 128 256}; do
    FRE_GPU_WORKGROUP="$wg" "${FRE:-${CARGO_TARGET_DIR:-target}/release/fre}" bench --gpu yes "${set_args[@]}" \
        --cpu f32 --sizes "${CPU_SIZES:-1000,10000,100000}" --gpu-sizes "$sizes" \
        --repeat "${REPEAT:-2}" --out "$out/n$n-wg$wg"
  done
done

# The table: one row per (N, workgroup size), one column per instance count.
python3 - "$out" <<'PY' | tee "$out/table.md"
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
runs = sorted(out.glob("n*-wg*/bench.json"))
rows, sizes = [], set()
for f in runs:
    b = json.loads(f.read_text())
    gpu = {p["instances"]: p["instance_steps_per_second"] for p in b["points"] if p["simd"] is None}
    cpu = {p["instances"]: p["instance_steps_per_second"] for p in b["points"] if p["simd"]}
    sizes |= set(gpu)
    rows.append((b["n_chambers"], b["gpu_workgroup_size"], gpu, cpu, b["gpu_adapter"]))
sizes = sorted(sizes)
print(f"GPU: {rows[0][4]}; instance-steps/s\n")
print("| N | workgroup | " + " | ".join(f"{s:,}" for s in sizes) + " |")
print("|---|---|" + "---|" * len(sizes))
for n, wg, gpu, cpu, _ in sorted(rows, key=lambda r: (r[0], r[1])):
    print(f"| {n} | {wg} | " + " | ".join(f"{gpu[s]:.3g}" if s in gpu else "–" for s in sizes) + " |")
for n in sorted({r[0] for r in rows}):
    cpu = next(r[3] for r in rows if r[0] == n)
    print(f"\ncpu-f32 beside it (N = {n}): " + ", ".join(f"{s:,}: {cpu[s]:.3g}" for s in sorted(cpu)))
PY

# The shipped calibration of the paper model on the GPU (1.53 million runs; ~5 min on the
# 2-core CPU in f64), timed; CALIBRATE=0 skips it. Writes results/bench-gpu/calibration/.
if [[ "${CALIBRATE:-1}" != "0" ]]; then
  start=$(date +%s)
  "${FRE:-${CARGO_TARGET_DIR:-target}/release/fre}" calibrate --backend gpu --model paper --quiet \
      --out "$out/calibration" | grep -E "calibrating|best of"
  echo "calibration wall time: $(( $(date +%s) - start )) s"
fi

# Per-instance horizons and refined maps on the GPU, side by side with their references
# (scripts/horizon-bench.sh, scripts/refine-bench.sh with BACKEND=gpu); ADAPTIVE=0 skips them.
# Writes results/bench-gpu/horizon-bench/ and results/bench-gpu/refine-bench/.
if [[ "${ADAPTIVE:-1}" != "0" ]]; then
  for bench in horizon-bench refine-bench; do
    BACKEND=gpu FRE="${FRE:-${CARGO_TARGET_DIR:-target}/release/fre}" OUT="$out/$bench" \
        "scripts/$bench.sh"
  done
fi
