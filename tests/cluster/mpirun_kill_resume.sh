#!/usr/bin/env bash
# Kill -9 through mpirun: an ensemble of two members run by `mpirun -np 2 dstmd sweep
# --resume`, its whole process group killed (SIGKILL) at CYCLES random moments and started
# again each time, ends with every file bitwise equal to the members run one after another
# without interruption (the manifests sweep.json and ensemble.json excepted: they hold
# times, hosts and paths).
#
#   tests/cluster/mpirun_kill_resume.sh DSTMD WORKDIR [CYCLES=20] [STRAIN=16]
# Exit 0 on success, 1 on failure, 77 without mpirun (skipped).
set -euo pipefail
source "$(dirname "$0")/../cli/compare_sweeps.sh"
dstmd=$1
work=$2
cycles=${3:-20}
strain=${4:-16}
command -v mpirun > /dev/null || { echo "SKIPPED: mpirun not found (Debian: openmpi-bin)"; exit 77; }
rm -rf "$work"
mkdir -p "$work/reference" "$work/killed"
cd "$work"
cat > reference/sweep.toml <<TOML
[system]
n = 512
phi = 0.80

[run]
threads = 1

[sweep]
rates = [1e-3, 5e-4, 2.5e-4]
strain = $strain
checkpoint_minutes = 0.002

[output.observables]
every = 100

[output.strips]
every = 500

[output.data]

[ensemble]
"system.seed" = [5, 6]
TOML
cp reference/sweep.toml killed/sweep.toml
"$dstmd" sweep reference/sweep.toml > reference.log

mpi=(mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2)
RANDOM=${KILL_SEED:-4242}
killed=0
while [ "$killed" -lt "$cycles" ]; do
  # A session of its own: Open MPI puts each rank in a process group of its own, but in
  # mpirun's session, so mpirun and both ranks die together.
  setsid "${mpi[@]}" "$dstmd" sweep --resume killed/sweep.toml >> killed.log 2>&1 &
  pid=$!
  sleep "$((RANDOM % 2)).$(printf '%03d' $((RANDOM % 500 + RANDOM % 500)))"
  if kill -0 "$pid" 2>/dev/null; then
    pkill -9 -s "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    # No rank may outlive its mpirun.
    for _ in $(seq 50); do pgrep -s "$pid" > /dev/null || break; sleep 0.1; done
    if pgrep -s "$pid" > /dev/null; then echo "FAIL: ranks outlived the kill" >&2; exit 1; fi
    killed=$((killed + 1))
  else
    wait "$pid" || { echo "FAIL: a resumed ensemble failed:" >&2; tail -20 killed.log >&2; exit 1; }
    echo "FAIL: the ensemble finished after $killed of $cycles kills: give a larger STRAIN" >&2
    exit 1
  fi
done
"${mpi[@]}" "$dstmd" sweep --resume killed/sweep.toml >> killed.log 2>&1
"$dstmd" status killed/sweep > status.txt || { echo "FAIL: not done:" >&2; cat status.txt >&2; exit 1; }

compare_sweeps reference/sweep killed/sweep || exit 1
echo "OK: $killed kill -9 cycles of mpirun -np 2 survived; $compared_files files bitwise equal"
