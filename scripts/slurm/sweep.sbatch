#!/usr/bin/env bash
#SBATCH --job-name=procamsim-sweep
#SBATCH --cpus-per-task=1
# One shard of a procamsim sweep per array task, into DIR/shard-K (K = the
# task's id); scripts/slurm/merge.sbatch then joins them (byte-identical to a
# one-process run). Submit both with scripts/slurm/submit.
#   sbatch --array=1-N scripts/slurm/sweep.sbatch SWEEP.yaml DIR [PROCAMSIM]
# A task killed or requeued runs again over what its shard has: finished
# units are kept and skipped.
set -euo pipefail
sweep="$1" dir="$2" procamsim="${3:-build/bin/procamsim}"
k="${SLURM_ARRAY_TASK_ID:?run as an array task: sbatch --array=1-N}"
n="${SLURM_ARRAY_TASK_COUNT:?run as an array task: sbatch --array=1-N}"
# Task ids start at the array's minimum: count from it (--array=1-N or 0-(N-1)).
k=$(( k - ${SLURM_ARRAY_TASK_MIN:-1} + 1 ))
mkdir -p "$dir"
exec "$procamsim" --progress sweep "$sweep" --out "$dir/shard-$k" --shard "$k/$n" \
  --threads "${SLURM_CPUS_PER_TASK:-1}"
