#!/usr/bin/env bash
# Runs one fuzz harness of a fuzz build (OTSIMU_FUZZ=ON) for longer than its ctest entry, on one
# core, over its corpus; new inputs go to BUILD_DIR/fuzz/work/<harness>/new, never into the
# repository (fuzz/minimise.sh folds them in). Prints the executions done.
# Usage: fuzz/run.sh BUILD_DIR HARNESS SECONDS [libFuzzer flags...]
#   e.g. fuzz/run.sh build-fuzz fuzz_scenario 3600
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "$1" && pwd) harness=$2 seconds=$3
shift 3
bin=$build/fuzz/$harness
[[ -x $bin ]] || { echo "run.sh: no $bin (configure with -DOTSIMU_FUZZ=ON and build)" >&2; exit 2; }
work=$build/fuzz/work/$harness
mkdir -p "$work/new"
dirs=("$work/new" "$root/fuzz/corpus/$harness")
[[ -d $root/fuzz/regressions/$harness ]] && dirs+=("$root/fuzz/regressions/$harness")
log=$work/run-$(date -u +%Y%m%dT%H%M%SZ).log
cd "$work"
set +e
"$bin" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=1 -print_final_stats=1 \
  -artifact_prefix="$work/" "$@" "${dirs[@]}" >"$log" 2>&1
rc=$?
set -e
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
echo "$harness: rc=$rc executions=${execs:-?} log=$log"
exit $rc
