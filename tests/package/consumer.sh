#!/usr/bin/env bash
# Installs the build tree into a fresh prefix (cmake --install) and builds and runs a project
# outside otsimu's tree against it with find_package(otsimu): otsimu::fusion alone, and
# otsimu::sim with the installed model (the source tree's models/ hidden from it).
# Usage: consumer.sh BUILD_DIR WORK_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/otsimu"
test -f "$work/prefix/share/otsimu/models/testbed.xml"
test -f "$work/prefix/lib/cmake/otsimu/otsimuConfig.cmake" || test -f "$work/prefix/lib/"*/cmake/otsimu/otsimuConfig.cmake
cmake -S "$here/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/consumer" -j2 >/dev/null
"$work/consumer/fusion_only"
# Where the installed library finds its model when its source tree is not there: the installed
# copy, named by OTSIMU_MODELS_DIR as a relocated install would.
OTSIMU_MODELS_DIR="$work/prefix/share/otsimu/models" "$work/consumer/with_sim"
# The fusion core needs nothing but Eigen (and the C++ runtime) at link time.
if ldd "$work/consumer/fusion_only" | grep -qi -e mujoco -e yaml -e hdf5; then
  echo "fusion_only links more than Eigen:"; ldd "$work/consumer/fusion_only"; exit 1
fi
"$work/prefix/bin/otsimu" --help >/dev/null
# The same tree as a Debian package.
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/deb" >/dev/null)
deb=$(ls "$work"/deb/otsimu_*_amd64.deb)
dpkg-deb -f "$deb" Depends | grep -q libmujoco2.2.2
dpkg-deb -c "$deb" > "$work/deb/contents.txt"
for f in ./usr/bin/otsimu ./usr/share/otsimu/models/testbed.xml ./usr/include/otsimu/fusion/filters/eskf.hpp; do
  grep -q " $f\$" "$work/deb/contents.txt" || { echo "$deb lacks $f"; exit 1; }
done
echo "consumer project built and ran against $work/prefix"
