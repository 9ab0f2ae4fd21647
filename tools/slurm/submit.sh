#!/usr/bin/env bash
# Submits an otsimu sweep (or bench) to Slurm as a job array, one array task per shard, and a
# merge job that runs when every shard has succeeded. Prints the two job ids.
#
#   tools/slurm/submit.sh [--wait] [--sbatch "OPTIONS"] SHARDS OUT OTSIMU COMMAND ARGS...
#   tools/slurm/submit.sh 16 out/sweep build/otsimu sweep scenarios/paper/table5.yaml \
#       --grid occlusion.window_s=5,10 --grid ots.rate_hz=10,20 --runs 200
#
# The parts go to OUT.parts/I (and the tasks' logs to OUT.parts/slurm-*.out), the merged result
# to OUT (summary.json, runs.csv, plots/). Paths must be visible from the compute nodes (a shared
# file system); they are made absolute here. --wait blocks until the merge has finished and
# returns its exit status. --sbatch passes extra options to both sbatch calls (partition,
# account, time limit).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait_flag=() extra=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --wait) wait_flag=(--wait); shift ;;
    --sbatch) read -r -a extra <<<"$2"; shift 2 ;;
    *) break ;;
  esac
done
[[ $# -ge 4 ]] || { sed -n '2,15p' "$0" >&2; exit 2; }
shards=$1 out=$(realpath -m -- "$2") otsimu=$(realpath -- "$3")
shift 3
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: SHARDS must be a positive integer, got '$shards'" >&2; exit 2; }
# Scenario paths are made absolute so the tasks find them from any working directory.
args=()
for a in "$@"; do
  if [[ $a != -* && -e $a ]]; then args+=("$(realpath -- "$a")"); else args+=("$a"); fi
done
parts=$out.parts
rm -rf "$parts"
mkdir -p "$parts"
array=$(sbatch --parsable "${extra[@]}" --array=0-$((shards - 1)) --output="$parts/slurm-%A_%a.out" \
  "$here/shard.sbatch" "$shards" "$parts" "$otsimu" "${args[@]}")
array=${array%%;*}
echo "shards: job array $array ($shards tasks)"
merge=$(sbatch --parsable "${extra[@]}" "${wait_flag[@]}" --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --output="$parts/slurm-merge-%j.out" "$here/merge.sbatch" "$shards" "$parts" "$out" "$otsimu")
echo "merge: job ${merge%%;*} (after $array)"
