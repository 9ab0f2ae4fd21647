#!/usr/bin/env bash
# Folds the inputs a longer run found (BUILD_DIR/fuzz/work/<harness>/new) into the harness's
# corpus in the repository and minimises it (libFuzzer -merge=1: the smallest set of inputs with
# the same coverage). Reproducers of fixed findings live in fuzz/regressions/<harness>/ and are
# not touched.
# Usage: fuzz/minimise.sh BUILD_DIR HARNESS
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "$1" && pwd) harness=$2
bin=$build/fuzz/$harness
corpus=$root/fuzz/corpus/$harness
work=$build/fuzz/work/$harness
mkdir -p "$work/new" "$corpus"
rm -rf "$work/merged" && mkdir -p "$work/merged"
cd "$work"
"$bin" -merge=1 -rss_limit_mb=2048 -timeout=1 "$work/merged" "$corpus" "$work/new" >"$work/merge.log" 2>&1
rm -rf "$corpus" && mv "$work/merged" "$corpus" && rm -rf "$work/new"
echo "$harness: $(ls "$corpus" | wc -l) inputs, $(du -sk "$corpus" | cut -f1) KiB"
