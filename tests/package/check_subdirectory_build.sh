#!/usr/bin/env bash
# Package.OutsideProjectBuildsDstmdAsASubdirectory: configure subdirectory_consumer/ (which
# add_subdirectory()s this source tree) with a fresh CMake, GTest, benchmark and CLI11 made
# unfindable; build it (the library is compiled again, as the consumer's); check that the
# library still gets dstmd's flags and the consumer's own code does not; run the example
# driver and check its table.
#   check_subdirectory_build.sh <source dir> <cmake> <c++ compiler> [build type]
set -euo pipefail
src=$(cd "$1" && pwd); cmake=$2; cxx=$3; type=${4:-Release}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/dstmd-subdirectory.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cp -r "$here/subdirectory_consumer" "$tmp/consumer"
"$cmake" -S "$tmp/consumer" -B "$tmp/build" -DDSTMD_SOURCE_DIR="$src" \
  -DCMAKE_BUILD_TYPE="$type" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DCMAKE_DISABLE_FIND_PACKAGE_GTest=ON -DCMAKE_DISABLE_FIND_PACKAGE_benchmark=ON \
  -DCMAKE_DISABLE_FIND_PACKAGE_CLI11=ON > "$tmp/configure.log" 2>&1 \
  || { cat "$tmp/configure.log"; fail "configure"; }
"$cmake" --build "$tmp/build" -j2 > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "build"; }

commands=$tmp/build/compile_commands.json
grep '"command"' "$commands" | grep 'dstmd_lib.dir' | grep -e '-ffp-contract=off' > /dev/null \
  || fail "the library is not compiled with dstmd's flags (-ffp-contract=off)"
if grep '"command"' "$commands" | grep 'shear_driver.dir' | grep -E -e "ffp-contract|march|-W[a-z]"; then
  fail "the consumer's code gets dstmd's private flags (above)"
fi

"$tmp/build/shear_driver" 256 4000 500 | tee "$tmp/driver.out"
awk -f "$here/check_driver_output.awk" "$tmp/driver.out"
