#!/usr/bin/env bash
# Package.OutsideProjectBuildsAgainstTheInstalledPackage: install the built tree into a
# temporary prefix, check what was installed and what the exported target carries, then
# build outside projects against it with a fresh CMake: a copy of examples/shear_driver
# (run, its table checked) and one that includes every public header (and must not find a
# private one).
#   check_installed_package.sh <source dir> <build dir> <cmake> <c++ compiler> [build type]
set -euo pipefail
src=$(cd "$1" && pwd); build=$(cd "$2" && pwd); cmake=$3; cxx=$4; type=${5:-Release}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/dstmd-package.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== install into $prefix"
"$cmake" --install "$build" --prefix "$prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "install"; }
# The library directory is lib/ or, for a /usr prefix, lib/<multiarch>/ (GNUInstallDirs).
package=$(dirname "$(find "$prefix" -path '*/cmake/dstmd/dstmdConfig.cmake' | head -n 1)")
[ "$package" != . ] || fail "dstmdConfig.cmake was not installed"
for f in bin/dstmd "${package#$prefix/}/../../libdstmd.a" "${package#$prefix/}/dstmdConfigVersion.cmake" \
         "${package#$prefix/}/dstmdTargets.cmake"; do
  [ -f "$prefix/$f" ] || fail "$f was not installed"
done
links=$(find "$prefix" -type l)
[ -z "$links" ] || fail "symbolic links installed: $links"
# Every public header, the kernels' included, and nothing else.
(cd "$src/include" && find dstmd -path dstmd/kernels -prune -o -name '*.hpp' -print
 cd "$src" && find kernels -name '*.hpp' | sed 's|^|dstmd/|') | sort > "$tmp/expected"
(cd "$prefix/include" && find dstmd -type f) | sort > "$tmp/installed"
diff "$tmp/expected" "$tmp/installed" || fail "installed headers differ from the public ones (< missing, > extra)"
echo "$(wc -l < "$tmp/installed") headers installed"

echo "== the exported target"
# No path of this source or build tree, none of dstmd's own flags, no Eigen/toml11.
if grep -n -E -e "$src|$build|ffp-contract|march|-W[a-z]|Eigen|toml11|dstmd_build_flags" \
     "$package"/*.cmake | grep -v -E '^[^:]+:[0-9]+:[[:space:]]*#'; then
  fail "the installed package refers to the lines above"
fi

# Outside projects live outside the source tree: copies of them.
cp -r "$src/examples/shear_driver" "$tmp/shear_driver"
mkdir "$tmp/headers"
cp "$here/installed_headers/CMakeLists.txt" "$tmp/headers/"
{ sed 's|.*|#include <&>|' "$tmp/installed"; echo 'int main() { return 0; }'; } > "$tmp/headers/all_headers.cpp"
# A consumer needs neither Eigen nor toml11: refuse to find them.
common=(-DCMAKE_BUILD_TYPE="$type" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix"
        -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
        -DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON -DCMAKE_DISABLE_FIND_PACKAGE_toml11=ON)

echo "== every public header compiles from the installed package"
"$cmake" -S "$tmp/headers" -B "$tmp/headers/build" "${common[@]}" > "$tmp/headers.log" 2>&1 \
  || { cat "$tmp/headers.log"; fail "configure the header consumer"; }
"$cmake" --build "$tmp/headers/build" --target all_headers -j2 \
  || fail "a consumer including every public header does not build"
if "$cmake" --build "$tmp/headers/build" --target private_header > "$tmp/private.log" 2>&1; then
  fail "a private header (src/neighbour/small_sort.hpp) is reachable from the installed package"
fi
grep -q "small_sort.hpp" "$tmp/private.log" || { cat "$tmp/private.log"; fail "private_header failed for another reason"; }

echo "== examples/shear_driver against the installed package"
"$cmake" -S "$tmp/shear_driver" -B "$tmp/shear_driver/build" "${common[@]}" > "$tmp/driver.log" 2>&1 \
  || { cat "$tmp/driver.log"; fail "configure examples/shear_driver"; }
"$cmake" --build "$tmp/shear_driver/build" -j2 || fail "build examples/shear_driver"
# The consumer's compile lines: the installed include directory, none of dstmd's flags.
if grep '"command"' "$tmp/shear_driver/build/compile_commands.json" \
     | grep -E -e "$src/|$build|ffp-contract|march|-W[a-z]"; then
  fail "the consumer is compiled with dstmd's private flags or paths (above)"
fi
grep -q -e "-isystem $prefix/include" "$tmp/shear_driver/build/compile_commands.json" \
  || fail "the consumer does not use the installed headers"
"$tmp/shear_driver/build/shear_driver" 256 4000 500 | tee "$tmp/driver.out"
awk -f "$here/check_driver_output.awk" "$tmp/driver.out"
