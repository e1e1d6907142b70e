#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the campaign test
# (tests/slurm.rs) and for trying `campaign plan --scheduler slurm`:
#   scripts/slurm-local.sh start   installs Debian's slurm-wlm and munge when
#                                  missing, writes a one-node configuration
#                                  under $RAILQUAKE_SLURM (default
#                                  /tmp/railquake-slurm), starts munged,
#                                  slurmctld and slurmd, and waits for the
#                                  node; prints the SLURM_CONF to export
#   scripts/slurm-local.sh stop    stops them
# Every daemon runs as the calling user with its files under that directory,
# so nothing in /etc is changed beyond the packages.
set -euo pipefail
dir=${RAILQUAKE_SLURM:-/tmp/railquake-slurm}
conf=$dir/slurm.conf
socket=$dir/munge/munge.socket

stop() {
    # Jobs first, so that no job step outlives the cluster.
    if [ -f "$conf" ] && command -v scancel >/dev/null; then
        SLURM_CONF=$conf scancel --user="$(id -un)" 2>/dev/null || true
    fi
    for pidfile in "$dir"/run/slurmd.pid "$dir"/run/slurmctld.pid "$dir"/munge/munged.pid; do
        [ -f "$pidfile" ] || continue
        pid=$(cat "$pidfile")
        rm -f "$pidfile"
        # Only this cluster's daemons: a stale pid file's number may be
        # another process's now.
        case "$(cat /proc/"$pid"/comm 2>/dev/null)" in
            slurmd | slurmctld | munged) ;;
            *) continue ;;
        esac
        kill "$pid" 2>/dev/null || true
        # Wait for it to go (slurmctld saves its state first), then insist.
        for _ in $(seq 1 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -9 "$pid" 2>/dev/null || true
    done
}

start() {
    if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
        if ! command -v apt-get >/dev/null; then
            echo "slurm-wlm and munge are missing and there is no apt-get: install them (Debian: apt-get install slurm-wlm munge)" >&2
            exit 1
        fi
        sudo=""
        if [ "$(id -u)" != 0 ]; then
            command -v sudo >/dev/null || {
                echo "slurm-wlm and munge are missing: installing them needs root or sudo" >&2
                exit 1
            }
            sudo=sudo
        fi
        echo "installing slurm-wlm and munge (Debian packages)" >&2
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq slurm-wlm munge >/dev/null
    fi
    stop
    rm -rf "$dir"
    mkdir -p "$dir"/{munge,spool,state,log,run}
    chmod 700 "$dir"/munge
    dd if=/dev/urandom of="$dir"/munge/munge.key bs=128 count=1 status=none
    chmod 600 "$dir"/munge/munge.key
    # munged refuses to run as root without --force; the key, socket and
    # logs are this cluster's own.
    munged --force --key-file="$dir"/munge/munge.key --socket="$socket" \
        --pid-file="$dir"/munge/munged.pid --log-file="$dir"/log/munged.log \
        --seed-file="$dir"/munge/munged.seed
    host=$(hostname -s)
    user=$(id -un)
    cpus=$(nproc)
    memory=$(awk '/MemTotal/ {m = int($2 / 1024) - 2048; if (m < 512) m = 512; print m}' /proc/meminfo)
    ctld_port=${RAILQUAKE_SLURMCTLD_PORT:-16817}
    slurmd_port=${RAILQUAKE_SLURMD_PORT:-16818}
    for port in "$ctld_port" "$slurmd_port"; do
        if (exec 3<>/dev/tcp/127.0.0.1/"$port") 2>/dev/null; then
            echo "port $port is in use (another cluster?): set RAILQUAKE_SLURMCTLD_PORT and RAILQUAKE_SLURMD_PORT" >&2
            exit 1
        fi
    done
    cat >"$conf" <<CONF
ClusterName=railquake-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF=$conf
    slurmctld -f "$conf"
    slurmd -f "$conf"
    for _ in $(seq 1 100); do
        if sinfo -h -o %T 2>/dev/null | grep -qE '^idle'; then
            echo "SLURM_CONF=$conf"
            return 0
        fi
        sleep 0.2
    done
    echo "the node did not come up; logs in $dir/log" >&2
    sinfo >&2 || true
    tail -n 20 "$dir"/log/*.log >&2 || true
    return 1
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    *) echo "usage: $0 start|stop" >&2; exit 2 ;;
esac
