#!/usr/bin/env bash
# One array task = one shard of an otsimu sweep or bench (submitted by tools/slurm/submit.sh).
# Arguments: SHARDS PARTS_DIR OTSIMU COMMAND ARGS...; the task computes shard
# $SLURM_ARRAY_TASK_ID/SHARDS into PARTS_DIR/$SLURM_ARRAY_TASK_ID/part.otsimu.
#SBATCH --job-name=otsimu-shard
#SBATCH --cpus-per-task=1
set -euo pipefail
shards=$1 parts=$2 otsimu=$3
shift 3
i=${SLURM_ARRAY_TASK_ID:?not an array task}
exec "$otsimu" "$@" --shard "$i/$shards" --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet --out "$parts/$i"
