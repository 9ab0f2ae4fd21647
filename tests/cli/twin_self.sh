#!/usr/bin/env bash
# otsimu twin end to end on a simulated "real" recording of a short stage scenario: the command
# writes summary.json (the real replay and one twin entry per variant), runs.csv and
# plots/twin.png; bad input (a missing scenario, no windows) is exit 2 with --out untouched.
# Usage: twin_self.sh OTSIMU WORK
set -u
otsimu=$1 work=$2
rm -rf "$work"; mkdir -p "$work"; cd "$work" || exit 1
cat > rig.yaml <<'YAML'
name: twin_self
seed: 3
runs: 6
calibration: {source: truth}
motion: {rest_s: 3, type: sine, amplitude_deg: 15, period_s: 4}
occlusion: {accumulate_s: 14, window_s: 3, schedule_window: false}
ots: {model: pose, orientation_noise_deg: 0.05, rate_hz: 100}
filters: [eskf, gyro]
variants:
  - label: as recorded
  - label: quieter gyro
    imu: {gyroscope_noise_density: 1e-5}
YAML
fail=0
"$otsimu" simulate rig.yaml --run 900 --out rec >/dev/null 2>&1 || { echo "FAIL: simulate"; exit 1; }
args=(--imu rec/imu.csv --ots rec/ots.csv --calibration rec/calibration.yaml --rest 3 --ots-rate 20 --filter eskf,gyro --quiet)
if ! "$otsimu" twin rig.yaml "${args[@]}" --occlude 8:11 --occlude 14:17 --out out >out.txt 2>err.txt; then
  echo "FAIL: twin exit $?"; cat err.txt; exit 1
fi
grep -q "^twin variant" out.txt || { echo "FAIL: no twin table"; fail=1; }
for f in summary.json runs.csv plots/twin.png; do [[ -s out/$f ]] || { echo "FAIL: no out/$f"; fail=1; }; done
n=$(grep -c '"label": "' out/summary.json)
[[ $n -ge 2 ]] || { echo "FAIL: summary.json has $n twin labels, expected the two variants"; fail=1; }
grep -q '"real_in_band"' out/summary.json || { echo "FAIL: no real_in_band in summary.json"; fail=1; }
"$otsimu" twin missing.yaml "${args[@]}" --occlude 8:11 --out bad1 >/dev/null 2>err1.txt
rc=$?; [[ $rc == 2 && ! -e bad1 ]] || { echo "FAIL: missing scenario: exit $rc"; cat err1.txt; fail=1; }
grep -q "missing.yaml" err1.txt || { echo "FAIL: the error does not name the file"; cat err1.txt; fail=1; }
"$otsimu" twin rig.yaml "${args[@]}" --out bad2 >/dev/null 2>err2.txt
rc=$?; [[ $rc == 2 && ! -e bad2 ]] || { echo "FAIL: no windows: exit $rc"; cat err2.txt; fail=1; }
exit $fail
