#!/usr/bin/env bash
# Hostile input: every case must end fast with exit 2 naming the file and the cause, nothing
# written to --out, no crash and no runaway memory (each run is capped at 4 GB of address space,
# except under AddressSanitizer, and 60 s). Usage: hostile.sh OTSIMU WORK CASE
set -u
otsimu=$1 work=$2/$3 case=$3
data=$(cd "$(dirname "$0")/data" && pwd)
rm -rf "$work"; mkdir -p "$work"
out=$work/out
# AddressSanitizer reserves terabytes of address space for its shadow memory: under it the
# address-space cap would stop the program before main, so it is left to the sanitizer there.
# Time limits (run_within) are 3x under it, whose allocator is slower.
cap_kb=4000000 slow=1
if [[ -n ${ASAN_OPTIONS:-} ]] || grep -qa __asan_init "$otsimu"; then cap_kb=unlimited slow=3; fi
# run CODE REGEX COMMAND... : exit code, a stderr line matching REGEX, --out not created.
run() {
  local want=$1 re=$2; shift 2
  ( ulimit -v "$cap_kb"; timeout 60 "$otsimu" "$@" >"$work/stdout" 2>"$work/stderr" )
  code=$?
  if [[ $code -ne $want ]]; then echo "exit $code, expected $want"; head -c 2000 "$work/stderr"; exit 1; fi
  if [[ -n "$re" ]] && ! grep -Eq -- "$re" "$work/stderr"; then echo "stderr does not match /$re/:"; head -c 2000 "$work/stderr"; exit 1; fi
  if [[ $want -eq 2 && -e "$out" ]]; then echo "--out was created on bad input"; exit 1; fi
}
# run_within SECONDS CODE REGEX COMMAND...: run, and it must also end within SECONDS (3x that
# under AddressSanitizer).
run_within() {
  local limit=$(($1 * slow)) start=$SECONDS; shift
  run "$@"
  if ((SECONDS - start > limit)); then echo "took $((SECONDS - start)) s, more than $limit s"; exit 1; fi
}
absent() {  # absent REGEX: stderr must not match
  if grep -Eq -- "$1" "$work/stderr"; then echo "stderr matches /$1/:"; head -c 2000 "$work/stderr"; exit 1; fi
}
sparse() { : >"$1"; truncate -s "$2" "$1"; }
replay_args=(--filter eskf --occlude 1:2 --no-plots --out "$out")
shared=$(cd "$(dirname "$0")/../../.." && pwd)/shared/data
# scenario NAME SED-EXPRESSION [APPENDED TEXT]: replay_short.yaml (a 12 s run) edited.
scenario() { sed -e "$2" "$data/replay_short.yaml" >"$work/$1.yaml"; [[ $# -lt 3 ]] || printf '%b' "$3" >>"$work/$1.yaml"; }
# rig IMU_T0_S IMU_SECONDS OTS_T0_S OTS_FRAMES [IMU_GAP_AFTER_S IMU_GAP_S]: a rig at rest, IMU at
# 200 Hz, OTS at 100 Hz, times in ns.
rig() {
  awk -v i0="$1" -v isec="$2" -v o0="$3" -v on="$4" -v ga="${5:--1}" -v gs="${6:-0}" 'BEGIN {
    print "t_ns,gx,gy,gz,ax,ay,az" > "'"$work"'/imu.csv";
    print "t_ns,qw,qx,qy,qz,px,py,pz" > "'"$work"'/ots.csv";
    for (i = 0; i * 0.005 <= isec; i++) {
      t = i0 + i * 0.005; if (ga >= 0 && t > i0 + ga) t += gs;
      printf "%.0f,0.0001,0.0002,0.0003,0.01,-0.02,9.80665\n", t * 1e9 > "'"$work"'/imu.csv";
    }
    for (i = 0; i < on; i++) printf "%.0f,1,0,0,0,0.1,0.2,1.0\n", (o0 + i * 0.01) * 1e9 > "'"$work"'/ots.csv";
  }'
}
rig_replay() {
  run 2 "$1" replay --imu "$work/imu.csv" --ots "$work/ots.csv" --format csv \
    --imu-columns 'time=t_ns:ns,gyro=gx,gy,gz:rad/s,accel=ax,ay,az:m/s2' \
    --ots-columns 'time=t_ns:ns,quat=qw,qx,qy,qz:wxyz,pos=px,py,pz:m' --rest 2 --filter eskf --occlude 4:6 --no-plots --out "$out"
}
case $case in
  alias_cycle_bench)
    printf 'name: r\na: &a [*a]\n' >"$work/r.yaml"
    run 2 "r.yaml:.*nested deeper than" bench "$work/r.yaml" --out "$out" ;;
  alias_cycle_simulate)
    printf 'name: r\na: &a [*a]\n' >"$work/r.yaml"
    run 2 "r.yaml:.*nested deeper than" simulate "$work/r.yaml" --out "$out" ;;
  alias_cycle_calibration)
    printf 'a: &a [*a]\n' >"$work/cal.yaml"
    run 2 "cal.yaml:.*nested deeper than" replay --imu "$data/small_imu.csv" --ots "$data/mostly_bad_ots.csv" \
      --calibration "$work/cal.yaml" "${replay_args[@]}" ;;
  long_unknown_key)
    # A 4 MB explicit key (the scenario cap is 4 MiB): the "did you mean" hint for an unknown key
    # must not cost the key's length times each known key's (it took 41 s).
    { echo 'name: k'; printf '? '; head -c 4000000 /dev/zero | tr '\0' 'x'; printf '\n: 1\n'; } >"$work/k.yaml"
    run_within 10 2 "k.yaml:2:3: x+\.\.\.: unknown key \(known keys: name, " bench "$work/k.yaml" --out "$out" ;;
  map_150k_keys)
    # 150 000 keys in one mapping (1.8 MB): the duplicate-key check must not compare every pair
    # (86 s).
    { echo 'name: k'; echo 'motion:'; seq -f '  k%.0f: 1' 0 149999; } >"$work/k.yaml"
    run_within 10 2 "k.yaml:3:3: motion.k0: unknown key" bench "$work/k.yaml" --out "$out" ;;
  map_150k_keys_flow)
    { echo 'name: k'; printf 'motion: {'; seq -f 'k%.0f: 1' 0 149999 | paste -sd, -; echo '}'; } >"$work/k.yaml"
    run_within 10 2 "k.yaml:2:10: motion.k0: unknown key" bench "$work/k.yaml" --out "$out" ;;
  include_merge_60k_keys)
    # An include's 60 000-key mapping merged into the scenario's: not every pair either.
    { echo 'name: k'; echo 'include: inc.yaml'; echo 'motion:'; seq -f '  k%.0f: 1' 0 59999; } >"$work/k.yaml"
    { echo 'motion:'; seq -f '  j%.0f: 1' 0 59999; } >"$work/inc.yaml"
    run_within 10 2 "k.yaml:4:3: motion.k0: unknown key" bench "$work/k.yaml" --out "$out" ;;
  billion_laughs)
    { echo 'name: lol'; echo 'l0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]'
      for i in 1 2 3 4 5 6 7 8; do p="*l$((i - 1))"; echo "l$i: &l$i [$p, $p, $p, $p, $p, $p, $p, $p, $p]"; done
    } >"$work/lol.yaml"
    run 2 "lol.yaml:.*nodes once aliases are expanded" bench "$work/lol.yaml" --out "$out" ;;
  deep_nesting)
    { printf 'name: deep\na: '; head -c 10000 /dev/zero | tr '\0' '['; head -c 10000 /dev/zero | tr '\0' ']'; echo; } >"$work/deep.yaml"
    run 2 "deep.yaml:.*nested too deeply" bench "$work/deep.yaml" --out "$out" ;;
  scenario_dev_zero)
    run 2 "/dev/zero: cannot read file: not a regular file" bench /dev/zero --out "$out" ;;
  include_dev_zero)
    printf 'name: z\ninclude: /dev/zero\n' >"$work/z.yaml"
    run 2 "z.yaml:2:10: include: cannot read included file '/dev/zero'" bench "$work/z.yaml" --out "$out" ;;
  include_passwd)
    printf 'name: p\ninclude: /etc/passwd\n' >"$work/p.yaml"
    run 2 "p.yaml:2:10: include: .*must be named \*\.yaml or \*\.yml" bench "$work/p.yaml" --out "$out"
    absent "root:" ;;
  scenario_100mb)
    sparse "$work/big.yaml" 100M
    run 2 "big.yaml: cannot read file: larger than the 4 MiB limit" bench "$work/big.yaml" --out "$out" ;;
  second_document)
    printf 'name: two\nruns: 1\n---\nruns: 2\n' >"$work/two.yaml"
    run 2 "two.yaml:4:1: a second YAML document" bench "$work/two.yaml" --out "$out" ;;
  scenario_symlink_loop)
    ln -s "$work/loop.yaml" "$work/loop.yaml"
    run 2 "loop.yaml: cannot read file: .*symbolic links" bench "$work/loop.yaml" --out "$out" ;;
  imu_sparse_2gb)
    sparse "$work/imu.csv" 2G
    run 2 "imu.csv: cannot open for reading: .*MiB limit" replay --imu "$work/imu.csv" --ots "$data/mostly_bad_ots.csv" "${replay_args[@]}" ;;
  imu_one_long_line)
    sparse "$work/imu.csv" 500M
    run 2 "imu.csv.*line 1 is longer than" replay --imu "$work/imu.csv" --ots "$data/mostly_bad_ots.csv" "${replay_args[@]}" ;;
  ots_directory)
    mkdir "$work/ots.csv"
    run 2 "ots.csv: cannot open for reading: is a directory" replay --imu "$data/small_imu.csv" --ots "$work/ots.csv" "${replay_args[@]}" ;;
  allan_sparse_2gb)
    sparse "$work/acc.txt" 2G
    run 2 "acc.txt: cannot open for reading: .*MiB limit" allan "$work/acc.txt" --rate 100 --out "$out" ;;
  # NaN figures: scenarios that can only give them are refused at load.
  accumulate_zero)
    scenario s 's/accumulate_s: 6/accumulate_s: 0/'
    run 2 "s.yaml:[0-9]+:[0-9]+: occlusion.accumulate_s: expected a number in \(0, 1000\]" bench "$work/s.yaml" --out "$out" ;;
  window_beyond_end)
    scenario s 's/  window_s: 4/  window_s: 4\n  windows: [{start_s: 50, end_s: 60}]/'
    run 2 "s.yaml:[0-9]+:[0-9]+: occlusion.windows\[0\].end_s: is beyond the run's end at 12" bench "$work/s.yaml" --out "$out" ;;
  filters_empty)
    scenario s 's/^filters: .*/filters: []/'
    run 2 "s.yaml:[0-9]+:[0-9]+: filters: is empty" bench "$work/s.yaml" --out "$out" ;;
  check_no_matching_scenario)
    printf '{"scenarios": [{"name": "other", "variants": []}]}\n' >"$work/base.json"
    run 2 "base.json: --check: the baseline has none of this run's scenarios \(replay_short\)" \
      bench "$data/replay_short.yaml" --check "$work/base.json" --out "$out" ;;
  check_invalid_baseline)
    printf '[1, 2]\n' >"$work/base.json"
    run 2 "base.json: --check: the baseline has no \"scenarios\"" bench "$data/replay_short.yaml" --check "$work/base.json" --out "$out" ;;
  check_baseline_300k_keys)
    # A 3.6 MB baseline object of 300 000 keys (the cap is 64 MiB): the duplicate-key check and the
    # insertion must not search the object for every key (34 s for 100 000).
    { printf '{'; seq -f '"k%.0f": 1' 0 299999 | paste -sd, -; echo '}'; } >"$work/base.json"
    run_within 10 2 "base.json: --check: the baseline has no \"scenarios\"" bench "$data/replay_short.yaml" \
      --check "$work/base.json" --out "$out" ;;
  check_nothing_compared)
    # The baseline names the scenario but has no figure that is a number: exit 1, not "no figure worse".
    printf '{"scenarios": [{"name": "replay_short", "variants": [{"filters": {"eskf": {"divergence_rate_deg_s": {"mean": null}}}}]}]}\n' >"$work/base.json"
    run 1 "check: no figure of this run could be compared" bench "$data/replay_short.yaml" --runs 1 --quiet --no-plots \
      --check "$work/base.json" --out "$out" ;;
  replay_no_overlap)
    rig 0 20 1000 2000
    rig_replay "ots.csv: the OTS frames .* overlap the IMU's .* by 0 s" ;;
  replay_one_ots_frame)
    rig 0 20 0 1
    rig_replay "ots.csv: .*(only 1 visible OTS frame|outside 1 Hz)" ;;
  replay_short_imu)
    rig 0 0.01 0 2000
    rig_replay "imu.csv: .*(the IMU covers only 0.01|outside 1 Hz)" ;;
  replay_imu_gap)
    rig 0 20 0 2000 10 1000
    rig_replay "imu.csv: a gap of 1000.* s in the IMU" ;;
  pivot_identical_poses)
    for i in $(seq 1 100); do echo "$i 1 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1"; done >"$work/poses.txt"
    run 2 "poses.txt: the 100 poses determine only [0-5] of the 6 unknowns" pivot "$work/poses.txt" ;;
  # Late or wrong errors: at load, exit 2.
  accumulate_huge)
    scenario s 's/accumulate_s: 6/accumulate_s: 1e308/'
    run 2 "s.yaml:[0-9]+:[0-9]+: occlusion.accumulate_s: expected a number in \(0, 1000\]" bench "$work/s.yaml" --out "$out" ;;
  rest_huge)
    scenario s 's/rest_s: 2/rest_s: 1e5/'
    run 2 "s.yaml:[0-9]+:[0-9]+: motion.rest_s: expected a number in \[0, 1000\]" bench "$work/s.yaml" --out "$out" ;;
  window_huge)
    scenario s 's/  window_s: 4/  window_s: 1e9/'
    run 2 "s.yaml:[0-9]+:[0-9]+: occlusion.window_s: " simulate "$work/s.yaml" --out "$out" ;;
  calibration_poses_huge)
    scenario s 's/^  source: truth/  source: estimated\n  poses: 10000\n  record_s: 60/'
    run 2 "s.yaml:[0-9]+:[0-9]+: calibration.poses: the pose sequence .* is longer than the 1000 s limit" bench "$work/s.yaml" --out "$out" ;;
  imu_rate_huge)
    scenario s 's/^imu:/imu:\n  rate_hz: 1e9/'
    run 2 "s.yaml:[0-9]+:[0-9]+: imu.rate_hz: expected a number in \\(0, 10000\\]" bench "$work/s.yaml" --out "$out" ;;
  name_slash)
    scenario s 's/^name: .*/name: a\/..\/b/'
    run 2 "s.yaml:[0-9]+:[0-9]+: name: must be 1 to 64 letters" bench "$work/s.yaml" --out "$out" ;;
  name_dotdot)
    scenario s 's/^name: .*/name: ".."/'
    run 2 "s.yaml:[0-9]+:[0-9]+: name: must be" bench "$work/s.yaml" --out "$out" ;;
  name_not_utf8)
    scenario s "s/^name: .*/name: a$(printf '\xff')b/"
    run 2 "s.yaml:[0-9]+:[0-9]+: name: must be" bench "$work/s.yaml" --out "$out" ;;
  out_is_file)
    : >"$work/file"
    run 2 "--out: .*exists and is not a folder" bench "$data/replay_short.yaml" --out "$work/file"
    [[ -f "$work/file" && ! -s "$work/file" ]] || { echo "--out file was changed"; exit 1; } ;;
  out_under_file)
    : >"$work/file"
    run 2 "--out: .*is not a folder" bench "$data/replay_short.yaml" --out "$work/file/sub" ;;
  out_empty)
    run 2 "--out: output path is empty" bench "$data/replay_short.yaml" --out "" ;;
  out_dev_null)
    run 2 "--out: .*/dev/null' exists and is not a folder" bench "$data/replay_short.yaml" --out /dev/null ;;
  # What a signal leaves behind: nothing next to --out.
  sigpipe)
    # stdout closed before the table is printed (`| true`, as `| head -c 10` once head is done).
    "$otsimu" bench "$data/replay_short.yaml" --runs 1 --no-plots --out "$out" 2>"$work/stderr" | true
    code=${PIPESTATUS[0]}
    [[ $code -eq 130 ]] || { echo "exit $code after SIGPIPE, expected 130"; cat "$work/stderr"; exit 1; }
    if ls -A "$work" | grep -q staging; then echo "staging folder left:"; ls -A "$work"; exit 1; fi
    [[ ! -e "$out" ]] || { echo "--out was created"; exit 1; } ;;
  sighup)
    "$otsimu" bench "$data/replay_short.yaml" --runs 50 --no-plots --quiet --out "$out" >/dev/null 2>"$work/stderr" &
    pid=$!
    for _ in $(seq 1 600); do ls -A "$work" | grep -q staging && break; sleep 0.1; done
    kill -HUP "$pid"; wait "$pid"; code=$?
    [[ $code -eq 130 ]] || { echo "exit $code after SIGHUP, expected 130"; cat "$work/stderr"; exit 1; }
    if ls -A "$work" | grep -q staging; then echo "staging folder left:"; ls -A "$work"; exit 1; fi
    [[ ! -e "$out" ]] || { echo "--out was created"; exit 1; } ;;
  sighup_ignored)
    # Under nohup (SIGHUP ignored on entry) the run goes on and writes its results.
    ( trap '' HUP; exec "$otsimu" bench "$data/replay_short.yaml" --runs 50 --no-plots --quiet --out "$out" >/dev/null 2>"$work/stderr" ) &
    pid=$!
    for _ in $(seq 1 600); do ls -A "$work" | grep -q staging && break; sleep 0.1; done
    kill -HUP "$pid"; wait "$pid"; code=$?
    [[ $code -eq 0 ]] || { echo "exit $code with SIGHUP ignored, expected 0"; cat "$work/stderr"; exit 1; }
    [[ -f "$out/summary.json" ]] || { echo "no summary.json"; exit 1; } ;;
  stale_staging)
    sleep 0 & dead=$!; wait "$dead"
    mkdir -p "$work/.out.staging-$dead-0/plots"
    run 0 "" pivot "$shared/pivot-poses/pivot_poses.txt" --out "$out"
    if ls -A "$work" | grep -q staging; then echo "stale staging folder not removed:"; ls -A "$work"; exit 1; fi ;;
  # Unclear messages made clear.
  allan_constant)
    awk 'BEGIN { print "t_ns,sensor,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z";
                 for (i = 0; i < 20000; i++) printf "%.0f,I2,0.001,0,0,0,0,9.81\n", (i + 1) * 10000000 }' >"$work/imu.csv"
    run 2 "the data are constant" allan "$work/imu.csv" --rate 100 --out "$out" ;;
  csv_bom)
    rig 0 20 0 2000
    # A byte order mark, then a name with a control byte: the mark is dropped, the byte shown.
    { printf '\xef\xbb\xbf\x01time,qw,qx,qy,qz,px,py,pz\n'; tail -n +2 "$work/ots.csv"; } >"$work/ots2.csv"
    mv "$work/ots2.csv" "$work/ots.csv"
    rig_replay 'no column named "t_ns" in the header of 8 columns \("\\x01time", "qw"' ;;
  csv_wide_line)
    rig 0 20 0 2000
    { head -c 10000000 /dev/zero | tr '\0' ','; echo; } >>"$work/ots.csv"
    rig_replay "ots.csv: line 2002 is longer than 65536 bytes"
    [[ $(wc -c <"$work/stderr") -lt 2000 ]] || { echo "message of $(wc -c <"$work/stderr") bytes"; exit 1; } ;;
  *) echo "unknown case $case"; exit 1 ;;
esac
