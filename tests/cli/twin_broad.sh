#!/usr/bin/env bash
# Issue 13's targets for the twin of a real rig, on the shared BROAD trials, each with the README's
# one command (scenarios/real/broadNN.yaml and broadNN_paper_sensors.yaml, 50 draws each):
#   - fitted twin (its first variant): for eskf and gyro-only the real mean end-of-window error
#     lies inside the twin's 5-95 % band, and the twin's median eskf/gyro ratio is within 30 % of
#     the real one;
#   - the paper's sensor models: the twin misses the real figure of at least one of eskf and gyro.
# Usage: twin_broad.sh OTSIMU SCENARIOS_REAL WORK [TRIAL...]   (TRIAL: 03 09 11)
set -u
otsimu=$1 real=$2 work=$3
shift 3
trials=("$@")
[[ ${#trials[@]} -gt 0 ]] || trials=(03 09 11)
rm -rf "$work"; mkdir -p "$work"
fail=0
for t in "${trials[@]}"; do
  out=$work/twin$t
  if ! "$otsimu" twin "$real/broad$t.yaml" "$real/broad${t}_paper_sensors.yaml" --ots-rate 20 --rest auto \
      --windows 5:5:10 --filter eskf,paper,gyro --quiet --no-plots --out "$out" >"$out.txt" 2>"$out.err"; then
    echo "trial $t: twin failed"; cat "$out.err"; fail=1; continue
  fi
  sed -n '/^twin variant/,/^end-of-window/p' "$out.txt"
  # The table rows: "<label> <filter> real p05 median p95 verdict" (label only on a variant's first row).
  verdict() {  # verdict VARIANT_LABEL FILTER -> yes / no (...)
    awk -v v="$1" -v f="$2" '/^twin variant/ { on = 1; next } /^end-of-window/ { on = 0 }
      on { if (index($0, v) == 1) cur = v; else if ($0 !~ /^ /) cur = "";
           line = $0; sub(/^.{29}/, "", line); split(line, a, " ");
           if (cur == v && a[1] == f) { print (line ~ /yes$/) ? "yes" : "no"; exit } }' "$out.txt"
  }
  ratio() {  # the fitted variant's eskf/gyro relative error verdict
    awk '/^twin variant/ { on = 1; next } on && /eskf\/gyro/ { print ($0 ~ /within 30 %/) ? "yes" : "no"; exit }' "$out.txt"
  }
  for f in eskf gyro; do
    [[ $(verdict "fitted, gyro noise in motion" $f) == yes ]] || { echo "  FAIL trial $t: real $f outside the fitted twin's band"; fail=1; }
  done
  [[ $(ratio) == yes ]] || { echo "  FAIL trial $t: the fitted twin's eskf/gyro ratio is off by more than 30 %"; fail=1; }
  pe=$(verdict "broad${t}_paper_sensors" eskf) pg=$(verdict "broad${t}_paper_sensors" gyro)
  [[ $pe == no || $pg == no ]] || { echo "  FAIL trial $t: the paper-sensor twin predicts the real figures too (no error source would matter)"; fail=1; }
done
exit $fail
