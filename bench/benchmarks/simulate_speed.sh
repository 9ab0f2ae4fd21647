#!/usr/bin/env bash
# Speed of `otsimu simulate` on a 60 s tracking scenario (10 deg / 5 s sine, the paper's rig)
# against MuJoCo's own `mujoco-testspeed` on the same model for the same number of physics steps
# (60 s of tracking + the 1 s warm-up at 1 kHz). Whole-process wall times, medians of REPS
# (default 5), the three commands run alternately (the machine is shared).
# Prints the real-time factor of each and the ratio simulate / testspeed.
# Targets (issue 15): >= 300x real time with the estimated calibration; with the truth
# calibration within 1.3x of mujoco-testspeed.
# Usage: bench/benchmarks/simulate_speed.sh [OTSIMU] [REPS]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
otsimu=$(realpath "${1:-$root/build/otsimu}")
reps=${2:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
write() {  # name, extra YAML line
  cat > "$work/$1.yaml" <<YAML
name: $1
seed: 1
runs: 1
motion: {rest_s: 5, type: sine, amplitude_deg: 10, period_s: 5}
occlusion: {accumulate_s: 45, window_s: 10}
filters: [eskf]
$2
YAML
}
write estimated ""
write truth "calibration: {source: truth}"
steps=61001
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN{printf "%.3f", b-a}'; }
est=() tru=() raw=()
for ((k = 0; k < reps; k++)); do
  t=$(now); "$otsimu" simulate "$work/estimated.yaml" --out "$work/o1" >/dev/null; est+=("$(since "$t")"); rm -rf "$work/o1"
  t=$(now); "$otsimu" simulate "$work/truth.yaml" --out "$work/o2" >/dev/null; tru+=("$(since "$t")"); rm -rf "$work/o2"
  t=$(now); mujoco-testspeed "$root/models/testbed.xml" "$steps" >/dev/null; raw+=("$(since "$t")")
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END{print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
awk -v e="$(median "${est[@]}")" -v t="$(median "${tru[@]}")" -v r="$(median "${raw[@]}")" -v n="$reps" \
    -v steps="$steps" -v ae="${est[*]}" -v at="${tru[*]}" -v ar="${raw[*]}" 'BEGIN {
  printf "60 s tracking scenario, %d physics steps, whole-process wall time, median of %d\n", steps, n;
  printf "simulate, estimated calibration: %.3f s  %5.0fx real time  (%s)\n", e, 60 / e, ae;
  printf "simulate, truth calibration:     %.3f s  %5.0fx real time  (%s)\n", t, 60 / t, at;
  printf "mujoco-testspeed, same steps:    %.3f s  %5.0fx real time  (%s)\n", r, 60 / r, ar;
  printf "ratio simulate (truth) / testspeed: %.2f (target <= 1.3)\n", t / r }'
