#!/usr/bin/env bash
# Configures and builds otsimu. Usage: tools/build.sh [BUILD_DIR] [extra cmake args...]
# BUILD_DIR defaults to build/. Re-running only rebuilds what changed.
# When ccache is installed, every compile goes through it (OTSIMU_NO_CCACHE=1 turns it off). Paths
# are hashed relative to the checkout, so a fresh clone elsewhere (CI's) reuses the objects of an
# earlier build of the same sources.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build}
shift || true
# (With -g, CCACHE_NOHASHDIR lets an object's debug info name another checkout's folders.)
launcher=(-UCMAKE_C_COMPILER_LAUNCHER -UCMAKE_CXX_COMPILER_LAUNCHER)
if [[ -z ${OTSIMU_NO_CCACHE:-} ]] && command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
fi
cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
cmake --build "$dir" -j"$(nproc)"
