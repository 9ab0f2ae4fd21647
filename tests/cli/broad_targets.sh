#!/usr/bin/env bash
# The real-rig targets on the shared BROAD trials, each with the README's one command (five 5 s
# windows during movement, the optical stream thinned to 20 Hz, the full-rate stream as reference),
# once as recorded and once with a 0.3 deg/s per-axis gyro bias step injected after the rest:
#   - eskf end-of-window error (mean over the windows) <= gyro-only's: fusion never hurts;
#   - with the bias step, eskf <= 0.5 x gyro-only;
#   - eskf mean NEES at the windows' ends within 3x of its 95 % band, no re-initialisation;
#   - eskf visible-phase RMS <= the thinned raw OTS's (both against the full-rate frames);
#   - the estimated IMU-OTS time offset the same within 1 ms on every trial.
# Usage: broad_targets.sh OTSIMU BROAD_DIR WORK [TRIAL...]
set -u
otsimu=$1 broad=$2 work=$3
shift 3
trials=("$@")
[[ ${#trials[@]} -gt 0 ]] || trials=(03_undisturbed_slow_rotation_C 09_undisturbed_fast_rotation_with_breaks_B 11_undisturbed_slow_translation_B)
rm -rf "$work"; mkdir -p "$work"
fail=0
offsets=()
# mean of column COL over the rows of FILTER in runs.csv
mean() { awk -F, -v f="$2" -v c="$3" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == c) k = i; next }
  $4 == f { s += $k; n++ } END { if (!k || !n) exit 1; printf "%.6g", s / n }' "$1" || echo "no-such-column"; }
for t in "${trials[@]}"; do
  for mode in recorded step; do
    out=$work/$t-$mode
    extra=(); [[ $mode == step ]] && extra=(--inject-bias-step 0.3)
    if ! "$otsimu" replay --hdf5 "$broad/$t.hdf5" --ots-rate 20 --rest auto --windows 5:5:10 \
        --filter eskf,paper,gyro --no-plots "${extra[@]}" --out "$out" >"$out.txt" 2>"$out.err"; then
      echo "$t $mode: replay failed"; cat "$out.err"; fail=1; continue
    fi
    e=$(mean "$out/runs.csv" eskf end_error_deg) g=$(mean "$out/runs.csv" gyro end_error_deg)
    v=$(mean "$out/runs.csv" eskf rms_visible_deg) raw=$(mean "$out/runs.csv" eskf rms_visible_raw_ots_deg)
    echo "$t $mode: end error eskf $e deg, gyro $g deg; visible RMS eskf $v deg, raw OTS $raw deg"
    for x in "$e" "$g" "$v" "$raw"; do
      [[ $x =~ ^-?[0-9.]+(e[-+]?[0-9]+)?$ ]] || { echo "  FAIL: '$x' is not a figure (runs.csv changed?)"; fail=1; continue 2; }
    done
    grep -Eq "^(health: no warnings|warning: [a-z]+:)$" "$out.txt" || { echo "  FAIL: no health block"; fail=1; }
    if [[ $mode == recorded ]]; then
      awk -v e="$e" -v g="$g" 'BEGIN { exit !(e <= g) }' || { echo "  FAIL: eskf end error above gyro-only's"; fail=1; }
      awk -v v="$v" -v r="$raw" 'BEGIN { exit !(v <= r) }' || { echo "  FAIL: eskf visible RMS above the raw OTS's"; fail=1; }
      # The health block lists NEES and re-initialisation trouble per filter.
      if sed -n '/^warning: eskf:/,/^warning: [a-z]*:$/p' "$out.txt" | grep -Eq "mean NEES|re-initialisations"; then
        echo "  FAIL: eskf health:"; sed -n '/^warning: eskf:/,/^warning: [a-z]*:$/p' "$out.txt"; fail=1
      fi
      o=$(sed -nE 's/^  time offset: ([-+0-9.]+) .*/\1/p' "$out.txt")
      [[ $o =~ ^[-+]?[0-9.]+$ ]] || { echo "  FAIL: no time offset in the output"; fail=1; }
      offsets+=("$o")
    else
      awk -v e="$e" -v g="$g" 'BEGIN { exit !(e <= 0.5 * g) }' || { echo "  FAIL: with a bias step eskf is not <= 0.5 x gyro-only"; fail=1; }
    fi
  done
done
echo "time offsets [ms]: ${offsets[*]}"
if [[ ${#offsets[@]} -gt 1 ]]; then
  printf '%s\n' "${offsets[@]}" | awk 'NR == 1 { lo = hi = $1 } { if ($1 < lo) lo = $1; if ($1 > hi) hi = $1 }
    END { if (hi - lo > 1.0) { print "FAIL: offsets spread " hi - lo " ms > 1 ms"; exit 1 } }' || fail=1
fi
exit $fail
