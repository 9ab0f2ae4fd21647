#!/usr/bin/env bash
# Installs the Debian packages otsimu needs. Idempotent, and silent when everything is present.
# Usage (as root on Debian 12): tools/setup.sh
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  ccache                            # compiler cache: tools/build.sh rebuilds unchanged sources from it
  libmujoco-dev libmujoco-samples   # physics (2.2.2) and the testspeed sample used by the speed benchmark
  libeigen3-dev                     # linear algebra (fusion links this alone)
  libyaml-cpp-dev                   # scenario files
  catch2                            # unit tests (v2 single header, Catch.cmake)
  libbenchmark-dev                  # Google Benchmark for the speed targets
  libosmesa6-dev                    # offscreen rendering context
  libpng-dev                        # PNG frames of clips
  nlohmann-json3-dev                # JSON of summaries, calibration files and baselines
  libcli11-dev                      # the otsimu command line
  libfmt-dev                        # text formatting of reports and tables
  libcairo2-dev fonts-dejavu-core   # figures in PNG, PDF and SVG with a real font
  poppler-utils                     # pdftotext/pdffonts in the tests of the PDF figures
  libhdf5-dev                       # HDF5 recordings (BROAD dataset), read with the C API
  ffmpeg                            # MP4 clips and ffprobe in the render tests
  clang-14 libclang-rt-14-dev        # libFuzzer + ASan/UBSan runtimes for the fuzz build (OTSIMU_FUZZ, fuzz/)
  python3                           # the fit of the paper tables revisited (scenarios/studies/tables_fit.py)
  parallel                          # GNU parallel: sharded sweeps on one machine (tests/cli/shard_merge.sh)
  slurmctld slurmd slurm-client munge  # a real single-node Slurm for the `slurm` test label
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: missing packages: ${missing[*]} (run as root to install them)" >&2
    exit 1
  fi
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
