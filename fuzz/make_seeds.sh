#!/usr/bin/env bash
# Writes the seed corpora of fuzz/corpus/<harness>/ from the project's own files (scenarios/,
# tests/cli/data/, bench/baselines/) and small generated inputs. Re-run after adding a harness;
# inputs the fuzzers found (reproducers, minimised corpora) are kept beside these seeds.
# Usage: fuzz/make_seeds.sh   (from anywhere; writes only under fuzz/corpus/)
set -euo pipefail
cd "$(dirname "$0")/.."
c=fuzz/corpus
seed() {  # seed HARNESS NAME  (content on stdin)
  mkdir -p "$c/$1"
  cat > "$c/$1/$2"
}

# ---- scenarios: the project's scenario files, the CLI test files, includes and kalibr
for f in scenarios/*.yaml scenarios/*/*.yaml tests/cli/data/*.yaml; do
  n=$(echo "${f%.yaml}" | tr '/' '_')
  seed fuzz_scenario "$n.yaml" < "$f"
done
seed fuzz_scenario include_kalibr.yaml <<'Y'
name: inc
include: base.yaml
imu2: {kalibr: imu.yaml, gyroscope_random_walk: 3e-6}
runs: 2
#=== base.yaml
description: a base
occlusion: {accumulate_s: 5, window_s: 5}
filters: [{name: eskf}]
#=== imu.yaml
accelerometer_noise_density: 0.002
accelerometer_random_walk: 3.0e-5
gyroscope_noise_density: 1.7e-4
gyroscope_random_walk: 2.0e-6
update_rate: 200.0
Y
seed fuzz_scenario grid_variants.yaml <<'Y'
name: g
runs: 1
grid: {occlusion.accumulate_s: [1, 2], ots.latency_ms: [0, 5]}
variants:
  - {label: a, occlusion: {window_s: 3}}
  - {label: b, motion: {type: steps, steps: [[0, 0], [1, 5]]}}
Y
seed fuzz_scenario anchors.yaml <<'Y'
name: anchors
base: &b {accumulate_s: 5, window_s: 5}
occlusion: *b
hand: {path: [[0, 0.1, 0, 1], [1, 0.2, 0, 1]]}
Y

# ---- Kalibr imu.yaml
seed fuzz_kalibr_imu full.yaml <<'Y'
#Accelerometers
accelerometer_noise_density: 1.86e-03   #Noise density (continuous-time)
accelerometer_random_walk:   4.33e-04   #Bias random walk
#Gyroscopes
gyroscope_noise_density:     1.87e-04   #Noise density (continuous-time)
gyroscope_random_walk:       2.66e-05   #Bias random walk
rostopic:                    /imu0      #the IMU ROS topic
update_rate:                 200.0      #Hz (for discretization of the values above)
Y
seed fuzz_kalibr_imu gyro_only.yaml <<'Y'
gyroscope_noise_density: 0.0001
gyroscope_random_walk: 1e-06
update_rate: 100
Y
seed fuzz_kalibr_imu half_pair.yaml <<'Y'
accelerometer_noise_density: 0.002
Y
seed fuzz_kalibr_imu flow.yaml <<'Y'
{accelerometer_noise_density: 2e-3, accelerometer_random_walk: 3e-5, rostopic: "/x", update_rate: 1e300}
Y

# ---- replay calibration, calibrate's calibration.json, pivot.yaml
cp tests/cli/data/bad_calibration.yaml "$c/fuzz_replay_calibration/bad_calibration.yaml" 2>/dev/null ||
  seed fuzz_replay_calibration bad_calibration.yaml < tests/cli/data/bad_calibration.yaml
seed fuzz_replay_calibration full.yaml <<'Y'
rest_s: 2
q_MI2_wxyz: [0.9999, 0.01, 0, 0]
q_OI1_wxyz: [1, 0, 0, 0]
q_OI1_fully_observable: false
accel_bias_I1_m_s2: [0.01, -0.02, 0.03]
accel_bias_I2_m_s2: [0, 0, 0]
tip_offset_mm: [0, 0, 300]
instrument_length_mm: 300
ots_orientation_sigma_deg: 0.1
Y
seed fuzz_replay_calibration calibration.json <<'Y'
{"scenario": "table3", "estimate": {"q_MI2_wxyz": [1, 0, 0, 0], "q_OI1_wxyz": [0.7071067811865476, 0, 0.7071067811865476, 0],
 "accel_bias_I1_m_s2": [0.1, 0.2, 0.3], "accel_bias_I2_m_s2": [0, 0, 0], "q_OI1_fully_observable": true},
 "tables": {"table3": [1, 2]}}
Y
seed fuzz_replay_calibration pivot.yaml <<'Y'
tip_offset_mm: [1.5, -2.25, 180.125]
pivot_point_mm: [10, 20, 30]
rms_residual_mm: 0.3
Y

# ---- JSON and baselines
seed fuzz_json small.json <<'Y'
{"a": [1, -2, 3.5e-7, 18446744073709551615, -9223372036854775808], "b": {"c": "\u00e9\n\"x\"", "d": null},
 "e": true, "f": false, "g": [], "h": {}, "i": 1e308, "j": -0.0, "k": "\ud83d\ude00"}
Y
seed fuzz_json nested.json <<'Y'
[[[[[[[[[[{"x": [[[[1]]]]}]]]]]]]]]]
Y
seed fuzz_json numbers.json <<'Y'
[0, -0, 1E2, 1e-2, 0.1, 123456789012345678901234567890, 4.9e-324, 2.2250738585072014e-308, 9007199254740993]
Y
python3 - "$c" <<'P'
import json, sys, os
c = sys.argv[1]
d = json.load(open("bench/baselines/paper.json"))
os.makedirs(f"{c}/fuzz_json", exist_ok=True); os.makedirs(f"{c}/fuzz_baseline", exist_ok=True)
# One scenario with one variant of each kind: small seeds of the real shape.
for sc in d["scenarios"]:
    small = dict(d); s = dict(sc); s["variants"] = sc["variants"][:1]; small["scenarios"] = [s]
    text = json.dumps(small, indent=1)
    if len(text) < 12000:
        open(f"{c}/fuzz_baseline/{sc['name']}.json", "w").write(text)
        if sc["name"] in ("table2", "table4"):
            open(f"{c}/fuzz_json/{sc['name']}.json", "w").write(text)
P
seed fuzz_baseline none_usable.json <<'Y'
{"scenarios": [{"name": "other", "variants": []}]}
Y
seed fuzz_baseline nan_figure.json <<'Y'
{"scenarios": [{"name": "table4", "variants": [{"label": "x", "filters": {"eskf": {"divergence_rate_deg_s": {"mean": null, "p95": 1}, "tip_error_mm": {"mean": "a"}}}}]}]}
Y

# ---- column mapping specs
i=0
for spec in "time=t:s,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:mm" \
  "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z,accel=accel_x,accel_y,accel_z,select=sensor:I2" \
  "delim=whitespace,time=#0:ns,rot=#1,#2,#3,#5,#6,#7,#9,#10,#11,pos=#4,#8,#12:mm" \
  "delim=semicolon,header=no,columns=8,comment=//,time=#0:ms,gyro=#1,#2,#3:deg/s,accel=#4,#5,#6:g0,visible=#7" \
  "time=\"t\":us,quat=x,y,z,w:xyzw,pos=a,b,c,visible=v,spheres=n,arrival=r:ms,delim=tab,comment=none" \
  "delim=pipe,time=#0,accel=#1,#2,#3:m/s^2,gyro=#4,#5,#6:rad/s,header=yes"; do
  i=$((i + 1))
  printf '%s' "$spec" | seed fuzz_column_mapping "spec$i.txt"
done

# ---- generic CSV: spec line, then the file
{ echo "time=t_ns:ns,quat=qw,qx,qy,qz,pos=px,py,pz,visible=visible,spheres=spheres_seen,arrival=arrival_ns:ns"
  cat tests/cli/data/mostly_bad_ots.csv; } | seed fuzz_recording_csv ots_mostly_bad.csv
{ echo "time=t_ns:ns,gyro=gyro_x,gyro_y,gyro_z,accel=accel_x,accel_y,accel_z,select=sensor:I2"
  head -12 tests/cli/data/small_imu.csv; } | seed fuzz_recording_csv imu_select.csv
seed fuzz_recording_csv imu_semicolon.csv <<'Y'
delim=semicolon,header=no,time=#0:ms,gyro=#1,#2,#3:deg/s,accel=#4,#5,#6:g0
0;0.1;0.2;0.3;0;0;1
10;0.1;0.2;0.3;0;0;1
10;0.1;0.2;0.3;0;0;1
5;0.1;0.2;0.3;0;0;1
20;x;0.2;0.3;0;0;1
30;0.1;0.2
Y
seed fuzz_recording_csv ots_rot_ws.csv <<'Y'
delim=whitespace,time=#0:ns,rot=#1,#2,#3,#5,#6,#7,#9,#10,#11,pos=#4,#8,#12:mm
# pose lines read as CSV
1000 1 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1
2000 0 -1 0 10 1 0 0 20 0 0 1 30 0 0 0 1
3000 1 0 0 10 0 1 0 20 0 0 1.01 30 0 0 0 1
Y
seed fuzz_recording_csv ots_quat_xyzw.csv <<'Y'
time=t:s,quat=x,y,z,w:xyzw,pos=px,py,pz:mm,visible=vis
"t","x","y","z","w","px","py","pz","vis"
1378476416.922755200,0,0,0,1,1,2,3,1
1378476416.972755200,0,0,0.7071068,0.7071068,1,2,3,1
1378476417.022755200,,,,,,,,0
1378476417.072755200,nan,0,0,1,1,2,3,1
Y

# ---- pose lines and IMU text (first byte: the time unit of read_imu_text)
{ printf '\003'; cat <<'Y'
# timestamp_ns r00 r01 r02 t0 r10 r11 r12 t1 r20 r21 r22 t2 0 0 0 1
1000 1 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1
2000 0 -1 0 10 1 0 0 20 0 0 1 30 0 0 0 1
2000 0 -1 0 10 1 0 0 20 0 0 1 30 0 0 0 1
3000 1 0 0 10 0 1 0 20 0 0 1 30 0 0 1 1
4000 1 0 0 10 0 1 0 20 0 0 1.0000001 30 0 0 0 1
5000 2 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1
Y
} | seed fuzz_pose_lines poses.txt
{ printf '\000'; cat <<'Y'
# t x y z
0.00 512 510 700
0.01 513 509 701
0.02 nan 509 701
0.02 513 509 701
0.015 513 509 701
1e-2 1 2
Y
} | seed fuzz_pose_lines imu_text.txt

# ---- otsimu's own CSV
cp tests/cli/data/small_imu.csv "$c/fuzz_stream_csv/imu.csv" 2>/dev/null || { mkdir -p "$c/fuzz_stream_csv"; cp tests/cli/data/small_imu.csv "$c/fuzz_stream_csv/imu.csv"; }
cp tests/cli/data/mostly_bad_ots.csv "$c/fuzz_stream_csv/ots_bad.csv"
seed fuzz_stream_csv ots_reason.csv <<'Y'
t_ns,arrival_ns,visible,spheres_seen,qw,qx,qy,qz,px,py,pz,reason
0,1000000,1,4,1,0,0,0,0.1,0.2,1.0,visible
50000000,51000000,0,0,1,0,0,0,0,0,0,scheduled
100000000,101000000,0,2,1,0,0,0,0,0,0,line_of_sight|dropout
Y
seed fuzz_stream_csv truth.csv <<'Y'
t_ns,qw,qx,qy,qz,px,py,pz,tip_x,tip_y,tip_z,stage_angle_rad,sphere_mask,q_OI1_w,q_OI1_x,q_OI1_y,q_OI1_z,q_OI2_w,q_OI2_x,q_OI2_y,q_OI2_z,omega_I1_x,omega_I1_y,omega_I1_z,omega_I2_x,omega_I2_y,omega_I2_z,f_I1_x,f_I1_y,f_I1_z,f_I2_x,f_I2_y,f_I2_z
0,1,0,0,0,0.1,0.2,1,0.1,0.2,0.7,0,15,1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,9.81,0,0,9.81
1000000,1,0,0,0,0.1,0.2,1,0.1,0.2,0.7,0.001,15,1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,9.81,0,0,9.81
Y
printf 't_ns,sensor,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z\r\n5,I1,1e-300,-0,4.9e-324,1.7976931348623157e308,0,0\r\n5,I2,0,0,0,0,0,0\r\n' |
  seed fuzz_stream_csv imu_crlf.csv

# ---- HDF5 layout specs
i=0
for spec in broad "gyro=imu_gyr,accel=imu_acc,quat=opt_quat,pos=opt_pos,movement=movement,rate=sampling_rate" \
  "gyro=g,accel=a,quat=q:xyzw,rate_hz=100" " gyro = /s/g , accel=/s/a,quat=q:wxyz,rate_hz=1e3" \
  "gyro=g,accel=a,quat=q,pos=,rate_hz=0"; do
  i=$((i + 1))
  printf '%s' "$spec" | seed fuzz_hdf5_layout "spec$i.txt"
done
