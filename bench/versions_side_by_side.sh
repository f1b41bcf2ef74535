#!/usr/bin/env bash
# Two dstmd builds side by side (a change against the version before it): the same run
# alternates OLD, NEW PAIRS times; prints each run in ns per particle-step, the median of
# each build and the median of the per-pair ratios NEW / OLD. Both runs of a pair must
# report the same list-build and prune counts (what a change that keeps the trajectory
# keeps); the script says so when they differ. The default run is section 2's of
# bench/RESULTS.md: a fresh N = 16384 packing at phi = 0.81, rate 1e-5, 20000 steps;
# PROFILE replaces it; it must write no output files (dstmd never overwrites one, so the
# second run of it would stop).
#
#   bash bench/versions_side_by_side.sh OLD_DSTMD NEW_DSTMD [PAIRS=4] [PROFILE] [THREADS=2]
#
# An old build: git worktree add /tmp/old <commit> && cmake -S /tmp/old -B /tmp/old/build
#   -DCMAKE_BUILD_TYPE=Release && cmake --build /tmp/old/build --target dstmd
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
usage="usage: bash bench/versions_side_by_side.sh OLD_DSTMD NEW_DSTMD [PAIRS=4] [PROFILE] [THREADS=2]"
[ $# -ge 2 ] || { echo "$usage" >&2; exit 1; }
OLD=$(realpath "$1")
NEW=$(realpath "$2")
PAIRS=${3:-4}
PROFILE=${4:-}
THREADS=${5:-2}
for b in "$OLD" "$NEW"; do
  [ -x "$b" ] || { echo "not an executable: $b" >&2; exit 1; }
done
[[ "$PAIRS" =~ ^[1-9][0-9]*$ ]] || { echo "PAIRS must be a positive integer, got '$PAIRS'" >&2; exit 1; }
[[ "$THREADS" =~ ^[1-9][0-9]*$ ]] || { echo "THREADS must be a positive integer, got '$THREADS'" >&2; exit 1; }

WORK=$(mktemp -d "${TMPDIR:-/tmp}/dstmd-versions.XXXXXX")
echo "work directory: $WORK"
if [ -n "$PROFILE" ]; then
  [ -f "$PROFILE" ] || { echo "profile not found: $PROFILE" >&2; exit 1; }
  PROFILE=$(realpath "$PROFILE")
  RUNDIR=$(dirname "$PROFILE")
else
  # Section 2's run: one packing (made by the new build), then 20000 steps at rate 1e-5.
  cat > "$WORK/prep.toml" <<TOML
[system]
n = 16384
phi = 0.81
seed = 11
[shear]
rate = 1e-5
[run]
steps = 0
[output.data]
file = "start.data"
TOML
  (cd "$WORK" && "$NEW" run prep.toml > prep.log)
  cat > "$WORK/run.toml" <<TOML
[system]
lammps_data = "start.data"
[shear]
rate = 1e-5
[run]
steps = 20000
TOML
  PROFILE=$WORK/run.toml
  RUNDIR=$WORK
fi

# "done: ... (X ns per particle-step), B neighbour-list builds, P near-list prunes; ..."
counts_of() { sed -n 's/^done: .*), \([0-9]* neighbour-list builds, [0-9]* near-list prunes\).*/\1/p' "$1"; }

old_ns=() new_ns=() ratios=()
for k in $(seq 1 "$PAIRS"); do
  for which in old new; do
    bin=$OLD
    [ "$which" = new ] && bin=$NEW
    (cd "$RUNDIR" && OMP_NUM_THREADS=$THREADS "$bin" run --threads "$THREADS" "$PROFILE" \
       > "$WORK/$which.$k.log" 2>&1) || { echo "$which build failed, see $WORK/$which.$k.log" >&2; exit 1; }
  done
  o=$(dstmd_ns_of "$WORK/old.$k.log")
  n=$(dstmd_ns_of "$WORK/new.$k.log")
  [ -n "$o" ] && [ -n "$n" ] || { echo "no 'done:' line in $WORK/{old,new}.$k.log" >&2; exit 1; }
  old_ns+=("$o")
  new_ns+=("$n")
  ratios+=("$(awk -v a="$n" -v b="$o" 'BEGIN {printf "%.3f", a / b}')")
  note=""
  [ "$(counts_of "$WORK/old.$k.log")" = "$(counts_of "$WORK/new.$k.log")" ] ||
    note="  (different builds/prunes: $(counts_of "$WORK/old.$k.log") against $(counts_of "$WORK/new.$k.log"))"
  echo "pair $k: old $o, new $n ns/particle-step, ratio ${ratios[-1]}$note"
done
echo
echo "$THREADS threads, $PAIRS pairs, profile $PROFILE"
echo "old ($OLD): median $(median "${old_ns[@]}") ns per particle-step"
echo "new ($NEW): median $(median "${new_ns[@]}") ns per particle-step"
echo "new / old (per pair): ${ratios[*]}; median $(median "${ratios[@]}")"
