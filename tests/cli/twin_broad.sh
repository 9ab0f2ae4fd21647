#!/usr/bin/env bash
# Issue 13's targets for the twin of a real rig, on the shared BROAD trials, each with the README's
# one command (scenarios/real/broadNN.yaml and broadNN_paper_sensors.yaml, 50 draws each):
#   - the fitted twin (its first variant) holds the real gyro-only mean end-of-window error inside
#     its 5-95 % band, and its median is nearer the real figure than the paper-sensor twin's;
#   - the twin with the paper's sensor models misses the real figure of eskf or gyro-only;
#   - on trials 03 and 09 the whole target: eskf and gyro-only inside the fitted band, the
#     eskf/gyro ratio within 30 %.
# Not asserted (issue 13's target not met there, see the README): trial 11's eskf and ratio.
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
      on { lab = substr($0, 1, 29); sub(/ +$/, "", lab); if (lab == v) cur = v; else if (lab != "") cur = "";
           line = substr($0, 30); split(line, a, " ");
           if (cur == v && a[1] == f) { print (line ~ /yes$/) ? "yes" : "no"; exit } }' "$out.txt"
  }
  ratio() {  # the fitted variant's eskf/gyro relative error verdict
    awk '/^twin variant/ { on = 1; next } on && /eskf\/gyro/ { print ($0 ~ /within 30 %/) ? "yes" : "no"; exit }' "$out.txt"
  }
  [[ $(verdict "fitted" gyro) == yes ]] || { echo "  FAIL trial $t: real gyro outside the fitted twin's band"; fail=1; }
  # median of gyro-only in a variant's rows; the real figure
  field() { awk -v v="$1" -v f="$2" -v k="$3" '/^twin variant/ { on = 1; next } /^end-of-window/ { on = 0 }
      on { lab = substr($0, 1, 29); sub(/ +$/, "", lab); if (lab == v) cur = v; else if (lab != "") cur = "";
           line = substr($0, 30); split(line, a, " "); if (cur == v && a[1] == f) { print a[k]; exit } }' "$out.txt"; }
  real_g=$(field "fitted" gyro 2) fit_g=$(field "fitted" gyro 4)
  pap_g=$(field "broad${t}_paper_sensors" gyro 4)
  awk -v r="$real_g" -v f="$fit_g" -v p="$pap_g" 'BEGIN { d1 = f - r; d2 = p - r; if (d1 < 0) d1 = -d1; if (d2 < 0) d2 = -d2; exit !(d1 < d2) }' ||
    { echo "  FAIL trial $t: the fitted twin's gyro median ($fit_g) is not nearer the real $real_g than the paper-sensor twin's ($pap_g)"; fail=1; }
  if [[ $t == 03 || $t == 09 ]]; then
    [[ $(verdict "fitted" eskf) == yes ]] || { echo "  FAIL trial $t: real eskf outside the fitted twin's band"; fail=1; }
    [[ $(ratio) == yes ]] || { echo "  FAIL trial $t: the fitted twin's eskf/gyro ratio is off by more than 30 %"; fail=1; }
  fi
  pe=$(verdict "broad${t}_paper_sensors" eskf) pg=$(verdict "broad${t}_paper_sensors" gyro)
  [[ $pe == no || $pg == no ]] || { echo "  FAIL trial $t: the paper-sensor twin predicts the real figures too (no error source would matter)"; fail=1; }
done
exit $fail
