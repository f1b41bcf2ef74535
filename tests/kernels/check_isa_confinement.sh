#!/usr/bin/env bash
# The library is built for baseline x86-64; only the per-ISA translation units (contact
# kernels and particle passes, kernels/*/*_{avx2,avx512}.cpp) are compiled with wider
# instruction sets, and their functions run only after the run-time CPU check of
# kernels/dispatch.cpp. An inline helper that one of those files emits out
# of line (a weak symbol) could be picked by the linker for every caller and crash a CPU
# without AVX (SIGILL). This check disassembles the binary and fails if any function
# outside the per-ISA kernels and passes holds a VEX or EVEX instruction.
#
#   tests/kernels/check_isa_confinement.sh BINARY
set -euo pipefail
binary=$1
command -v objdump > /dev/null || { echo "objdump not found (binutils)" >&2; exit 1; }
listing=$(mktemp)
trap 'rm -f "$listing"' EXIT
objdump -d --no-show-raw-insn -C "$binary" > "$listing"
# Functions with VEX/EVEX instructions: v-prefixed mnemonics or ymm/zmm registers.
wide=$(awk '/^[0-9a-f]+ <.*>:$/ { fn = $0; sub(/^[0-9a-f]+ /, "", fn); next }
            /\tv[a-z]|%[yz]mm/ { if (!(fn in seen)) { seen[fn] = 1; print fn } }' "$listing")
allowed='avx2|avx512'
# The check must be able to fail: the AVX-512 kernel itself has to be seen as wide.
if ! grep -q 'contact_forces_simd<xsimd::avx512f' <<< "$wide"; then
  echo "the AVX-512 contact kernel was not found among the wide functions: check is blind" >&2
  exit 1
fi
offenders=$(grep -Ev "$allowed" <<< "$wide" || true)
if [ -n "$offenders" ]; then
  echo "functions outside the per-ISA kernels use VEX/EVEX instructions:" >&2
  echo "$offenders" >&2
  exit 1
fi
echo "$(grep -c . <<< "$wide") wide functions, all per-ISA kernels or passes"
