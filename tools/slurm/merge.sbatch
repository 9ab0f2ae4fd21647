#!/usr/bin/env bash
# The merge after every shard of the array succeeded (submitted by tools/slurm/submit.sh with
# --dependency=afterok:ARRAY). Arguments: SHARDS PARTS_DIR OUT OTSIMU [merge options...].
#SBATCH --job-name=otsimu-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
shards=$1 parts=$2 out=$3 otsimu=$4
shift 4
args=()
for ((i = 0; i < shards; i++)); do args+=("$parts/$i"); done
exec "$otsimu" merge "${args[@]}" --quiet --out "$out" "$@"
