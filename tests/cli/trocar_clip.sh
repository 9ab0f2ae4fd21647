#!/usr/bin/env bash
# `otsimu trocar --clip` end to end: the hand-occluded MIS scene rendered over the last half second
# of the window decodes with the frame count asked for, beside the study's own outputs.
# Usage: trocar_clip.sh OTSIMU SCENARIO WORKDIR
set -euo pipefail
otsimu=$1 scenario=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
# 14.5 s to 15 s at 30 frames per second: 16 frames.
"$otsimu" trocar "$scenario" --runs 2 --clip --clip-from 14.5 --out "$work/out" >"$work/stdout" 2>"$work/stderr"
grep -q "wrote .*clip.mp4: 16 frames, 640 x 480 px, 30 fps" "$work/stderr" || { cat "$work/stderr"; exit 1; }
grep -q "line of sight: 100.0 % of the window's OTS frames hidden" "$work/stdout" || { cat "$work/stdout"; exit 1; }
for f in summary.json runs.csv tip_error.png clip.mp4; do
  [[ -s "$work/out/$f" ]] || { echo "missing $f"; ls -la "$work/out"; exit 1; }
done
got=$(ffprobe -v error -count_frames -select_streams v:0 \
  -show_entries stream=codec_name,width,height,nb_read_frames -of csv=p=0 "$work/out/clip.mp4")
[[ "$got" == "h264,640,480,16" ]] || { echo "ffprobe: $got, expected h264,640,480,16"; exit 1; }
