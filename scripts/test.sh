#!/usr/bin/env bash
# Build (if needed) and run the whole test suite through ctest, at 1 and 2 OpenMP threads
# where a test asks for it.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j2 --timeout 1500
