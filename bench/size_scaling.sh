#!/usr/bin/env bash
# Size scaling of one step (the SIMD issue's target: N = 1048576 at most 1.5x the
# per-particle-step cost of N = 16384, 2 threads). Each of ROUNDS processes of bench_step
# times both sizes back to back, so every ratio compares two runs a few seconds apart in
# the same phase of a shared host; prints each round and the median ratio. Needs only the
# build that scripts/setup.sh makes.
#
#   bash bench/size_scaling.sh [ROUNDS=3] [THREADS=2]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
ROUNDS=${1:-3}
THREADS=${2:-2}
BENCH=$PWD/build/bench/bench_step
[ -x "$BENCH" ] || { echo "build/bench/bench_step not found: run scripts/setup.sh first" >&2; exit 1; }
[[ "$ROUNDS" =~ ^[1-9][0-9]*$ ]] || { echo "ROUNDS must be a positive integer, got '$ROUNDS'" >&2; exit 1; }
[[ "$THREADS" =~ ^[1-9][0-9]*$ ]] || { echo "THREADS must be a positive integer, got '$THREADS'" >&2; exit 1; }

# ns_per_particle_step of the benchmark named $2 in console output $1 (the reporter prints
# inverted rates with a trailing "s"; the value is nanoseconds).
ns_of() {
  printf '%s\n' "$1" | awk -v name="$2" '$1 == name {
    for (i = 2; i <= NF; ++i) if ($i ~ /^ns_per_particle_step=/) {
      v = $i; sub(/^ns_per_particle_step=/, "", v); sub(/s$/, "", v); print v; exit } }'
}

LOG=$(mktemp "${TMPDIR:-/tmp}/dstmd-size-scaling.XXXXXX")
trap 'rm -f "$LOG"' EXIT
small=() large=() ratios=()
for r in $(seq "$ROUNDS"); do
  # Google Benchmark's context lines go to stderr; shown only if the run fails.
  out=$("$BENCH" --benchmark_filter="^BM_Step/N:(16384|1048576)/threads:$THREADS/" 2> "$LOG") ||
    { cat "$LOG" >&2; echo "bench_step failed" >&2; exit 1; }
  s=$(ns_of "$out" "BM_Step/N:16384/threads:$THREADS/min_time:2.000/real_time")
  l=$(ns_of "$out" "BM_Step/N:1048576/threads:$THREADS/min_time:2.000/real_time")
  [ -n "$s" ] && [ -n "$l" ] || { echo "could not read ns_per_particle_step from bench_step:" >&2; printf '%s\n' "$out" >&2; exit 1; }
  ratio=$(awk -v a="$l" -v b="$s" 'BEGIN { printf "%.3f", a / b }')
  echo "round $r: N = 16384 $s, N = 1048576 $l ns/particle-step, ratio $ratio"
  small+=("$s") large+=("$l") ratios+=("$ratio")
done

echo
echo "$THREADS threads, $ROUNDS rounds"
echo "N = 16384:   median $(median "${small[@]}") ns per particle-step"
echo "N = 1048576: median $(median "${large[@]}") ns per particle-step"
echo "ratio (per round): ${ratios[*]}; median $(median "${ratios[@]}")"
