#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# A throw-away one-host SLURM cluster (munged + slurmctld + slurmd) for tests,
# with every file it writes -- key, config, state, spool, logs, pid files,
# munge socket -- inside one folder, so that it never touches /etc, /run or a
# system munged, and several can run side by side.
#   tools/slurm-local.sh start DIR   create DIR, start the daemons, wait until
#                                    the node is idle, print `export` lines
#                                    (also written to DIR/env.sh)
#   tools/slurm-local.sh stop DIR    cancel DIR's jobs, stop DIR's daemons;
#                                    idempotent; DIR itself is left in place
#   eval "$(tools/slurm-local.sh start "$d")"; sbatch --wrap 'echo hi'
# Needs (Debian 12) slurm-wlm munge, i.e. slurmctld slurmd slurm-client
# slurm-wlm-basic-plugins munge. Runs as root (SlurmUser=root).
# Environment: SLURM_LOCAL_TIMEOUT (seconds to wait for the node, default 60),
# SLURM_LOCAL_PORT (slurmctld port; slurmd gets the next one; default: the
# first free pair from a random start in 20000-39999).
set -euo pipefail

# Every daemon gets this in its environment, and `stop` kills only processes
# that carry it with DIR's value, so a stale pid file (pid reused) can never
# hit a stranger.
MARK=IBRFLOW_SLURM_LOCAL_DIR

die() {
  echo "slurm-local: $*" >&2
  exit 1
}
say() { echo "slurm-local: $*" >&2; }

usage() {
  sed -n '3,17p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

# kill -0 also succeeds on a zombie, and in containers whose init does not
# reap, a stopped daemon can stay one for good.
alive() {
  local stat
  stat=$(cat 2>/dev/null "/proc/$1/stat") || return 1
  stat=${stat##*) }
  [ "${stat%% *}" != Z ]
}

# True when process $1 was started by this script for folder $2.
ours() {
  local pid=$1 dir=$2 comm
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  alive "$pid" || return 1
  # 2> first: the < of a process that just exited must fail quietly. Here and
  # below no grep -q: it quits at the first match, and under pipefail the
  # writer it leaves to die of SIGPIPE turns the match into a failure.
  if tr '\0' '\n' 2>/dev/null <"/proc/$pid/environ" | grep -xF "$MARK=$dir" >/dev/null; then
    return 0
  fi
  # slurmstepd and slurmscriptd rewrite their argv area for the process
  # title, which wipes the start of their environment, mark included. Like
  # their parents they run in the folder of the log file, DIR/log.
  comm=$(cat 2>/dev/null "/proc/$pid/comm") || return 1
  case $comm in
  slurmstepd | slurmscriptd) [ "$(readlink 2>/dev/null "/proc/$pid/cwd")" = "$dir/log" ] ;;
  *) return 1 ;;
  esac
}

pid_of() { # pid file -> pid, if that process is ours
  local f=$1 dir=$2 pid
  [ -f "$f" ] || return 1
  pid=$(tr -dc '0-9' <"$f")
  ours "$pid" "$dir" && echo "$pid"
}

# Every live process of DIR's cluster (daemons, slurmstepds).
marked_pids() {
  local dir=$1 p
  for p in /proc/[0-9]*; do
    p=${p#/proc/}
    [ "$p" = "$$" ] && continue
    ours "$p" "$dir" && echo "$p"
  done
  return 0
}

descendants() {
  local kids k
  kids=$(ps -o pid= --ppid "$1" 2>/dev/null || true)
  for k in $kids; do
    echo "$k"
    descendants "$k"
  done
}

stop_pid() { # pid [grace in 0.2 s steps]: TERM, time to save state, then KILL
  local pid=$1 _
  kill -TERM "$pid" 2>/dev/null || return 0
  for _ in $(seq "${2:-50}"); do
    alive "$pid" || return 0
    sleep 0.2
  done
  kill -KILL "$pid" 2>/dev/null || true
}

port_busy() {
  local hex
  hex=$(printf ':%04X ' "$1")
  # field 2 is local address:port, field 4 the state (0A = LISTEN)
  awk -v p="$hex" 'NR > 1 && index($2 " ", p) && $4 == "0A" { f = 1 } END { exit !f }' \
    /proc/net/tcp /proc/net/tcp6 2>/dev/null
}

pick_ports() {
  local p
  if [ -n "${SLURM_LOCAL_PORT:-}" ]; then
    p=$SLURM_LOCAL_PORT
    if port_busy "$p" || port_busy $((p + 1)); then
      die "SLURM_LOCAL_PORT=$p: port $p or $((p + 1)) is already in use"
    fi
    echo "$p"
    return
  fi
  # A random start keeps two clusters started at the same moment apart;
  # the probe skips ports a running one (or anything else) listens on.
  p=$((20000 + (RANDOM % 10000) * 2))
  local _
  for _ in $(seq 200); do
    if ! port_busy "$p" && ! port_busy $((p + 1)); then
      echo "$p"
      return
    fi
    p=$((p + 2))
    [ "$p" -lt 40000 ] || p=20000
  done
  die "no two free TCP ports found in 20000-39999"
}

log_tails() {
  local dir=$1 f
  for f in "$dir"/log/* "$dir"/munge/munged.log; do
    [ -s "$f" ] || continue
    echo "---- last lines of $f" >&2
    tail -n 15 "$f" >&2
  done
}

write_config() {
  local dir=$1 host=$2 port=$3 cpus mem
  cpus=$(nproc)
  # slurmd drains a node that reports less memory than configured; 90% of
  # the total leaves room for what the kernel and other tenants hold back.
  mem=$(free -m | awk '/^Mem:/ { m = int($2 * 0.9); print (m > 0 ? m : 1) }')
  : >"$dir/plugstack.conf"
  cat >"$dir/slurm.conf" <<EOF
# Written by tools/slurm-local.sh; every path points into $dir.
ClusterName=ibrflow-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# Our own munged; client commands read this too, so SLURM_CONF is all they need.
AuthInfo=socket=$dir/munge/munge.socket

StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# Keeps a site's /etc/slurm/plugstack.conf (SPANK plugins) out of our jobs.
PlugStackConfig=$dir/plugstack.conf
MailProg=/bin/true

# No cgroups: sandboxes and containers rarely let us create them.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SwitchType=switch/none
MpiDefault=none
# Trust the node line below rather than the probed hardware, so a sandbox that
# reports odd topology or memory does not get the node drained.
SlurmdParameters=config_overrides
ReturnToService=2

SchedulerType=sched/backfill
# Batch jobs otherwise start on the next 3 s tick (default batch_sched_delay=3);
# with 0 they start within about 1 s of sbatch.
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MaxArraySize=10001
MaxJobCount=100000
# Finished jobs stay visible to squeue/scontrol this long (seconds) ...
MinJobAge=300
# ... and are appended here for good (no slurmdbd, so sacct has nothing else).
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
AccountingStorageType=accounting_storage/none
# Tests cancel jobs; do not make them wait 30 s between SIGTERM and SIGKILL.
KillWait=5
InactiveLimit=0

NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

wait_for() { # seconds, description, command (quiet; may call fail)...
  local secs=$1 what=$2 end
  shift 2
  end=$((SECONDS + secs))
  until "$@"; do
    if [ "$SECONDS" -ge "$end" ]; then
      say "timed out after ${secs}s waiting for $what"
      return 1
    fi
    sleep 0.2
  done
}

# For the waits: a daemon whose pid file names a process that is gone has
# failed (a port taken since we probed it, say); no point waiting it out.
died() {
  local f=$1/run/$2.pid
  [ -f "$f" ] && ! pid_of "$f" "$1" >/dev/null
}

ctld_up() {
  if died "$1" slurmctld; then
    fail "slurmctld exited"
  fi
  scontrol ping 2>/dev/null | grep ' is UP' >/dev/null
}

node_idle() {
  if died "$1" slurmd || died "$1" slurmctld; then
    fail "a daemon exited"
  fi
  [ "$(sinfo -h -N -n "$2" -o %T 2>/dev/null)" = "idle" ]
}

first_pass() { tail 2>/dev/null -c +$(($2 + 1)) "$1" | grep 'SchedulerParameters=' >/dev/null; }

no_jobs() { [ -z "$(squeue -h -o %A 2>/dev/null)" ]; }

cmd_start() {
  local dir=$1 host port timeout=${SLURM_LOCAL_TIMEOUT:-60} t0=$SECONDS
  [ "$(id -u)" -eq 0 ] || die "run as root (the cluster runs jobs as SlurmUser=root)"
  for c in munged mungekey slurmctld slurmd sinfo; do
    command -v "$c" >/dev/null || die "$c not found; apt-get install slurm-wlm munge"
  done
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd -P)
  # The munge socket path must fit a sockaddr_un (108 bytes).
  [ ${#dir} -le 80 ] || die "DIR path too long for a unix socket: $dir"
  if [ -n "$(marked_pids "$dir")" ]; then
    die "a cluster is already running from $dir; run: $0 stop $dir"
  fi
  host=$(hostname -s)
  port=$(pick_ports)

  # 0755 so that non-root users may reach the munge socket; munged refuses
  # directories that group or others can write.
  chmod 0755 "$dir"
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  chmod 0755 "$dir/munge" "$dir/state" "$dir/spool" "$dir/log" "$dir/run"
  rm -f "$dir/munge/munge.socket" "$dir/munge/munge.socket.lock"
  [ -s "$dir/munge/munge.key" ] || mungekey --create --keyfile="$dir/munge/munge.key"
  chmod 0600 "$dir/munge/munge.key"
  write_config "$dir" "$host" "$port"
  export SLURM_CONF=$dir/slurm.conf
  export "$MARK=$dir"

  fail() {
    say "$1"
    log_tails "$dir"
    cmd_stop "$dir" || true
    exit 1
  }

  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed" 2>>"$dir/log/munged.stderr" ||
    fail "munged did not start"
  wait_for 10 "munged" test -S "$dir/munge/munge.socket" || fail "munged did not start"

  local log_at=0
  [ -f "$dir/log/slurmctld.log" ] && log_at=$(stat -c %s "$dir/log/slurmctld.log")
  # Daemons fork off; what they print before their log file opens lands here.
  slurmctld -f "$SLURM_CONF" 2>>"$dir/log/slurmctld.stderr" >&2 ||
    fail "slurmctld did not start"
  wait_for "$timeout" "slurmctld" ctld_up "$dir" || fail "slurmctld does not answer"
  slurmd -f "$SLURM_CONF" -N "$host" 2>>"$dir/log/slurmd.stderr" >&2 ||
    fail "slurmd did not start"
  wait_for "$timeout" "node $host to be idle" node_idle "$dir" "$host" ||
    fail "node $host is not idle: $(sinfo -h -N -o '%T %E' 2>&1 || true)"
  # slurmctld runs its first scheduling pass about 3 s after it starts (it
  # logs the SchedulerParameters then); a job submitted before that waits for
  # it, so the first job of a test would look slow. Not fatal if the log
  # line never comes (other Slurm versions may word it differently).
  wait_for 10 "the first scheduling pass" first_pass "$dir/log/slurmctld.log" "$log_at" || true

  echo "export SLURM_CONF=$dir/slurm.conf" >"$dir/env.sh"
  cat "$dir/env.sh"
  say "up in $((SECONDS - t0))s: node $host, ports $port-$((port + 1)), logs in $dir/log"
}

cmd_stop() {
  local dir=$1 pid f
  [ -d "$dir" ] || return 0
  dir=$(cd "$dir" && pwd -P)
  local -x SLURM_CONF=$dir/slurm.conf
  # Cancel first: slurmstepd and the job's processes outlive a stopped slurmd.
  if pid_of "$dir/run/slurmctld.pid" "$dir" >/dev/null && [ -f "$dir/slurm.conf" ]; then
    local jobs
    jobs=$(squeue -h -o %A 2>/dev/null || true)
    if [ -n "$jobs" ]; then
      # shellcheck disable=SC2086 # one job id per word
      scancel $jobs 2>/dev/null || true
      wait_for 15 "jobs to end" no_jobs || true
    fi
  fi
  # slurmd before slurmctld, munged last: each needs the next one to finish.
  for f in run/slurmd.pid run/slurmctld.pid munge/munged.pid; do
    if pid=$(pid_of "$dir/$f" "$dir"); then stop_pid "$pid"; fi
  done
  # Left-over slurmstepds (slurmctld was dead, or a step would not die) and
  # the job processes below them, which nothing else would reap.
  local left
  left=$(marked_pids "$dir")
  if [ -n "$left" ]; then
    say "killing left-over processes of $dir: $(tr "\n" " " <<<"$left")"
    for pid in $left; do
      # shellcheck disable=SC2046 # one pid per word
      kill -KILL $(descendants "$pid") 2>/dev/null || true
      # An orphaned slurmstepd keeps retrying the dead slurmctld; 1 s is enough.
      stop_pid "$pid" 5
    done
  fi
  rm -f "$dir/munge/munge.socket" "$dir/munge/munge.socket.lock"
}

[ $# -eq 2 ] || usage
case $1 in
start) cmd_start "$2" ;;
stop) cmd_stop "$2" ;;
*) usage ;;
esac
