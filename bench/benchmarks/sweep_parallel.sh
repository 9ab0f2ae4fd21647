#!/usr/bin/env bash
# Wall time of a sweep in one process against the same sweep as 4 shards through GNU parallel
# (all 4 at once, --threads 1 each) plus their merge, on this machine; prints both times and
# the ratio (target <= 0.6 on 2 cores), and checks that the merge equals the one-process result.
# Usage: bench/benchmarks/sweep_parallel.sh [OTSIMU] [RUNS] [WORK]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
otsimu=$(realpath "${1:-$root/build/otsimu}")
runs=${2:-8}
work=${3:-$(mktemp -d)}
scenario=$root/scenarios/paper/table5.yaml
sweep=(sweep "$scenario" --grid occlusion.window_s=5,10 --grid ots.rate_hz=10,20 --runs "$runs" --no-plots --quiet)
now() { date +%s.%N; }
rm -rf "$work/one" "$work/parts" "$work/merged"
t0=$(now)
"$otsimu" "${sweep[@]}" --out "$work/one" >/dev/null
t1=$(now)
seq 0 3 | parallel -j4 --halt now,fail=1 "$otsimu" "${sweep[@]}" --shard {}/4 --threads 1 --out "$work/parts/{}"
"$otsimu" merge "$work"/parts/{0,1,2,3} --no-plots --quiet --out "$work/merged" >/dev/null
t2=$(now)
numbers() { grep -vE '"(wall_s|runs_per_s|physics_s|threads)":' "$1/summary.json"; }
diff <(numbers "$work/one") <(numbers "$work/merged") >/dev/null || { echo "merge differs from one process"; exit 1; }
cmp -s "$work/one/runs.csv" "$work/merged/runs.csv" || { echo "runs.csv differs"; exit 1; }
awk -v a="$t0" -v b="$t1" -v c="$t2" -v n="$(nproc)" -v r="$runs" 'BEGIN {
  one = b - a; par = c - b;
  printf "table5 x grid (12 variants, %d runs each) on %d cores\n", r, n;
  printf "one process (--threads %d):           %.2f s\n", n, one;
  printf "4 shards via GNU parallel + merge:    %.2f s\n", par;
  printf "ratio: %.2f (target <= 0.6)\n", par / one }'
