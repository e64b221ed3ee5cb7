#!/usr/bin/env bash
# A sharded fre sweep as a Slurm job array: one task per shard, each running its index range
# of the grid into one shared folder; then `fre merge` builds the sweep's products.
#
#   sbatch --array=0-15 scripts/slurm/sweep-array.sbatch scenarios/design_space.json /shared/ds
#   # ... when every task has finished (or as a dependent job: sbatch --dependency=afterok:JOBID)
#   fre merge /shared/ds                  # products in /shared/ds/merged/
#
# fre reads the shard from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, so the array must be
# 0-(N-1) without a step (fre refuses other shapes). A retried or preempted task rewrites only
# its own part and manifest. If `fre merge` reports missing shards it prints them as a ready
# list: resubmit with `sbatch --array=3,17-19,42 ...`. Real clusters often cap arrays at
# MaxArraySize = 1001 tasks: use fewer, larger shards, not one task per point.
#
# CPU partition (every core of the node to one fre process, rayon splits the chunk):
#SBATCH --job-name=fre-sweep
#SBATCH --partition=cpu
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=32
#SBATCH --time=02:00:00
#SBATCH --output=fre-sweep-%A_%a.out
#
# GPU partition instead: one GPU per task, the kernel in f32. Replace the partition and add
#   #SBATCH --partition=gpu
#   #SBATCH --gpus-per-task=1
# and set BACKEND=gpu below. With several GPUs per task (one process per GPU), run one fre per
# GPU on sub-shards, e.g. 4 GPUs: `--shard $((4*SLURM_ARRAY_TASK_ID+g))/$((4*SLURM_ARRAY_TASK_COUNT))
# --adapter-index $g` for g in 0..3 (or SLURM_LOCALID under srun; GNU parallel's {%} minus 1).
set -euo pipefail
scenario=${1:?usage: sbatch --array=0-(N-1) sweep-array.sbatch SCENARIO OUT_DIR}
out=${2:?usage: sbatch --array=0-(N-1) sweep-array.sbatch SCENARIO OUT_DIR}
backend=${BACKEND:-cpu}
fre=${FRE:-fre}
"$fre" sweep "$scenario" --backend "$backend" --quiet --out "$out"
