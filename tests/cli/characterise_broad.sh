#!/usr/bin/env bash
# otsimu characterise on a real recording (BROAD trial 09, its HDF5 file): the fragment is
# written with its figures and their sigmas, the offset is the replay's (2.4 ms within 0.5), a
# scenario that includes the fragment runs, and bad input is exit 2 naming the file and the cause
# with nothing written.
# Usage: characterise_broad.sh OTSIMU BROAD_DIR SCENARIO_DIR WORK
set -u
otsimu=$1 broad=$2 data=$3 work=$4
trial=$broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$otsimu" characterise --hdf5 "$trial" --rest auto --ots-rate 20 --out "$work/out" >"$work/out.txt" 2>"$work/out.err" ||
  { cat "$work/out.err"; fail "characterise exited $?"; }
cat "$work/out.txt"
for f in characterised.yaml characterise.json plots/characterise.png; do [[ -s $work/out/$f ]] || fail "no $f"; done
y=$work/out/characterised.yaml
for key in gyroscope_noise_density accelerometer_noise_density clock_offset_ms turn_on_bias_deg_s scale_factor \
  orientation_noise_deg motion_noise_per_deg_s dropout_probability mounting_error_deg; do
  grep -qE "^ +$key: .*# \+- " "$y" || fail "characterised.yaml has no '$key' with its sigma"
done
offset=$(sed -nE 's/^  clock_offset_ms: ([-+0-9.e]+) .*/\1/p' "$y")
awk -v o="$offset" 'BEGIN { exit !(o > 1.9 && o < 2.9) }' || fail "clock_offset_ms '$offset', expected 2.4 +- 0.5"
grep -q '"key": "imu2.clock_offset_ms"' "$work/out/characterise.json" || fail "characterise.json has no figures"
grep -q "warning: imu2.rate_hz: the recording's 285.714 Hz" "$work/out.err" || fail "no warning on the IMU rate"

# A twin that includes the fragment loads and runs (the short replay scenario's motion).
printf 'include: [%s, characterised.yaml]\nname: twin\n' "$data/replay_short.yaml" >"$work/out/twin.yaml"
"$otsimu" bench "$work/out/twin.yaml" --runs 1 --out "$work/twin" >"$work/twin.txt" 2>&1 || { cat "$work/twin.txt"; fail "the twin did not run"; }

# Bad input: exit 2, the file and the cause, nothing written.
expect2() {
  local pattern=$1; shift
  "$otsimu" characterise "$@" --out "$work/bad" >"$work/bad.txt" 2>&1
  local rc=$?
  [[ $rc == 2 ]] || { cat "$work/bad.txt"; fail "exit $rc (expected 2) for: $*"; }
  grep -qE -e "$pattern" "$work/bad.txt" || { cat "$work/bad.txt"; fail "no '$pattern' for: $*"; }
  [[ ! -e $work/bad ]] || fail "--out written for: $*"
}
expect2 "no_such\.hdf5" --hdf5 "$work/no_such.hdf5"
expect2 "09_undisturbed.*start-up rest .* holds .* IMU2 samples" --hdf5 "$trial" --rest 1
expect2 "--hdf5 holds both streams: --imu" --hdf5 "$trial" --imu x.csv
expect2 "give the recording as --imu FILE and --ots FILE" --imu x.csv
echo ok
