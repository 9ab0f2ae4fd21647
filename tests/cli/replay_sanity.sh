#!/usr/bin/env bash
# `otsimu replay` refuses data whose declared units cannot be right, naming the likely cause, and
# warns where a figure it is handed cannot be trusted. Each CASE makes a small synthetic rig: 10 s
# at rest, then 30 s turning about z (theta = 0.5 sin(pi (t - 10)) rad, up to 1.57 rad/s), IMU at
# 200 Hz and OTS at 100 Hz, then corrupts one thing.
# Usage: replay_sanity.sh OTSIMU WORK CASE
set -u
otsimu=$1 work=$2/$3 case=$3
rm -rf "$work"; mkdir -p "$work"
# make IMU_TIME_SCALE ACCEL_SCALE GYRO_SCALE GYRO_REST_OFFSET
make() {
  awk -v ts="$1" -v as="$2" -v gs="$3" -v go="$4" -v pi=3.141592653589793 'BEGIN {
    print "t_ns,gx,gy,gz,ax,ay,az" > "'"$work"'/imu.csv";
    print "t_ns,qw,qx,qy,qz,px,py,pz" > "'"$work"'/ots.csv";
    for (i = 0; i <= 8000; i++) {
      t = i * 0.005; w = (t > 10) ? 0.5 * pi * cos(pi * (t - 10)) : 0;
      printf "%.0f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f\n", t * 1e9 * ts, go * gs, 0.0002 * gs, (w + go) * gs, 0.01 * as, -0.02 * as, 9.80665 * as > "'"$work"'/imu.csv";
    }
    for (i = 0; i <= 4000; i++) {
      t = i * 0.01; th = (t > 10) ? 0.5 * sin(pi * (t - 10)) : 0;
      printf "%.0f,%.12f,0,0,%.12f,0.1,0.2,1.0\n", t * 1e9, cos(th / 2), sin(th / 2) > "'"$work"'/ots.csv";
    }
  }'
}
imu_cols='time=t_ns:ns,gyro=gx,gy,gz:rad/s,accel=ax,ay,az:m/s2'
ots_cols='time=t_ns:ns,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:m'
run() { "$otsimu" replay --imu "$work/imu.csv" --ots "$work/ots.csv" --format csv --ots-columns "$ots_cols" \
          --rest 8 --filter eskf,gyro --occlude 20:25 --no-plots --out "$work/out" "$@" >"$work/stdout" 2>"$work/stderr"; }
expect() {  # expect CODE REGEX
  local rc=$1 re=$2
  if [[ $code -ne $rc ]]; then echo "exit $code, expected $rc"; cat "$work/stderr"; exit 1; fi
  if ! grep -Eq -- "$re" "$work/stderr" "$work/stdout"; then echo "no line matches: $re"; cat "$work/stderr" "$work/stdout"; exit 1; fi
  if [[ $rc -ne 0 && -e "$work/out" ]]; then echo "--out was written on error"; exit 1; fi
}
case $case in
  accel_in_g0)  make 1 0.10197162 1 0; run --imu-columns "$imu_cols"; code=$?; expect 2 "look like g0.*declare the accelerometer unit g0" ;;
  accel_in_mg)  make 1 101.97162 1 0; run --imu-columns "$imu_cols"; code=$?; expect 2 "milli-g" ;;
  gyro_deg_as_rad) make 1 1 57.29578 0.01; run --imu-columns "$imu_cols"; code=$?; expect 2 "reads 0.8.* rad/s at rest.*deg/s data declared as rad/s" ;;
  gyro_rad_as_deg) make 1 1 1 0; run --imu-columns "${imu_cols/rad\/s/deg\/s}"; code=$?; expect 2 "turns 57.* times as far as the gyro.*rad/s data declared as deg/s" ;;
  time_ms_as_s) make 1e-6 1 1 0; run --imu-columns "${imu_cols/t_ns:ns/t_ns:s}"; code=$?; expect 2 "outside 1 Hz - 10 kHz: the time column looks like ms" ;;
  time_ns_as_s) make 1 1 1 0; run --imu-columns "${imu_cols/t_ns:ns/t_ns:s}"; code=$?; expect 2 "overflow 64-bit nanoseconds.*finer unit" ;;
  columns_without_format) make 1 1 1 0
    "$otsimu" replay --imu "$work/imu.csv" --imu-columns "$imu_cols" --ots "$work/ots.csv" --ots-columns "$ots_cols" \
      --filter eskf --occlude 20:25 --out "$work/out" >"$work/stdout" 2>"$work/stderr"; code=$?
    expect 2 "--ots-columns describes a generic CSV: it needs --format csv" ;;
  zero_random_walk) make 1 1 1 0
    printf 'gyroscope_noise_density: 1e-4\ngyroscope_random_walk: 0\n' > "$work/imu.yaml"
    run --imu-columns "$imu_cols" --imu-params "$work/imu.yaml"; code=$?
    expect 0 "gyroscope_random_walk is 0: the filters will take the gyro bias as constant" ;;
  good) make 1 1 1 0; run --imu-columns "$imu_cols"; code=$?; expect 0 "^reference: .*estimated from the visible motion" ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
echo "ok: $case"
