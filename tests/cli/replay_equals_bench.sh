#!/usr/bin/env bash
# `otsimu replay` of what `otsimu simulate` wrote gives `otsimu bench`'s figures for that run,
# with the calibration estimated per run and with the truth calibration.
# The bench estimates the calibration per run (replay_estimated.yaml); `otsimu calibrate --run 0`
# writes that run's estimate, which the replay is given. Usage: replay_equals_bench.sh OTSIMU DATA WORK
set -eu
otsimu=$1 data=$2 work=$3
scenario=$data/replay_estimated.yaml
rm -rf "$work"
mkdir -p "$work"
"$otsimu" simulate "$scenario" --out "$work/sim" >/dev/null
"$otsimu" calibrate "$scenario" --run 0 --out "$work/cal" >/dev/null
"$otsimu" bench "$scenario" --runs 1 --quiet --no-plots --out "$work/bench" >"$work/bench.txt"
"$otsimu" replay --imu "$work/sim/imu.csv" --ots "$work/sim/ots.csv" --truth "$work/sim/truth.csv" --rest 2 \
  --calibration "$work/cal/calibration.json" --sensors "$scenario" --filter paper,eskf,gyro --occlude 8:12 --motion-calibration off \
  --no-plots --out "$work/replay" >"$work/replay.txt" 2>/dev/null
# The table rows of the three filters, without the variant label: rate mean/rms/p95, predicted,
# tip error, visible RMS fused / OTS, NEES, as printed (4 decimals for the rates).
rows() { grep -E '^ *[^ ]* *(paper|eskf|gyro) ' "$1" | sed -E 's/^.*(paper|eskf|gyro) /\1 /'; }
if ! diff <(rows "$work/bench.txt") <(rows "$work/replay.txt"); then
  echo "replay and bench differ (< bench, > replay)"; exit 1
fi
[[ $(rows "$work/replay.txt" | wc -l) -eq 3 ]] || { echo "expected 3 filter rows"; cat "$work/replay.txt"; exit 1; }
grep -q '"reference": "truth"' "$work/replay/summary.json"

# The same in one step with the truth calibration: `otsimu simulate` writes calibration.yaml, the
# calibration the bench gave the filters in that run.
scenario=$data/replay_short.yaml
"$otsimu" simulate "$scenario" --out "$work/sim_truth" >/dev/null
"$otsimu" bench "$scenario" --runs 1 --quiet --no-plots --out "$work/bench_truth" >"$work/bench_truth.txt"
"$otsimu" replay --imu "$work/sim_truth/imu.csv" --ots "$work/sim_truth/ots.csv" --truth "$work/sim_truth/truth.csv" \
  --calibration "$work/sim_truth/calibration.yaml" --sensors "$scenario" --filter paper,eskf,gyro --occlude 8:12 --motion-calibration off \
  --no-plots --out "$work/replay_truth" >"$work/replay_truth.txt" 2>/dev/null
if ! diff <(rows "$work/bench_truth.txt") <(rows "$work/replay_truth.txt"); then
  echo "replay with simulate's calibration.yaml and bench differ (< bench, > replay)"; exit 1
fi
[[ $(rows "$work/replay_truth.txt" | wc -l) -eq 3 ]] || { echo "expected 3 filter rows"; cat "$work/replay_truth.txt"; exit 1; }
