#!/usr/bin/env bash
# End to end on a short cut of a real recording (BROAD trial 09, its CSV conversion, the first 75 s:
# 30 s at rest and 45 s of fast rotation with one break), read as generic CSV: the rest is found,
# the windows are placed during movement, the IMU-OTS offset comes out as on the whole trial
# (2.4 ms, within 0.5 ms), and with a gyro bias step injected the eskf beats gyro-only by 2x.
# Usage: broad_short.sh OTSIMU BROAD_DIR WORK
set -u
otsimu=$1 broad=$2 work=$3
trial=$broad/09_undisturbed_fast_rotation_with_breaks_B
rm -rf "$work"; mkdir -p "$work"
awk -F, 'NR == 1 || $1 < 75e9' "$trial/imu.csv" >"$work/imu.csv"
awk -F, 'NR == 1 || $1 < 75e9' "$trial/optical.csv" >"$work/optical.csv"
run() {
  "$otsimu" replay --imu "$work/imu.csv" --imu-columns 'time=t_ns:ns,gyro=gx,gy,gz:rad/s,accel=ax,ay,az:m/s2' \
    --ots "$work/optical.csv" --format csv --ots-columns 'time=t_ns:ns,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:m' \
    --ots-rate 20 --rest auto --windows 3:4:8 --filter eskf,gyro --no-plots "$@"
}
run --out "$work/out" >"$work/out.txt" 2>"$work/out.err" || { echo "replay failed"; cat "$work/out.err"; exit 1; }
cat "$work/out.txt"
offset=$(sed -nE 's/^  time offset: ([-+0-9.]+) .*/\1/p' "$work/out.txt")
awk -v o="$offset" 'BEGIN { exit !(o > 1.9 && o < 2.9) }' || { echo "FAIL: time offset '$offset' ms, expected 2.4 +- 0.5"; exit 1; }
grep -q "rest 29\.[0-9]* s (found in the data" "$work/out.txt" || { echo "FAIL: the rest was not found near 30 s"; exit 1; }
grep -q '"motion_calibration"' "$work/out/summary.json" || { echo "FAIL: no motion_calibration in summary.json"; exit 1; }
grep -q "^health: \|^warning: " "$work/out.txt" || { echo "FAIL: no health block"; exit 1; }
run --inject-bias-step 0.3 --out "$work/step" >"$work/step.txt" 2>"$work/step.err" || { echo "replay with a fault failed"; cat "$work/step.err"; exit 1; }
mean() { awk -F, -v f="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "end_error_deg") k = i; next }
  $4 == f { s += $k; n++ } END { if (!k || !n) exit 1; printf "%.6g", s / n }' "$1" || echo "no-such-column"; }
e=$(mean "$work/step/runs.csv" eskf) g=$(mean "$work/step/runs.csv" gyro)
echo "with a 0.3 deg/s bias step: end error eskf $e deg, gyro $g deg"
for x in "$e" "$g"; do [[ $x =~ ^-?[0-9.]+(e[-+]?[0-9]+)?$ ]] || { echo "FAIL: '$x' is not a figure"; exit 1; }; done
awk -v e="$e" -v g="$g" 'BEGIN { exit !(e <= 0.5 * g) }' || { echo "FAIL: eskf not <= 0.5 x gyro-only"; exit 1; }
grep -q '"gyro_bias_step_deg_s"' "$work/step/summary.json" || { echo "FAIL: the fault is not in summary.json"; exit 1; }
echo ok
