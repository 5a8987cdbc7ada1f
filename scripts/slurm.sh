#!/usr/bin/env bash
# Brings up and tears down a real one-node SLURM cluster on this (Debian) machine, for
# testing job submission (arrays, dependencies, requeue) against the real scheduler.
#
# Usage:
#   scripts/slurm.sh up      # install slurm-wlm + munge if missing, configure, start munged,
#                            # slurmctld and slurmd, wait until the node is idle (idempotent)
#   scripts/slurm.sh down    # stop the daemons started by `up` (by pid file); keep config/state
#   scripts/slurm.sh status  # show daemons and sinfo; exit nonzero unless the cluster is up
#   scripts/slurm.sh env     # print `export SLURM_CONF=...`; use as: eval "$(scripts/slurm.sh env)"
#
# All state (slurm.conf, munge key and socket, spool, state save, logs, pid files) lives in
# SLURM_STATE_DIR (default: target/slurm in the repository). This script writes nothing under
# /etc (the packages' own defaults there go unused): clients need only SLURM_CONF, since
# slurm.conf names the private munge socket (AuthInfo).
# Daemons are started directly (no systemd in a container) and run as root (SlurmUser=root).
# Optional: SLURM_UP_TIMEOUT (seconds, default 60), SLURMCTLD_PORT (6817), SLURMD_PORT (6818).
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
STATE="$(realpath -m "${SLURM_STATE_DIR:-$ROOT/target/slurm}")"
CONF="$STATE/etc/slurm.conf"
MUNGE_DIR="$STATE/munge"
MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
MUNGE_KEY="$MUNGE_DIR/munge.key"
RUN="$STATE/run"
LOG="$STATE/log"
UP_TIMEOUT="${SLURM_UP_TIMEOUT:-60}"
CTLD_PORT="${SLURMCTLD_PORT:-6817}"
SLURMD_PORT="${SLURMD_PORT:-6818}"
# The node is named after the host (so `hostname` inside jobs matches it) but reached via
# 127.0.0.1 and started with -N, so neither DNS nor /etc/hosts has to know the name.
NODE="$(hostname -s)"

# The daemons and clients read this; always ours, whatever the caller had set.
export SLURM_CONF="$CONF"

say() { echo "slurm.sh: $*" >&2; }
fail() {
    say "$*"
    exit 1
}

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

install_packages() {
    local cmd missing=0
    for cmd in munged munge unmunge slurmctld slurmd sinfo sbatch scontrol; do
        command -v "$cmd" >/dev/null 2>&1 || missing=1
    done
    [ "$missing" -eq 0 ] && return 0
    say "installing slurm-wlm and munge with apt-get"
    local apt=(env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends
        slurm-wlm munge)
    # A stale or empty package list makes the install fail; refresh it only then.
    if ! as_root "${apt[@]}"; then
        as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q
        as_root "${apt[@]}"
    fi
}

# Whether a process lives. A zombie does not count: pid 1 of a container may be slow to
# reap (or never reap) the daemons, which it inherits as they detach.
alive() {
    local stat
    stat="$(cat "/proc/$1/stat" 2>/dev/null)" || return 1
    stat="${stat##*) }"
    [ "${stat%% *}" != Z ]
}

# pid of a daemon started here if it still runs (checked against its name, since pids get reused).
running_pid() {
    local name="$1" pidfile="$RUN/$1.pid" pid
    [ -s "$pidfile" ] || return 1
    pid="$(cat "$pidfile")"
    [[ "$pid" =~ ^[0-9]+$ ]] && alive "$pid" || return 1
    [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$name" ] || return 1
    echo "$pid"
}

# Memory for Slurm in MB: MemTotal (or a lower cgroup limit) less 10% (at least 512 MB)
# headroom, so slurmd never finds less than configured (it would drain the node).
detect_memory_mb() {
    local total_kb limit mb headroom
    total_kb="$(awk '/^MemTotal:/ {print $2}' /proc/meminfo)"
    mb=$((total_kb / 1024))
    for limit in /sys/fs/cgroup/memory.max /sys/fs/cgroup/memory/memory.limit_in_bytes; do
        if [ -r "$limit" ] && [[ "$(cat "$limit")" =~ ^[0-9]+$ ]]; then
            local lmb=$(($(cat "$limit") / 1024 / 1024))
            [ "$lmb" -lt "$mb" ] && mb="$lmb"
        fi
    done
    headroom=$((mb / 10))
    [ "$headroom" -lt 512 ] && headroom=512
    echo $((mb - headroom))
}

# Writes slurm.conf; sets CONFIG_CHANGED=1 if it differs from the one there was.
CONFIG_CHANGED=0
write_config() {
    local cpus mem defmem
    cpus="$(nproc)"
    mem="$(detect_memory_mb)"
    [ "$mem" -gt 0 ] || fail "too little memory for a node"
    # Without a default, CR_Core_Memory gives a job without --mem the whole node's memory,
    # so such jobs would run one at a time.
    defmem=$((mem / cpus))
    [ "$defmem" -gt 1024 ] && defmem=1024
    mkdir -p "$STATE/etc"
    cat >"$CONF.tmp" <<EOF
# Written by scripts/slurm.sh; rewritten on every \`up\`.
ClusterName=btf
SlurmctldHost=localhost
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root

# munge with a private socket; clients, slurmctld and slurmd all read it from here.
# cred_expire (default 120 s) is also how long a requeued job waits before it may start.
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET,cred_expire=10

StateSaveLocation=$STATE/state
SlurmdSpoolDir=$STATE/spool/slurmd
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info

# No cgroups in a container: track processes by parent pid, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
# Setting the submitter's ulimits in the job can fail in a container; not needed here.
PropagateResourceLimits=NONE

# Cores and memory are consumable, so --cpus-per-task and --mem are enforced in scheduling.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=$defmem
# Jobs are scheduled on submit/finish events anyway; also run the full and backfill
# passes every second (defaults 60 s, 30 s) so nothing waits long.
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1
# A job whose afterok dependency failed is cancelled instead of pending forever with
# reason DependencyNeverSatisfied (in 22.05 this is no longer a SchedulerParameters option).
DependencyParameters=kill_invalid_depend
# Finished jobs stay visible to \`scontrol show job\` for 10 minutes (there is no accounting).
MinJobAge=600
KillWait=5
InactiveLimit=0
ReturnToService=2

NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
    if [ -f "$CONF" ] && cmp -s "$CONF" "$CONF.tmp"; then
        rm -f "$CONF.tmp"
    else
        mv "$CONF.tmp" "$CONF"
        CONFIG_CHANGED=1
    fi
}

start_munged() {
    if running_pid munged >/dev/null; then return 0; fi
    # munged refuses keys readable by others and sockets in group/world-writable directories.
    if [ ! -s "$MUNGE_KEY" ]; then
        (umask 077 && head -c 1024 /dev/urandom >"$MUNGE_KEY")
    fi
    chmod 0600 "$MUNGE_KEY"
    # 9>&-: daemons must not inherit (and so hold) the lock taken in with_lock.
    munged --socket="$MUNGE_SOCKET" --key-file="$MUNGE_KEY" --pid-file="$RUN/munged.pid" \
        --log-file="$LOG/munged.log" --seed-file="$MUNGE_DIR/munged.seed" 9>&- ||
        fail "munged failed to start; see $LOG/munged.log"
    local i
    for i in $(seq 50); do
        if munge -n -S "$MUNGE_SOCKET" 2>/dev/null | unmunge -S "$MUNGE_SOCKET" >/dev/null 2>&1; then
            return 0
        fi
        sleep 0.1
    done
    show_logs
    fail "munged does not answer on $MUNGE_SOCKET"
}

show_logs() {
    local f
    for f in "$LOG/munged.log" "$LOG/slurmctld.log" "$LOG/slurmd.log"; do
        [ -f "$f" ] || continue
        echo "---- tail of $f" >&2
        tail -n 25 "$f" >&2
    done
}

node_state() {
    sinfo -h -n "$NODE" -o %t 2>/dev/null | head -n 1
}

# Node answers and takes jobs: idle, or busy with jobs (a second `up` while jobs run).
# Until the running slurmd registers, sinfo shows the state saved by the last slurmctld,
# so also require that the node's SlurmdStartTime is not older than the slurmd process.
node_ready() {
    local pid started registered
    [[ "$(node_state)" =~ ^(idle|mix|alloc|comp)$ ]] || return 1
    pid="$(running_pid slurmd)" || return 1
    started="$(date -d "$(ps -o lstart= -p "$pid")" +%s)" || return 1
    registered="$(scontrol show node "$NODE" 2>/dev/null |
        sed -n 's/.*SlurmdStartTime=\([0-9T:-]*\).*/\1/p')"
    [ -n "$registered" ] && [ "$(date -d "$registered" +%s)" -ge "$started" ]
}

cmd_up() {
    local start name
    install_packages
    start=$SECONDS
    [ "${#MUNGE_SOCKET}" -lt 100 ] ||
        fail "munge socket path too long for a Unix socket: $MUNGE_SOCKET (set SLURM_STATE_DIR)"
    mkdir -p "$MUNGE_DIR" "$RUN" "$LOG" "$STATE/state" "$STATE/spool/slurmd"
    chmod 0755 "$STATE" "$MUNGE_DIR" "$RUN" "$LOG"
    write_config

    start_munged
    if ! running_pid slurmctld >/dev/null; then
        slurmctld -f "$CONF" 9>&- || { show_logs; fail "slurmctld failed to start"; }
    elif [ "$CONFIG_CHANGED" -eq 1 ]; then
        say "slurm.conf changed; reconfiguring running daemons"
        scontrol reconfigure || true
    fi
    if ! running_pid slurmd >/dev/null; then
        slurmd -f "$CONF" -N "$NODE" 9>&- || { show_logs; fail "slurmd failed to start"; }
    fi

    while ! node_ready; do
        # A daemon that died (e.g. its port is taken) will not come back: fail early. The
        # grace period is for the pid files, which the daemons write after detaching.
        if [ $((SECONDS - start)) -ge 3 ]; then
            for name in munged slurmctld slurmd; do
                running_pid "$name" >/dev/null || { show_logs; fail "$name is not running"; }
            done
        fi
        if [ $((SECONDS - start)) -ge "$UP_TIMEOUT" ]; then
            sinfo -N -l >&2 || true
            show_logs
            fail "node $NODE not idle after ${UP_TIMEOUT}s (state: $(node_state || true))"
        fi
        sleep 0.2
    done
    say "cluster up in $((SECONDS - start))s: node $NODE $(node_state); SLURM_CONF=$CONF"
}

stop_daemon() {
    local name="$1" pid i
    if pid="$(running_pid "$name")"; then
        kill -TERM "$pid" 2>/dev/null || true
        for i in $(seq 100); do
            alive "$pid" || break
            sleep 0.1
        done
        if alive "$pid"; then
            say "$name ($pid) ignored SIGTERM; killing it"
            kill -KILL "$pid" 2>/dev/null || true
        fi
        say "stopped $name ($pid)"
    fi
    rm -f "$RUN/$name.pid"
}

cmd_down() {
    # slurmd first (it reports to slurmctld), munged last (both authenticate through it).
    # Job steps (slurmstepd) still running are left alone, as when slurmd restarts.
    stop_daemon slurmd
    stop_daemon slurmctld
    stop_daemon munged
}

cmd_status() {
    local name pid ok=0
    for name in munged slurmctld slurmd; do
        if pid="$(running_pid "$name")"; then
            echo "$name: running (pid $pid)"
        else
            echo "$name: not running"
            ok=1
        fi
    done
    if running_pid slurmctld >/dev/null && running_pid munged >/dev/null; then
        sinfo || ok=1
    fi
    [ "$ok" -eq 0 ] && node_ready || { echo "cluster is not up"; return 1; }
    echo "cluster is up (SLURM_CONF=$CONF)"
}

cmd_env() {
    printf 'export SLURM_CONF=%q\n' "$CONF"
}

# One `up`/`down` at a time per state directory.
with_lock() {
    mkdir -p "$STATE"
    exec 9>"$STATE/.lock"
    flock 9
    "$@"
}

case "${1:-}" in
up) with_lock cmd_up ;;
down) with_lock cmd_down ;;
status) cmd_status ;;
env) cmd_env ;;
*)
    sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
    ;;
esac
