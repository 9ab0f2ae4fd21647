#!/usr/bin/env bash
# A real Slurm: starts a single-node cluster (munged, slurmctld, slurmd on loopback, every file
# under WORK/cluster, via ../shared/slurm/slurm-local.sh), submits a 4-shard sweep as a job array
# with its dependent merge (tools/slurm/submit.sh --wait), checks the merge against one process
# (summary.json without timing fields, runs.csv, the file list), and stops every daemon it started
# (checked: none is left). Usage: slurm_sweep.sh OTSIMU DATA WORK SLURM_LOCAL
set -eu
otsimu=$(realpath "$1") data=$(realpath "$2") work=$(realpath -m "$3") slurm_local=$4
here=$(cd "$(dirname "$0")" && pwd)
submit=$here/../../tools/slurm/submit.sh
t0=$(date +%s.%N)
fail() { echo "FAIL: $*"; exit 1; }
[[ -x $slurm_local ]] || fail "no $slurm_local (the shared single-node Slurm recipe)"
[[ $(id -u) -eq 0 ]] || fail "needs root (munged and slurmd run as root here)"
command -v slurmctld >/dev/null || fail "slurmctld is not installed (tools/setup.sh)"
rm -rf "$work"
mkdir -p "$work"
cluster=$work/cluster
# Ports of our own, so a cluster another test or worktree runs on the defaults is not disturbed.
base=$((20000 + ($$ % 5000) * 2))
export SLURM_LOCAL_CTLD_PORT=$base SLURM_LOCAL_SLURMD_PORT=$((base + 1)) SLURM_LOCAL_CPUS=8 SLURM_LOCAL_MINJOBAGE=5
stop() {
  "$slurm_local" stop "$cluster" >"$work/stop.log" 2>&1 || true
}
trap stop EXIT
"$slurm_local" start "$cluster" >"$work/start.log" 2>&1 || { cat "$work/start.log"; fail "the cluster did not start"; }
# shellcheck disable=SC1091
. "$cluster/env.sh"

scenario=$data/sweep_small.yaml
grid=(--grid occlusion.accumulate_s=3,5 --grid ots.rate_hz=10,20)
"$otsimu" sweep "$scenario" "${grid[@]}" --threads 2 --quiet --out "$work/one" >/dev/null
"$submit" --wait 4 "$work/slurm" "$otsimu" sweep "$scenario" "${grid[@]}" >"$work/submit.log" 2>&1 || {
  cat "$work/submit.log"; cat "$work"/slurm.parts/slurm-*.out 2>/dev/null | tail -30; fail "the job array or its merge failed"; }
cat "$work/submit.log"
numbers() { grep -vE '"(wall_s|runs_per_s|physics_s|threads)":' "$1/summary.json"; }
diff <(numbers "$work/one") <(numbers "$work/slurm") >/dev/null || fail "summary.json of the Slurm merge differs"
cmp -s "$work/one/runs.csv" "$work/slurm/runs.csv" || fail "runs.csv of the Slurm merge differs"
diff <(cd "$work/one" && find . -type f | sort) <(cd "$work/slurm" && find . -type f | sort) || fail "different files"
for i in 0 1 2 3; do [[ -f $work/slurm.parts/$i/part.otsimu ]] || fail "no part of array task $i"; done

trap - EXIT
stop
set +e
"$slurm_local" status "$cluster" >/dev/null 2>&1
rc=$?
set -e
[[ $rc -eq 3 ]] || { cat "$work/stop.log"; fail "daemons left running after stop (status $rc)"; }
for pidfile in "$cluster"/pids/*; do
  [[ -f $pidfile ]] || continue
  pid=$(cat "$pidfile")
  if [[ -d /proc/$pid ]] && tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q "$cluster/"; then fail "process $pid still runs"; fi
done
echo "slurm_sweep: ok in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}') s (start, 4-task array + merge, stop)"
