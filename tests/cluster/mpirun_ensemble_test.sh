#!/usr/bin/env bash
# mpirun_ensemble_test.sh DSTMD_BINARY WORKDIR
#
# Runs the ensemble of slurm_ensemble_test.sh as `mpirun -np 2 dstmd sweep P` (Open MPI: rank
# r runs members r, r+2, ...; dstmd reads OMPI_COMM_WORLD_RANK/SIZE, it does not link MPI)
# and checks that every member finished and that its files are byte for byte those of
# `dstmd sweep P --member I` run directly. Needs no Slurm.
# Exit: 0 pass, 1 fail, 2 bad arguments, 77 no mpirun (skipped).
# Environment: ENSEMBLE_TEST_TIMEOUT (s, default 600) bounds each run; MPIRUN_NP (default 2).
set -euo pipefail

# The profile and the shared checks (setup_workdir, run_direct, check_done, compare_runs).
# shellcheck source-path=SCRIPTDIR
source "$(dirname "${BASH_SOURCE[0]}")/slurm_ensemble_test.sh"

command -v mpirun >/dev/null || { echo "SKIPPED: mpirun not found (Debian: openmpi-bin)"; exit 77; }
setup_workdir "$@" mpirun
NP=${MPIRUN_NP:-2}

# --allow-run-as-root: ctest may run as root (containers, CI); --oversubscribe: more ranks
# than cores is fine for a test; --bind-to none: OMP_NUM_THREADS decides, not a core binding.
rc=0
(cd "$WORK/mpirun" &&
   timeout "$TIMEOUT" mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$NP" \
     -x OMP_NUM_THREADS "$DSTMD" sweep ensemble.toml) >"$WORK/logs/mpirun.log" 2>&1 || rc=$?
cat "$WORK/logs/mpirun.log"
((rc == 0)) || fail "mpirun -np $NP dstmd sweep exited with $rc$( ((rc == 124)) && echo " (timed out after $TIMEOUT s)")"
note "mpirun -np $NP done"

run_direct
check_done "$WORK/mpirun"
compare_runs "$WORK/direct" "$WORK/mpirun"
echo "PASS: mpirun -np $NP gave the direct runs' results"
