#!/usr/bin/env bash
# `--figures png|pdf|svg`: the figures of a command in the format asked for, and no other; a PDF
# with its text selectable (pdftotext, when poppler-utils is installed); a bad format refused
# with exit 2 before anything is written.
# Usage: figures.sh OTSIMU DATA_DIR WORK
set -u
otsimu=$1 data=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
"$otsimu" bench "$data/sweep_small.yaml" --runs 2 --threads 1 --quiet --figures svg --out "$work/svg" >/dev/null ||
  fail "bench --figures svg"
ls "$work/svg/plots/"*.svg >/dev/null 2>&1 || fail "no SVG figure"
ls "$work/svg/plots/"*.png >/dev/null 2>&1 && fail "PNG figures beside the SVGs"
grep -q "<title>sweep_small" "$work/svg/plots/error_sweep_small_0.svg" || fail "the SVG has no <title>"
"$otsimu" bench "$data/sweep_small.yaml" --runs 2 --threads 1 --quiet --figures pdf --out "$work/pdf" >/dev/null ||
  fail "bench --figures pdf"
pdf=$work/pdf/plots/error_sweep_small_0.pdf
[[ -f $pdf ]] || fail "no PDF figure"
if command -v pdftotext >/dev/null; then
  pdftotext "$pdf" - | grep -q "time since tracking start" || fail "no selectable text in $pdf"
fi
out=$("$otsimu" bench "$data/sweep_small.yaml" --figures jpg --out "$work/jpg" 2>&1 >/dev/null)
[[ $? -eq 2 ]] || fail "--figures jpg: exit code not 2"
grep -q "figures" <<<"$out" || fail "--figures jpg: the message does not name the option: $out"
[[ -e $work/jpg ]] && fail "--figures jpg: $work/jpg was written"
echo ok
