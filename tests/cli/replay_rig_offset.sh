#!/usr/bin/env bash
# The IMU-OTS clock offset of a simulated rig (tests/cli/data/rig_offset.yaml: IMU2 6 ms late) is
# found by `otsimu replay`'s calibration from motion within 1 ms, and applying it helps the eskf.
# Usage: replay_rig_offset.sh OTSIMU DATA WORK
set -u
otsimu=$1 data=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
"$otsimu" simulate "$data/rig_offset.yaml" --out "$work/sim" >/dev/null || exit 1
replay() { "$otsimu" replay --imu "$work/sim/imu.csv" --ots "$work/sim/ots.csv" --truth "$work/sim/truth.csv" \
  --calibration "$work/sim/calibration.yaml" --rest 2.5 --filter eskf,gyro --occlude 23:27 --no-plots "$@"; }
replay --out "$work/on" >"$work/on.txt" 2>"$work/on.err" || { cat "$work/on.err"; exit 1; }
replay --motion-calibration off --out "$work/off" >"$work/off.txt" 2>"$work/off.err" || { cat "$work/off.err"; exit 1; }
cat "$work/on.txt"
offset=$(sed -nE 's/^  time offset: ([-+0-9.]+) .*/\1/p' "$work/on.txt")
awk -v o="$offset" 'BEGIN { exit !(o > 5.0 && o < 7.0) }' || { echo "FAIL: offset '$offset' ms, expected 6 +- 1"; exit 1; }
end() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "end_error_deg") k = i; next } $4 == "eskf" { print $k }' "$1"; }
on=$(end "$work/on/runs.csv") off=$(end "$work/off/runs.csv")
echo "eskf end error: calibrated $on deg, as recorded $off deg"
awk -v a="$on" -v b="$off" 'BEGIN { exit !(a < b) }' || { echo "FAIL: the calibration from motion did not help"; exit 1; }
echo ok
