#!/usr/bin/env bash
# motion.type: recorded end to end on a 6 s cut of BROAD trial 03 (from 44 s: the end of the rest
# and the first turns): `otsimu simulate` writes the streams at the trial's 285.714 Hz with the
# truth on the 0.875001 ms step, the simulated gyro sees the turns, `otsimu bench` runs on it, and
# a missing recording is exit code 2 naming the key.
# Usage: recorded_motion.sh OTSIMU BROAD_DIR WORK
set -u
otsimu=$1 broad=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
cat >"$work/s.yaml" <<YAML
name: recorded_cut
runs: 2
motion: {type: recorded, hdf5: $broad/03_undisturbed_slow_rotation_C.hdf5, from_s: 44, to_s: 50, rest_s: 1}
imu: {rate_hz: 285.714}
ots: {rate_hz: 285.714, model: pose, enforce_volume: false}
occlusion: {accumulate_s: 2, window_s: 2}
calibration: {source: truth}
filters: [eskf, gyro]
YAML
"$otsimu" simulate "$work/s.yaml" --out "$work/sim" >"$work/sim.txt" 2>"$work/sim.err" || { echo "simulate failed"; cat "$work/sim.err"; exit 1; }
cat "$work/sim.txt"
grep -q "over 6 s\|over 5.99" "$work/sim.txt" || { echo "FAIL: not a 6 s run"; exit 1; }
# Truth: every 875001 ns from 0 to 6 s.
awk -F, 'NR == 2 && $1 != 0 { bad = 1 } NR == 3 && $1 != 875001 { bad = 1 } END { exit bad || NR < 6800 || NR > 6860 }' \
  "$work/sim/truth.csv" || { echo "FAIL: truth.csv is not on the 875001 ns step over 6 s"; exit 1; }
# IMU2 at 285.714 Hz, and it turns: RMS rate over the last 2 s above 0.3 rad/s.
awk -F, '$2 == "I2" { n++; if ($1 > 4e9) { s += $3*$3 + $4*$4 + $5*$5; m++ } }
  END { r = sqrt(s / m); printf "IMU2: %d samples, RMS rate %.3f rad/s over the last 2 s\n", n, r; exit !(n > 1700 && n < 1720 && r > 0.3) }' \
  "$work/sim/imu.csv" || { echo "FAIL: IMU2 stream"; exit 1; }
"$otsimu" bench "$work/s.yaml" --out "$work/bench" --no-plots >"$work/bench.txt" 2>"$work/bench.err" ||
  { echo "bench failed"; cat "$work/bench.err"; exit 1; }
grep -q recorded_cut "$work/bench.txt" || { echo "FAIL: no bench table"; cat "$work/bench.txt"; exit 1; }
sed "s|03_undisturbed_slow_rotation_C.hdf5|no_such_trial.hdf5|" "$work/s.yaml" >"$work/bad.yaml"
"$otsimu" simulate "$work/bad.yaml" --out "$work/bad" >"$work/bad.txt" 2>&1
rc=$?
[ $rc -eq 2 ] || { echo "FAIL: missing recording gave exit code $rc"; cat "$work/bad.txt"; exit 1; }
grep -q "bad.yaml:3:.*motion.hdf5.*no such file" "$work/bad.txt" || { echo "FAIL: message"; cat "$work/bad.txt"; exit 1; }
echo ok
