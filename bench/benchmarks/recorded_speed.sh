#!/usr/bin/env bash
# Speed of `otsimu simulate` on a recorded motion: BROAD trial 03's 201 s optical trajectory
# replayed in the hand-held rig (scenarios/real/broad03_motion.yaml: the HDF5 read, the spline
# fit, the truth on the 0.875 ms step, both IMUs and the OTS at 285.714 Hz, the CSVs written).
# Whole-process wall time, median of REPS (default 5); prints the real-time factor.
# Target (issue 13): >= 100x real time on one core.
# Usage: bench/benchmarks/recorded_speed.sh [OTSIMU] [REPS] [SCENARIO]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
otsimu=$(realpath "${1:-$root/build/otsimu}")
reps=${2:-5}
scenario=${3:-$root/scenarios/real/broad03_motion.yaml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.3f", b-a}'; }
walls=() span=""
for ((k = 0; k < reps; k++)); do
  t=$(now)
  taskset -c 0 "$otsimu" simulate "$scenario" --out "$work/o" >"$work/out.txt"
  walls+=("$(since "$t")")
  span=$(sed -nE 's/.* truth samples over ([0-9.]+) s .*/\1/p' "$work/out.txt")
  rm -rf "$work/o"
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END{print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
awk -v w="$(median "${walls[@]}")" -v s="$span" -v n="$reps" -v all="${walls[*]}" -v f="$(basename "$scenario")" 'BEGIN {
  printf "%s: simulate of a %.1f s recorded motion, whole-process wall time on one core, median of %d\n", f, s, n;
  printf "%.3f s  %5.0fx real time  (%s; target >= 100x)\n", w, s / w, all }'
