#!/usr/bin/env bash
# with_local_slurm.sh COMMAND [ARGS...]
#
# Runs COMMAND against a private, throw-away single-node Slurm cluster on this machine:
# slurmctld + slurmd on 127.0.0.1 with their own slurm.conf, ports, pid files, state,
# spool and logs in one temp dir, and SLURM_CONF exported to COMMAND. Everything is
# stopped and removed on exit, whatever happens. Exits with COMMAND's status;
# 77 (ctest's "skipped") when Slurm is not installed or we are not root; 1 when the
# cluster does not come up (the daemons' logs are printed).
#
# Needs: root (SlurmUser=root, so the daemons need no service account), slurmctld,
# slurmd and the client commands (Debian 12: slurm-wlm, Slurm 22.05). munged only if
# auth/none is refused (then a private munged on its own socket is started).
# Environment: WITH_LOCAL_SLURM_TIMEOUT=S stops COMMAND after S seconds (exit 124), so
# that a harness timeout (ctest's kills without cleanup) need not strike;
# WITH_LOCAL_SLURM_KEEP=1 keeps the temp dir (its path is printed);
# WITH_LOCAL_SLURM_AUTH=munge|none forces the auth method.
# shellcheck disable=SC2317  # cleanup and its helpers run from the EXIT trap
set -euo pipefail

log() { echo "with_local_slurm: $*" >&2; }
skip() { log "SKIPPED: $*"; exit 77; }

[[ $# -ge 1 ]] || { echo "usage: $0 COMMAND [ARGS...]" >&2; exit 2; }
for prog in slurmctld slurmd sinfo squeue sbatch scancel scontrol; do
  command -v "$prog" >/dev/null 2>&1 ||
    [[ -x /usr/sbin/$prog ]] || skip "$prog not installed (Debian: apt-get install slurm-wlm)"
done
[[ $(id -u) -eq 0 ]] || skip "needs root (the private cluster runs with SlurmUser=root)"
export PATH="$PATH:/usr/sbin:/sbin"

# A job environment of an outer Slurm would point our clients at the wrong cluster.
while IFS= read -r v; do unset "$v"; done < <(compgen -e | grep -E '^(SLURM|SBATCH|SRUN|SALLOC|SQUEUE)_' || true)

DIR=$(mktemp -d /tmp/local-slurm.XXXXXX)   # short: socket paths are limited to 108 bytes
CTLD_PID="" SLURMD_PID="" MUNGED_PID="" CMD_PID=""

dump_logs() {
  for f in "$DIR"/log/*.log; do
    [[ -s $f ]] || continue
    echo "----- $f (last 40 lines)" >&2
    tail -n 40 "$f" >&2
  done
}

# Processes holding files in our dir (slurmstepd keeps its socket in our spool dir), so
# that cleanup never touches a system Slurm's processes.
our_pids() {
  local p fd
  for p in /proc/[0-9]*; do
    [[ ${p#/proc/} == "$$" ]] && continue
    for fd in "$p"/fd/*; do
      if [[ $(readlink "$fd" 2>/dev/null) == "$DIR"/* ]]; then echo "${p#/proc/}"; break; fi
    done
  done
}

stop_pid() {  # stop_pid PID: TERM, then KILL after 10 s
  local pid=$1 i
  [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for ((i = 0; i < 100; i++)); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  log "pid $pid ignored TERM for 10 s, killing it"
  kill -KILL "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$? i
  trap - EXIT INT TERM
  # A reader of our output that is gone already (a pipe) must not stop the cleanup.
  trap '' PIPE
  set +e
  # COMMAND, if still running, and whatever it left in the background.
  if [[ -n $CMD_PID ]] && kill -0 -- -"$CMD_PID" 2>/dev/null; then
    log "stopping what is left of the command (process group $CMD_PID)"
    kill -TERM -- -"$CMD_PID" 2>/dev/null
    for ((i = 0; i < 100; i++)); do kill -0 -- -"$CMD_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL -- -"$CMD_PID" 2>/dev/null
  fi
  if [[ -n $CTLD_PID ]] && kill -0 "$CTLD_PID" 2>/dev/null; then
    # Jobs still running would outlive slurmd (slurmstepd is detached from it).
    local jobs
    mapfile -t jobs < <(timeout 10 squeue -h -o %i 2>/dev/null)
    if ((${#jobs[@]})); then
      timeout 10 scancel --quiet "${jobs[@]}" 2>/dev/null
      for ((i = 0; i < 150; i++)); do  # KillWait=5 below: TERM, then KILL after 5 s
        [[ -z $(timeout 5 squeue -h -o %i 2>/dev/null) ]] && break
        sleep 0.1
      done
    fi
  fi
  stop_pid "$SLURMD_PID"
  stop_pid "$CTLD_PID"
  stop_pid "$MUNGED_PID"
  local left
  mapfile -t left < <(our_pids)
  if ((${#left[@]})); then
    log "killing leftover processes of the private cluster: ${left[*]}"
    kill -KILL "${left[@]}" 2>/dev/null
  fi
  if [[ ${WITH_LOCAL_SLURM_KEEP:-0} == 1 ]]; then
    log "kept $DIR"
  else
    rm -rf "$DIR"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

mkdir -p "$DIR"/{state,spool,log,run,munge}
export SLURM_CONF=$DIR/slurm.conf

# Two free ports next to each other, away from the system defaults 6817/6818 and below
# Linux's ephemeral range (32768-60999), where an outgoing connection could take them.
port_free() { ! ss -Htan 2>/dev/null | awk '{print $4}' | grep -qE "[:.]$1\$"; }
CTLD_PORT=""
for ((i = 0; i < 200; i++)); do
  p=$((20000 + (RANDOM % 6000) * 2))
  if port_free "$p" && port_free $((p + 1)); then CTLD_PORT=$p; break; fi
done
[[ -n $CTLD_PORT ]] || { log "no free ports found"; exit 1; }
SLURMD_PORT=$((CTLD_PORT + 1))

# The node as slurmd sees it (a config that promises more than slurmd finds drains it).
HW=$(slurmd -C | head -n 1 | tr ' ' '\n' |
     grep -E '^(CPUs|Boards|SocketsPerBoard|CoresPerSocket|ThreadsPerCore|RealMemory)=' | tr '\n' ' ')
[[ $HW == *CPUs=* ]] || { log "slurmd -C gave no CPU count"; exit 1; }

AUTH=${WITH_LOCAL_SLURM_AUTH:-none}

write_conf() {
  local auth_lines
  if [[ $AUTH == none ]]; then
    auth_lines="AuthType=auth/none
CredType=cred/none
AuthInfo=cred_expire=10"
  else
    auth_lines="AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$DIR/munge/munge.socket.2,cred_expire=10"
  fi
  : >"$DIR/plugstack.conf"
  cat >"$SLURM_CONF" <<EOF
# Generated by with_local_slurm.sh: a private single-node cluster.
ClusterName=localtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
$auth_lines
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$DIR/plugstack.conf
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# Quick turnaround for short test jobs (cred_expire above: a requeued job waits that long).
SchedulerParameters=sched_interval=1
MinJobAge=300
KillWait=5
InactiveLimit=0
SlurmdTimeout=60
NodeName=localhost NodeAddr=127.0.0.1 $HW State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munged() {
  command -v munged >/dev/null 2>&1 || { log "auth/munge needs munged (apt-get install munge)"; return 1; }
  local key=$DIR/munge/munge.key
  # A fresh key: nothing outside this cluster needs to read our credentials.
  dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
  chmod 0400 "$key"
  chmod 0700 "$DIR/munge"
  setsid munged --foreground --force --socket="$DIR/munge/munge.socket.2" --key-file="$key" \
         --pid-file="$DIR/run/munged.pid" --log-file="$DIR/log/munged.log" \
         --seed-file="$DIR/munge/munged.seed" >>"$DIR/log/munged.log" 2>&1 &
  MUNGED_PID=$!
  for ((i = 0; i < 100; i++)); do
    [[ -S $DIR/munge/munge.socket.2 ]] && return 0
    kill -0 "$MUNGED_PID" 2>/dev/null || break
    sleep 0.1
  done
  log "munged did not start"; dump_logs; return 1
}

# wait_up SECONDS: until sinfo shows the node idle.
wait_up() {
  local deadline=$((SECONDS + $1)) state
  while ((SECONDS < deadline)); do
    kill -0 "$CTLD_PID" 2>/dev/null || { log "slurmctld exited"; return 1; }
    kill -0 "$SLURMD_PID" 2>/dev/null || { log "slurmd exited"; return 1; }
    state=$(timeout 5 sinfo -h -n localhost -o %t 2>/dev/null || true)
    [[ $state == idle ]] && return 0
    sleep 0.2
  done
  log "node not idle after $1 s (sinfo state: '${state:-none}')"
  return 1
}

start_cluster() {
  write_conf
  if [[ $AUTH == munge ]]; then start_munged || return 1; fi
  # -D: stay in the foreground so that we own the pids; -c / -i: fresh state. setsid (as
  # for munged and COMMAND): a Ctrl-C or a signal to our process group must leave the
  # daemons to the cleanup, which needs them to cancel the jobs first.
  setsid slurmctld -D -c -i >>"$DIR/log/slurmctld.out" 2>&1 &
  CTLD_PID=$!
  # -N: this node's name in our config whatever the machine's hostname is.
  setsid slurmd -D -N localhost >>"$DIR/log/slurmd.out" 2>&1 &
  SLURMD_PID=$!
  wait_up 60
}

stop_cluster() {  # between auth attempts
  stop_pid "$SLURMD_PID"; stop_pid "$CTLD_PID"; stop_pid "$MUNGED_PID"
  CTLD_PID="" SLURMD_PID="" MUNGED_PID=""
}

t0=$SECONDS
if ! start_cluster; then
  if [[ $AUTH == none && -z ${WITH_LOCAL_SLURM_AUTH:-} ]]; then
    log "auth/none did not work, trying a private munged"
    dump_logs
    stop_cluster
    rm -rf "${DIR:?}"/{state,spool,log}/* && AUTH=munge
    start_cluster || { dump_logs; exit 1; }
  else
    dump_logs; exit 1
  fi
fi
log "cluster up in $((SECONDS - t0)) s (auth/$AUTH, ports $CTLD_PORT/$SLURMD_PORT, $HW)"

# In the background so that a TERM/INT to us is handled at once, not after COMMAND ends;
# in its own process group (setsid does not fork here) so that cleanup can stop all of it.
limit=()
if [[ ${WITH_LOCAL_SLURM_TIMEOUT:-0} != 0 ]]; then limit=(timeout "$WITH_LOCAL_SLURM_TIMEOUT"); fi
setsid "${limit[@]}" "$@" <&0 &
CMD_PID=$!
wait "$CMD_PID" && rc=0 || rc=$?
((rc == 0)) || { log "command exited with $rc"; dump_logs; }
exit "$rc"
