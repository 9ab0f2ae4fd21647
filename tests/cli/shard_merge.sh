#!/usr/bin/env bash
# Sharded sweeps: `otsimu merge` of the parts of N shards (N = 1, 2, 7, and 4 through GNU parallel,
# the parts in shuffled order) writes the summary.json (timing fields aside), runs.csv and plot
# files of one process; `bench --shard` likewise; a missing, duplicate or foreign part (other
# seed, other program) is refused with exit code 2 and a message naming it.
# Usage: shard_merge.sh OTSIMU DATA WORK
set -eu
otsimu=$1 data=$2 work=$3
scenario=$data/sweep_small.yaml
grid=(--grid occlusion.accumulate_s=3,5 --grid ots.rate_hz=10,20)
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
# summary.json without the timing fields (wall_s, runs_per_s, physics_s, threads).
numbers() { grep -vE '"(wall_s|runs_per_s|physics_s|threads)":' "$1/summary.json"; }
same() {  # same REF DIR WHAT
  diff <(numbers "$1") <(numbers "$2") >/dev/null || { diff <(numbers "$1") <(numbers "$2") | head -20; fail "$3: summary.json differs"; }
  cmp -s "$1/runs.csv" "$2/runs.csv" || fail "$3: runs.csv differs"
  diff <(cd "$1" && find . -type f | sort) <(cd "$2" && find . -type f | sort) || fail "$3: different files"
}

"$otsimu" sweep "$scenario" "${grid[@]}" --threads 2 --quiet --out "$work/one" >"$work/one.txt"
grep -q '"sweep"' "$work/one/summary.json" || fail "no sweep block"
[[ -f $work/one/plots/sweep_sweep_small_ots.rate_hz.png ]] || fail "no sweep plot"
[[ $(grep -c '"label"' "$work/one/summary.json") -eq 8 ]] || fail "expected 2 x 2 x 2 variants"

for n in 1 2 7; do
  parts=()
  for ((i = 0; i < n; i++)); do
    "$otsimu" sweep "$scenario" "${grid[@]}" --shard "$i/$n" --threads 1 --quiet --out "$work/p$n/$i"
    parts+=("$work/p$n/$i")
  done
  # Reversed order for N = 2, a rotation for N = 7: the order of the parts must not matter.
  if ((n == 2)); then parts=("${parts[1]}" "${parts[0]}"); fi
  if ((n == 7)); then parts=("${parts[@]:3}" "${parts[@]:0:3}"); fi
  "$otsimu" merge "${parts[@]}" --quiet --out "$work/m$n" >/dev/null
  same "$work/one" "$work/m$n" "N=$n"
done

# 4 shards through GNU parallel, 2 at a time.
command -v parallel >/dev/null || fail "GNU parallel is not installed (tools/setup.sh)"
seq 0 3 | parallel -j2 --halt now,fail=1 "$otsimu" sweep "$scenario" "${grid[@]}" --shard {}/4 --threads 1 --quiet --out "$work/par/{}"
"$otsimu" merge "$work/par/3" "$work/par/1" "$work/par/0" "$work/par/2" --quiet --out "$work/mpar" >/dev/null
same "$work/one" "$work/mpar" "GNU parallel N=4"

# bench --shard + merge = bench.
"$otsimu" bench "$scenario" --runs 5 --threads 2 --quiet --out "$work/bench" >/dev/null
for i in 0 1 2; do "$otsimu" bench "$scenario" --runs 5 --shard $i/3 --quiet --out "$work/bp/$i"; done
"$otsimu" merge "$work/bp/2" "$work/bp/0" "$work/bp/1" --quiet --out "$work/bmerged" >/dev/null
same "$work/bench" "$work/bmerged" "bench N=3"

expect_error() {  # expect_error REGEX PARTS...
  local re=$1; shift
  set +e
  "$otsimu" merge "$@" --quiet --out "$work/bad" >"$work/err.txt" 2>&1
  local rc=$?
  set -e
  [[ $rc -eq 2 ]] || { cat "$work/err.txt"; fail "merge $*: exit $rc, expected 2"; }
  grep -Eq "$re" "$work/err.txt" || { cat "$work/err.txt"; fail "merge $*: message does not match '$re'"; }
  [[ ! -e $work/bad ]] || fail "merge wrote output on error"
}
expect_error "missing part\(s\): shard 1/4" "$work/par/0" "$work/par/2" "$work/par/3"
expect_error "duplicate part: .* are both shard 2/4" "$work/par/0" "$work/par/1" "$work/par/2" "$work/par/2" "$work/par/3"
sed 's/^seed: 5$/seed: 6/' "$scenario" >"$work/sweep_small.yaml"
"$otsimu" sweep "$work/sweep_small.yaml" "${grid[@]}" --shard 1/4 --quiet --out "$work/other_seed"
expect_error "foreign part: .*other_seed.* different seed" "$work/par/0" "$work/other_seed" "$work/par/2" "$work/par/3"
expect_error "foreign part: .* different scenario" "$work/par/0" "$work/bp/1" "$work/par/2" "$work/par/3"
mkdir -p "$work/other_program"
sed 's/"otsimu 0\.1\.0 (executable /"otsimu 0.0.9 (executable /' "$work/par/1/part.otsimu" >"$work/other_program/part.otsimu"
expect_error "foreign part: .*other_program.* different program" "$work/par/0" "$work/other_program" "$work/par/2" "$work/par/3"
expect_error "not an otsimu part" "$work/par/0" "$scenario"
echo "shard_merge: ok"
