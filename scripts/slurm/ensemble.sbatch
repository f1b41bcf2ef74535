#!/bin/bash
# One dstmd ensemble member per Slurm array task.
#
#   M=$(dstmd sweep PROFILE.toml --list-members | sed -n '1s/^members: //p')
#   sbatch --array=0-$((M-1)) scripts/slurm/ensemble.sbatch PROFILE.toml [extra dstmd args]
#
# Task I runs `dstmd sweep PROFILE.toml --resume --member I [extra args]` in the submit
# directory (or --chdir), so a resubmitted, requeued or restarted task continues its member
# from the last checkpoint and a finished member is not run again. Resubmitting the same
# array after a failure or cancellation is therefore always safe.
#
# The #SBATCH lines are defaults; options on the sbatch command line override them, e.g.
# --cpus-per-task=8 --time=2-00:00:00 --partition=... --array=0-99%10 (at most 10 at once);
# a --cpus-per-task larger than any node stays pending (reason PartitionConfig).
# Environment: DSTMD (path of the binary, default `dstmd` on PATH), DSTMD_MAX_REQUEUES
# (default 20, see below). OMP_NUM_THREADS is set from --cpus-per-task.
#
# Stopping: ~120 s before the time limit Slurm sends USR1 to this script, which asks dstmd
# to checkpoint and stop (TERM) and then requeues the task, so that a member longer than
# the time limit finishes over several runs without anyone resubmitting; the same by hand:
# `scancel -b -s USR1 JOBID_TASK`. scancel, preemption and the time limit itself send TERM
# to dstmd, which checkpoints (within KillWait, often 30 s) and is not requeued here
# (preemption with PreemptMode=REQUEUE requeues on its own).
#
#SBATCH --job-name=dstmd-ensemble
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=1-00:00:00
# USR1 rather than TERM: it tells the time-limit warning apart from a cancellation.
#SBATCH --signal=B:USR1@120
#SBATCH --requeue
# %A_%a: one log per member; append: a requeued run adds to its log instead of truncating it.
#SBATCH --output=dstmd-ensemble-%A_%a.out
#SBATCH --open-mode=append
set -euo pipefail

if [[ $# -lt 1 ]]; then
  # (not $0: Slurm runs a copy of this script from its spool dir)
  echo "usage: sbatch --array=0-\$((M-1)) scripts/slurm/ensemble.sbatch PROFILE.toml [extra dstmd args]" >&2
  exit 2
fi
if [[ -z ${SLURM_ARRAY_TASK_ID:-} ]]; then
  echo "ensemble.sbatch: not an array task (submit with sbatch --array=0-\$((M-1)))" >&2
  exit 2
fi
PROFILE=$1
shift
DSTMD=${DSTMD:-dstmd}

# dstmd's OpenMP threads use exactly the CPUs Slurm allocated to the task.
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

echo "ensemble.sbatch: $(date -Is) job ${SLURM_JOB_ID} (array ${SLURM_ARRAY_JOB_ID:-?}" \
     "task ${SLURM_ARRAY_TASK_ID}, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname)," \
     "$OMP_NUM_THREADS thread(s): $DSTMD sweep $PROFILE --resume --member $SLURM_ARRAY_TASK_ID $*"

# dstmd runs as a child rather than through exec so that this shell can requeue after it
# stopped. The shell must outlive dstmd: once the batch script exits, slurmstepd kills
# whatever is left of the job, which would cut a checkpoint short.
warned=0
child=""
# Trapped before the fork, as a short --time sends the warning right at the start (dstmd
# gets the default disposition back when it is exec'd).
trap 'warned=1; [[ -z $child ]] || kill -TERM "$child" 2>/dev/null || true' USR1
"$DSTMD" sweep "$PROFILE" --resume --member "$SLURM_ARRAY_TASK_ID" "$@" &
child=$!
if ((warned)); then kill -TERM "$child" 2>/dev/null || true; fi
# scancel, the time limit and preemption signal every process of the job, dstmd included:
# this shell only has to survive TERM (forwarding it would hand dstmd a second one, and a
# trap could lose dstmd's status: bash 5.2 drops the status of a child that exits while a
# trap for a signal both received runs). Ignored only after the fork, as dstmd would
# inherit an ignored TERM.
trap '' TERM INT
# wait returns early (status > 128) whenever a trapped signal arrives: wait until dstmd has
# exited, then once more for its own status (bash keeps it).
while kill -0 "$child" 2>/dev/null; do wait "$child" || true; done
wait "$child" && rc=0 || rc=$?
if ((rc < 0)); then
  echo "ensemble.sbatch: dstmd's exit status was lost" >&2
  rc=1
fi
echo "ensemble.sbatch: $(date -Is) dstmd exited with $rc"

if ((warned && rc == 0)); then
  # Guards against a member that never gets closer to done (a checkpoint that is not
  # written, say) requeueing forever.
  if ((${SLURM_RESTART_COUNT:-0} >= ${DSTMD_MAX_REQUEUES:-20})); then
    echo "ensemble.sbatch: stopped before the time limit, not requeued: already" \
         "restarted ${SLURM_RESTART_COUNT:-0} times (DSTMD_MAX_REQUEUES)" >&2
    exit 1
  fi
  echo "ensemble.sbatch: stopped before the time limit, requeueing job $SLURM_JOB_ID"
  scontrol requeue "$SLURM_JOB_ID" || { echo "ensemble.sbatch: requeue failed" >&2; exit 1; }
fi
exit "$rc"
