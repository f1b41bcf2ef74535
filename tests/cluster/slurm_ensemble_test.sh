#!/usr/bin/env bash
# slurm_ensemble_test.sh DSTMD_BINARY WORKDIR
#
# Runs a small ensemble as a Slurm job array through scripts/slurm/ensemble.sbatch and
# checks that every member finished and that its files are byte for byte those of
# `dstmd sweep P --member I` run directly. Needs a reachable Slurm whose nodes see WORKDIR,
# normally the private one of with_local_slurm.sh:
#   tests/cluster/with_local_slurm.sh tests/cluster/slurm_ensemble_test.sh build/dstmd /tmp/ens
# Exit: 0 pass, 1 fail, 2 bad arguments, 77 no Slurm client commands (skipped).
# Environment: ENSEMBLE_TEST_TIMEOUT (s, default 600) bounds each wait;
# ENSEMBLE_TEST_SBATCH_ARGS adds sbatch options (a real cluster's --partition, --account).
#
# mpirun_ensemble_test.sh sources this file for the profile and the shared checks.
set -euo pipefail

# ---------------------------------------------------------------------------------------
# PROFILE_TEXT: the ensemble both the cluster runs and the direct runs use: three members
# (seeds) of a two-stage sweep of 128 disks.
PROFILE_TEXT='[system]
n = 128
phi = 0.80
seed = 1
[sweep]
rates = [1e-3, 5e-4]
strain = 0.05
[output.observables]
every = 100
[output.dump]
every_strain = 0.01
[output.data]
[ensemble]
"system.seed" = [1, 2, 3]
'
# ---------------------------------------------------------------------------------------

TIMEOUT=${ENSEMBLE_TEST_TIMEOUT:-600}
# Bitwise comparisons: one thread in every run, whatever the caller's environment says.
export OMP_NUM_THREADS=1

fail() { echo "FAIL: $*" >&2; exit 1; }
note() { echo "== $*"; }

# setup_workdir DSTMD_BINARY WORKDIR SUBDIR: sets DSTMD, WORK, M; writes the profile into
# WORK/direct and WORK/SUBDIR. Each run gets its own directory with its own copy of the
# profile, so the results land apart whether dstmd puts the sweep next to the profile or
# into the current directory.
setup_workdir() {
  [[ $# -eq 3 ]] || { echo "usage: $0 DSTMD_BINARY WORKDIR" >&2; exit 2; }
  [[ -x $1 ]] || { echo "$0: $1 is not an executable" >&2; exit 2; }
  DSTMD=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
  mkdir -p "$2"
  WORK=$(cd "$2" && pwd)
  # Only what this test writes is removed: reruns start from nothing (a --resume run would
  # otherwise find the last run's finished members).
  rm -rf "${WORK:?}/direct" "${WORK:?}/${3:?}" "${WORK:?}/logs"
  mkdir -p "$WORK/direct" "$WORK/$3" "$WORK/logs"
  printf '%s' "$PROFILE_TEXT" >"$WORK/direct/ensemble.toml"
  printf '%s' "$PROFILE_TEXT" >"$WORK/$3/ensemble.toml"

  local listing
  listing=$(cd "$WORK/direct" && timeout 60 "$DSTMD" sweep ensemble.toml --list-members) ||
    fail "dstmd sweep ensemble.toml --list-members failed"
  M=$(sed -n '1s/^members: \([0-9][0-9]*\)$/\1/p' <<<"$listing")
  [[ -n $M && $M -gt 0 ]] || fail "--list-members: no 'members: M' on the first line: $(head -n 3 <<<"$listing")"
  note "$M members"
}

# run_direct: each member on its own, one after another, into WORK/direct.
run_direct() {
  local i
  for ((i = 0; i < M; i++)); do
    local rc=0
    (cd "$WORK/direct" && timeout "$TIMEOUT" "$DSTMD" sweep ensemble.toml --member "$i") \
      >"$WORK/logs/direct-$i.log" 2>&1 || rc=$?
    if ((rc != 0)); then
      cat "$WORK/logs/direct-$i.log" >&2
      fail "direct run of member $i exited with $rc$( ((rc == 124)) && echo " (timed out after $TIMEOUT s)")"
    fi
  done
  note "direct runs done"
}

# member_dirs RUNDIR: the member directories under RUNDIR, relative to it, sorted.
member_dirs() {
  (cd "$1" && find . -type d -name 'member-[0-9][0-9][0-9][0-9]' | sed 's|^\./||' | LC_ALL=C sort)
}

# check_done RUNDIR: M member directories member-0000..., each finished.
check_done() {
  local run=$1 dirs d i=0 out
  dirs=$(member_dirs "$run")
  [[ $(grep -c . <<<"$dirs") -eq $M ]] ||
    fail "$run: expected $M member directories, found: ${dirs:-none}"
  while IFS= read -r d; do
    [[ $d == *$(printf 'member-%04d' "$i") ]] || fail "$run: member $i has no directory (found $d)"
    [[ -f $run/$d/sweep.json ]] || fail "$run/$d: no sweep.json"
    grep -Eq '"status"[[:space:]]*:[[:space:]]*"done"' "$run/$d/sweep.json" ||
      fail "$run/$d/sweep.json is not \"status\": \"done\": $(cat "$run/$d/sweep.json")"
    out=$(timeout 60 "$DSTMD" status "$run/$d" 2>&1) ||
      fail "dstmd status $run/$d exited with $?: $out"
    i=$((i + 1))
  done <<<"$dirs"
  note "$run: all $M members done"
}

# compare_runs A B: the same files (sweep.json and lock aside: how the run went), each
# byte for byte the same.
compare_runs() {
  local a=$1 b=$2 la lb f n=0
  la=$(cd "$a" && find . -type f ! -name sweep.json ! -name lock | LC_ALL=C sort)
  lb=$(cd "$b" && find . -type f ! -name sweep.json ! -name lock | LC_ALL=C sort)
  [[ $la == "$lb" ]] || fail "$a and $b hold different files:
$(diff <(echo "$la") <(echo "$lb") || true)"
  while IFS= read -r f; do
    cmp "$a/$f" "$b/$f" >&2 || fail "$f differs between $a and $b"
    n=$((n + 1))
  done <<<"$la"
  note "$n files the same in $a and $b"
}

# ---------------------------------------------------------------------------------------
JOB=""
on_exit() {
  local rc=$?
  # A failure before the array finished must not leave it running.
  if [[ -n $JOB ]]; then scancel "$JOB" 2>/dev/null || true; fi
  exit "$rc"
}

# wait_job ID: until no task of the array is pending or running.
wait_job() {
  local deadline=$((SECONDS + TIMEOUT)) out
  while ((SECONDS < deadline)); do
    if out=$(squeue -h -j "$1" -o '%i %T' 2>&1); then
      [[ -z $out ]] && return 0
    elif [[ $out == *"Invalid job id"* ]]; then
      return 0   # already purged from slurmctld (MinJobAge)
    fi           # any other error: slurmctld busy, try again
    sleep 1
  done
  echo "$out" >&2
  fail "job array $1 not finished after $TIMEOUT s"
}

# check_tasks ID: each array task COMPLETED with exit code 0, as far as slurmctld still
# remembers them (there is no accounting database to ask).
check_tasks() {
  local records line n=0
  records=$(scontrol -o show job "$1" 2>/dev/null) || return 0
  while IFS= read -r line; do
    [[ $line == *JobId=* ]] || continue
    [[ $line == *" JobState=COMPLETED "* && $line == *" ExitCode=0:0"* ]] ||
      fail "array task not completed: $(grep -oE '(^|[[:space:]])(JobId|ArrayTaskId|JobState|Reason|ExitCode)=[^ ]*' <<<"$line" | tr '\n' ' ')"
    n=$((n + 1))
  done <<<"$records"
  note "slurmctld: $n array tasks COMPLETED with exit code 0"
}

main() {
  local cmd here
  for cmd in sbatch squeue scontrol scancel; do
    command -v "$cmd" >/dev/null || { echo "SKIPPED: $cmd not found (no Slurm client)"; exit 77; }
  done
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  local sbatch_script=$here/../../scripts/slurm/ensemble.sbatch
  [[ -f $sbatch_script ]] || fail "no $sbatch_script"
  if [[ $# -eq 2 ]]; then
    timeout 30 squeue -h >/dev/null ||
      fail "no Slurm controller reachable (SLURM_CONF=${SLURM_CONF:-unset}); run under with_local_slurm.sh"
  fi
  setup_workdir "$@" slurm

  trap on_exit EXIT
  # One CPU a task: OMP_NUM_THREADS=1 as in the direct runs.
  # shellcheck disable=SC2086  # ENSEMBLE_TEST_SBATCH_ARGS is a list of options
  JOB=$(DSTMD=$DSTMD timeout 60 sbatch --parsable --array=0-$((M - 1)) --cpus-per-task=1 \
          --chdir="$WORK/slurm" --output="$WORK/logs/slurm-%A_%a.out" \
          ${ENSEMBLE_TEST_SBATCH_ARGS:-} "$sbatch_script" ensemble.toml) ||
    fail "sbatch failed"
  JOB=${JOB%%;*}   # --parsable: "id" or "id;cluster"
  note "submitted job array $JOB"
  # The direct runs while the array runs (or waits for a node).
  run_direct
  wait_job "$JOB"
  local id=$JOB
  JOB=""
  note "job array $id finished"
  local f
  for f in "$WORK"/logs/slurm-*.out; do [[ -f $f ]] && { echo "--- $f"; cat "$f"; }; done
  check_tasks "$id"
  check_done "$WORK/slurm"
  compare_runs "$WORK/direct" "$WORK/slurm"
  echo "PASS: the Slurm job array gave the direct runs' results"
}

if [[ ${BASH_SOURCE[0]} == "$0" ]]; then main "$@"; fi
