#!/usr/bin/env bash
# `otsimu render` checks what ffmpeg left: an encoder that exits 0 with a truncated file (as ffmpeg
# does on a full file system) is an error, and the previous clip is left as it was.
# Usage: render_truncated.sh OTSIMU SCENARIO WORKDIR
set -u
otsimu=$1 scenario=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cat >"$work/ffmpeg" <<'SH'
#!/bin/sh
for a; do last=$a; done
# An ftyp box, then an mdat box that claims more bytes than were written.
printf '\000\000\000\020ftypisom\000\000\002\000\000\001\000\000mdat' >"$last"
cat >/dev/null
exit 0
SH
chmod +x "$work/ffmpeg"
echo previous >"$work/clip.mp4"
"$otsimu" render "$scenario" --out "$work/clip.mp4" --from 5 --to 6 --fps 10 --size 160x120 --filter eskf --quiet \
  --format mp4 --ffmpeg "$work/ffmpeg" >"$work/stdout" 2>"$work/stderr"
code=$?
[[ $code -eq 3 ]] || { echo "exit $code, expected 3"; cat "$work/stderr"; exit 1; }
grep -q "ffmpeg exited 0 but its output is truncated" "$work/stderr" || { cat "$work/stderr"; exit 1; }
if grep -q "wrote" "$work/stderr"; then echo "says it wrote the clip"; cat "$work/stderr"; exit 1; fi
[[ $(cat "$work/clip.mp4") == previous ]] || { echo "the previous clip was replaced"; exit 1; }
if ls -A "$work" | grep -q '^\.clip'; then echo "temporary file left:"; ls -A "$work"; exit 1; fi
