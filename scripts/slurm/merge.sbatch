#!/usr/bin/env bash
#SBATCH --job-name=procamsim-merge
#SBATCH --cpus-per-task=1
# Joins the shards scripts/slurm/sweep.sbatch wrote (DIR/shard-1 .. DIR/shard-N)
# into DIR/merged. Submitted by scripts/slurm/submit after the array
# (--dependency=afterok), so it runs only when every shard succeeded.
#   sbatch scripts/slurm/merge.sbatch DIR N [PROCAMSIM]
set -euo pipefail
dir="$1" n="$2" procamsim="${3:-build/bin/procamsim}"
shards=()
for k in $(seq 1 "$n"); do shards+=("$dir/shard-$k"); done
exec "$procamsim" --no-progress merge "${shards[@]}" --out "$dir/merged"
