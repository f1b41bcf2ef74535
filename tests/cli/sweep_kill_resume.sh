#!/usr/bin/env bash
# Kill -9 at random moments, resume, compare: a sweep interrupted CYCLES times (by SIGKILL at
# a random moment: during steps, checkpoint writes, stage boundaries, the projection) and
# resumed with --resume each time ends with every output file bitwise equal to an
# uninterrupted sweep's; before them a SIGTERM stop (exit 0, status "stopped") and a corrupted
# newest checkpoint (the resume reports it and falls back to the one before).
#
#   tests/cli/sweep_kill_resume.sh DSTMD WORKDIR [CYCLES=20] [STRAIN=8]
# Longer by hand: CYCLES=200 STRAIN=80 (about 2.5 s of sweep per unit of strain on 2 cores).
# Exit 0 on success; prints the cycles survived.
set -euo pipefail
source "$(dirname "$0")/compare_sweeps.sh"
dstmd=$1
work=$2
cycles=${3:-20}
strain=${4:-8}
rm -rf "$work"
mkdir -p "$work/reference" "$work/killed"
cd "$work"
# The same profile in two folders: each sweep goes to <folder>/sweep.
cat > reference/sweep.toml <<TOML
[system]
n = 1024
phi = 0.80
seed = 3

[run]
threads = 2

[sweep]
rates = [1e-3, 5e-4, 2.5e-4]
strain = $strain
# wall-time checkpoints every 0.12 s: kills land before, during and after them
checkpoint_minutes = 0.002

[output.observables]
every = 100

[output.dump]
every_strain = 0.05

[output.strips]
every = 500

[output.particles]
every = 1000

[output.data]
TOML
cp reference/sweep.toml killed/sweep.toml

"$dstmd" sweep reference/sweep.toml > reference.log

# A clean stop by SIGTERM: exit 0, status "stopped". It comes once the running stage has
# two wall-time checkpoints (the next part needs a previous one; a stage's end removes its
# checkpoints, so on a loaded machine this may take more than one try).
newest=""
for try in 1 2 3 4 5; do
  "$dstmd" sweep --resume killed/sweep.toml > stop.log 2>&1 &
  pid=$!
  for _ in $(seq 300); do
    compgen -G "killed/sweep/stage-*/checkpoint.prev.ckpt" > /dev/null && break
    sleep 0.1
  done
  sleep 0.3
  kill -TERM "$pid"
  wait "$pid" || { echo "FAIL: a sweep stopped by SIGTERM did not exit 0" >&2; cat stop.log >&2; exit 1; }
  grep -q "sweep stopped at step" stop.log || { echo "FAIL: no stop message" >&2; cat stop.log >&2; exit 1; }
  newest=$(ls -t killed/sweep/stage-*/checkpoint.ckpt 2>/dev/null | head -1)
  [ -n "$newest" ] && [ -f "${newest%checkpoint.ckpt}checkpoint.prev.ckpt" ] && break
  newest=""
done
[ -n "$newest" ] || { echo "FAIL: no stop with two checkpoints in 5 tries" >&2; exit 1; }
if "$dstmd" status killed/sweep > status.txt; then
  echo "FAIL: the sweep finished before the SIGTERM: give a larger STRAIN" >&2
  exit 1
fi
grep -q "status: stopped" status.txt || { echo "FAIL: status after SIGTERM:" >&2; cat status.txt >&2; exit 1; }

# The newest checkpoint corrupted (bytes in the middle overwritten): the resume names it and
# continues from the previous one (stopped again by SIGTERM).
size=$(stat -c %s "$newest")
printf 'garbage!' | dd of="$newest" bs=1 seek=$((size / 2)) conv=notrunc status=none
"$dstmd" sweep --resume killed/sweep.toml > corrupt.log 2>&1 &
pid=$!
sleep 1.5
kill -TERM "$pid" 2>/dev/null || true
wait "$pid" || { echo "FAIL: the resume after a corrupt checkpoint failed" >&2; cat corrupt.log >&2; exit 1; }
grep -q "resume: checkpoint '.*checkpoint.ckpt' is not usable" corrupt.log ||
  { echo "FAIL: the corrupt checkpoint was not reported:" >&2; head -20 corrupt.log >&2; exit 1; }

# Kills at random moments, from a fixed seed (a failure can be repeated).
RANDOM=${KILL_SEED:-12345}
killed=0
while [ "$killed" -lt "$cycles" ]; do
  "$dstmd" sweep --resume killed/sweep.toml >> killed.log 2>&1 &
  pid=$!
  # 0 .. 1.5 s: the start (restore, projection) takes about 0.7 s
  sleep "$((RANDOM % 2)).$(printf '%03d' $((RANDOM % 500 + RANDOM % 500)))"
  if kill -9 "$pid" 2>/dev/null; then
    wait "$pid" 2>/dev/null || true
    killed=$((killed + 1))
  else
    wait "$pid" || { echo "FAIL: a resumed sweep failed:" >&2; tail -20 killed.log >&2; exit 1; }
    echo "FAIL: the sweep finished after $killed of $cycles kills: give a larger STRAIN" >&2
    exit 1
  fi
done
"$dstmd" sweep --resume killed/sweep.toml >> killed.log 2>&1
"$dstmd" status killed/sweep > status.txt || { echo "FAIL: not done:"; cat status.txt; exit 1; } >&2

# Every file of the reference, bitwise; no file the reference lacks.
compare_sweeps reference/sweep killed/sweep || exit 1
echo "OK: $killed kill -9 cycles, a SIGTERM stop and a corrupt checkpoint survived;" \
  "$compared_files files bitwise equal"
grep -h "^resume:" killed.log corrupt.log | sed 's/^/  /' || true
