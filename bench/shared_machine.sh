#!/usr/bin/env bash
# dstmd beside another CPU-bound process (app/cpu_contention.hpp): ns per particle-step of
# one short run in six cases, alternating, REPEATS rounds, medians:
#
#   quiet-1        quiet machine, 1 thread
#   quiet-2-off    quiet machine, 2 threads, DSTMD_ADAPT_THREADS=0
#   quiet-2        quiet machine, 2 threads, adaptation on (it must change nothing)
#   busy-2-spin    beside a busy loop, 2 threads, DSTMD_ADAPT_THREADS=0 (libgomp spins)
#   busy-2-adapt   beside a busy loop, 2 threads, adaptation on (the default)
#   busy-2-passive beside a busy loop, 2 threads, OMP_WAIT_POLICY=passive
#
# The run: a fresh N = 4096 packing at phi = 0.81 (made once), rate 1e-5, STEPS steps
# (busy-2-spin: SPIN_STEPS, fewer where spinning costs 100x). The busy loop is `yes >
# /dev/null`, started half a second before dstmd (its start measurement sees it) and
# killed after it. Before each run the script waits until
# the machine's CPUs are quiet (other processes' busy CPUs < 0.3 over a second, read from
# /proc/stat), so that a build or another benchmark does not enter the numbers.
#
#   bash bench/shared_machine.sh [DSTMD=build/dstmd] [REPEATS=3] [STEPS=10000] [SPIN_STEPS=STEPS]
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/median.sh
BIN=$(realpath "${1:-build/dstmd}")
REPEATS=${2:-3}
STEPS=${3:-10000}
SPIN_STEPS=${4:-$STEPS}
[ -x "$BIN" ] || { echo "not an executable: $BIN" >&2; exit 1; }
for v in "$REPEATS" "$STEPS" "$SPIN_STEPS"; do
  [[ "$v" =~ ^[1-9][0-9]*$ ]] || { echo "REPEATS, STEPS, SPIN_STEPS: positive integers, got '$v'" >&2; exit 1; }
done

WORK=$(mktemp -d "${TMPDIR:-/tmp}/dstmd-shared.XXXXXX")
echo "work directory: $WORK"
BUSY_PID=
stop_busy() { if [ -n "$BUSY_PID" ]; then kill "$BUSY_PID" 2>/dev/null || true; wait "$BUSY_PID" 2>/dev/null || true; BUSY_PID=; fi; }
trap stop_busy EXIT

# Busy CPUs of the whole machine over one second (this script sleeps meanwhile).
busy_cpus() {
  local a b
  a=$(awk '/^cpu /{print $2+$3+$4+$7+$8, $2+$3+$4+$5+$6+$7+$8}' /proc/stat)
  sleep 1
  b=$(awk '/^cpu /{print $2+$3+$4+$7+$8, $2+$3+$4+$5+$6+$7+$8}' /proc/stat)
  awk -v a="$a" -v b="$b" -v n="$(nproc)" 'BEGIN {split(a, x, " "); split(b, y, " ");
    printf "%.2f", n * (y[1] - x[1]) / (y[2] - x[2])}'
}
wait_quiet() {
  local b
  for _ in $(seq 1 600); do
    b=$(busy_cpus)
    awk -v b="$b" 'BEGIN {exit !(b < 0.3)}' && { echo "$b"; return; }
  done
  echo "machine never quiet (last $b busy CPUs)" >&2
  exit 1
}

cat > "$WORK/prep.toml" <<TOML
[system]
n = 4096
phi = 0.81
seed = 11
[shear]
rate = 1e-5
[run]
steps = 0
[output.data]
file = "start.data"
TOML
(cd "$WORK" && OMP_NUM_THREADS=2 "$BIN" run prep.toml > prep.log)
for s in $(printf '%s\n' "$STEPS" "$SPIN_STEPS" | sort -u); do
  cat > "$WORK/run$s.toml" <<TOML
[system]
lammps_data = "start.data"
[shear]
rate = 1e-5
[run]
steps = $s
TOML
done

CASES="quiet-1 quiet-2-off quiet-2 busy-2-spin busy-2-adapt busy-2-passive"
declare -A ns
for k in $(seq 1 "$REPEATS"); do
  for c in $CASES; do
    quiet=$(wait_quiet)
    threads=2 steps=$STEPS
    env=(env -u OMP_WAIT_POLICY -u DSTMD_ADAPT_THREADS)
    case $c in
      quiet-1) threads=1 ;;
      quiet-2-off) env+=(DSTMD_ADAPT_THREADS=0) ;;
      busy-2-spin) env+=(DSTMD_ADAPT_THREADS=0); steps=$SPIN_STEPS ;;
      busy-2-passive) env+=(OMP_WAIT_POLICY=passive) ;;
    esac
    if [[ $c == busy-* ]]; then
      yes > /dev/null &
      BUSY_PID=$!
      sleep 0.5
    fi
    log="$WORK/$c.$k.log"
    (cd "$WORK" && "${env[@]}" OMP_NUM_THREADS=$threads "$BIN" run --threads "$threads" \
       "run$steps.toml" > "$log" 2>&1) || { echo "run failed, see $log" >&2; exit 1; }
    stop_busy
    v=$(dstmd_ns_of "$log")
    [ -n "$v" ] || { echo "no 'done:' line in $log" >&2; exit 1; }
    ns[$c]="${ns[$c]:-} $v"
    note=$(sed -n 's/^threads: \(.*CPUs busy\).*/  (\1)/p' "$log" | head -1)
    echo "round $k: $c $v ns per particle-step (busy CPUs before: $quiet)$note"
  done
done
echo
echo "$BIN, N = 4096, $STEPS steps (busy-2-spin: $SPIN_STEPS), $REPEATS rounds, $(nproc) CPUs"
printf '%-16s %-30s %s\n' case "runs (ns per particle-step)" median
for c in $CASES; do
  # shellcheck disable=SC2086
  printf '%-16s %-30s %s\n' "$c" "${ns[$c]# }" "$(median ${ns[$c]})"
done
