#!/usr/bin/env bash
# Install the Debian packages dstmd needs and build it (Release) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends \
  build-essential cmake g++ \
  libeigen3-dev libxsimd-dev libtoml11-dev libcli11-dev libfmt-dev nlohmann-json3-dev \
  libgtest-dev libbenchmark-dev libomp-dev \
  lammps openmpi-bin
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
