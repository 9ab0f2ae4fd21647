#!/usr/bin/env bash
# Wall time of a sweep in one process against the same sweep as 4 shards through GNU parallel
# (all 4 at once, --threads 1 each) plus their merge, on this machine; prints both times and
# the ratio (target <= 0.6 on 2 cores), and checks that the merge equals the one-process result.
# The two are timed alternately REPS times (default 3) and the medians compared: the machine is
# shared, and a single pair of timings varies by 2x under other load.
# Usage: bench/benchmarks/sweep_parallel.sh [OTSIMU] [RUNS] [WORK] [REPS]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
otsimu=$(realpath "${1:-$root/build/otsimu}")
runs=${2:-8}
work=${3:-$(mktemp -d)}
reps=${4:-3}
scenario=$root/scenarios/paper/table5.yaml
sweep=(sweep "$scenario" --grid occlusion.window_s=5,10 --grid ots.rate_hz=10,20 --runs "$runs" --no-plots --quiet)
now() { date +%s.%N; }
ones=() pars=()
for ((k = 0; k < reps; k++)); do
  rm -rf "$work/one" "$work/parts" "$work/merged"
  t0=$(now)
  "$otsimu" "${sweep[@]}" --out "$work/one" >/dev/null
  t1=$(now)
  seq 0 3 | parallel -j4 --halt now,fail=1 "$otsimu" "${sweep[@]}" --shard {}/4 --threads 1 --out "$work/parts/{}"
  "$otsimu" merge "$work"/parts/{0,1,2,3} --no-plots --quiet --out "$work/merged" >/dev/null
  t2=$(now)
  ones+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.2f", b-a}')")
  pars+=("$(awk -v a="$t1" -v b="$t2" 'BEGIN{printf "%.2f", b-a}')")
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END{print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
numbers() { grep -vE '"(wall_s|runs_per_s|physics_s|threads)":' "$1/summary.json"; }
diff <(numbers "$work/one") <(numbers "$work/merged") >/dev/null || { echo "merge differs from one process"; exit 1; }
cmp -s "$work/one/runs.csv" "$work/merged/runs.csv" || { echo "runs.csv differs"; exit 1; }
awk -v one="$(median "${ones[@]}")" -v par="$(median "${pars[@]}")" -v n="$(nproc)" -v r="$runs" \
    -v k="$reps" -v all1="${ones[*]}" -v allp="${pars[*]}" 'BEGIN {
  printf "table5 x grid (12 variants, %d runs each) on %d cores, median of %d\n", r, n, k;
  printf "one process (--threads %d):           %.2f s   (%s)\n", n, one, all1;
  printf "4 shards via GNU parallel + merge:    %.2f s   (%s)\n", par, allp;
  printf "ratio: %.2f (target <= 0.6)\n", par / one }'
