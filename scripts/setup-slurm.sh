#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for the SLURM tests (tests/slurm.rs) and for
# trying job scripts by hand (DESIGN.md, appendix "SLURM on these machines"):
#   1. Debian's `slurm-wlm` and `munge` (apt-get; skipped when they are installed), and
#      `libpmix-dev`: SLURM's mpi/pmix plugin loads the unversioned libpmix.so that only the
#      -dev package holds, and without it `srun --mpi=pmix` (how job.slurm starts LIGGGHTS's
#      MPI ranks, which Debian's OpenMPI needs) fails;
#   2. a munge key and /etc/slurm/slurm.conf for this machine: its hostname, its CPUs (nproc)
#      and memory, no cgroups (proctrack/linuxproc, task/none), SlurmUser=root, state, spool,
#      logs and pid files under $FRACSEAL_SLURM_DIR (default /var/spool/fracseal-slurm);
#   3. `munged`, `slurmctld` and `slurmd` as plain background daemons (there is no systemd),
#      each with a pid file; then it waits until `sinfo` shows the node idle.
# Idempotent: daemons already running with this configuration are left alone, so a second run
# takes a second or two. slurmctld starts with no jobs (a test cluster: nothing an interrupted
# test left behind runs later). Must run as root.
#
#   scripts/setup-slurm.sh          install, configure, start, wait for the node
#   scripts/setup-slurm.sh stop     stop the three daemons by their pid files
#   scripts/setup-slurm.sh pids     print the pid files (one a line), for the tests
set -euo pipefail

STATE="${FRACSEAL_SLURM_DIR:-/var/spool/fracseal-slurm}"
CONF=/etc/slurm/slurm.conf
MUNGE_PID=/run/munge/munged.pid
CTLD_PID="$STATE/slurmctld.pid"
SLURMD_PID="$STATE/slurmd.pid"
APT=(apt-get -y -q -o DPkg::Lock::Timeout=600)

say() { echo "setup-slurm: $*"; }
die() {
    echo "setup-slurm: ERROR: $*" >&2
    exit 1
}

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

# Stop a daemon by its pid file: TERM, then KILL after 10 s.
stop_one() {
    local name=$1 file=$2 pid
    if ! alive "$file"; then
        rm -f "$file"
        return 0
    fi
    pid=$(cat "$file")
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if kill -0 "$pid" 2>/dev/null; then
        say "$name (pid $pid) ignored SIGTERM for 10 s: SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$file"
    say "stopped $name (pid $pid)"
}

case "${1:-}" in
stop)
    stop_one slurmd "$SLURMD_PID"
    stop_one slurmctld "$CTLD_PID"
    stop_one munged "$MUNGE_PID"
    exit 0
    ;;
pids)
    printf '%s\n' "$SLURMD_PID" "$CTLD_PID" "$MUNGE_PID"
    exit 0
    ;;
"") ;;
*) die "unknown argument '$1' (none, 'stop' or 'pids')" ;;
esac

t0=$SECONDS
[ "$(id -u)" -eq 0 ] || die "run as root (munged, slurmctld and slurmd are started as root here: SlurmUser=root)"

# --- 1. the packages --------------------------------------------------------------------------
installed() { [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null || true)" = "install ok installed" ]; }
installed_now=
if ! installed slurm-wlm || ! installed munge || ! installed libpmix-dev; then
    installed_now=1
    command -v apt-get >/dev/null || die "apt-get not found: install Debian's slurm-wlm and munge by hand"
    say "apt-get update"
    "${APT[@]}" update >/dev/null || die "apt-get update failed (no network or broken sources?)"
    say "installing Debian's slurm-wlm, munge and libpmix-dev"
    # policy-rc.d 101: the packages' maintainer scripts must not try to start services.
    policy=/usr/sbin/policy-rc.d
    had_policy=
    [ -e "$policy" ] && had_policy=1
    if [ -z "$had_policy" ]; then
        printf '#!/bin/sh\nexit 101\n' >"$policy"
        chmod 755 "$policy"
    fi
    DEBIAN_FRONTEND=noninteractive "${APT[@]}" install --no-install-recommends slurm-wlm munge libpmix-dev >/dev/null ||
        { [ -n "$had_policy" ] || rm -f "$policy"; die "apt-get install slurm-wlm munge libpmix-dev failed; see 'apt-cache policy slurm-wlm munge libpmix-dev'"; }
    [ -n "$had_policy" ] || rm -f "$policy"
fi
for cmd in munged slurmctld slurmd sbatch sinfo scontrol; do
    command -v "$cmd" >/dev/null || die "'$cmd' is missing after installing slurm-wlm and munge"
done

# --- 2. munge ---------------------------------------------------------------------------------
id munge >/dev/null 2>&1 || die "the munge package made no 'munge' user"
install -d -o munge -g munge -m 700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 755 /run/munge
if [ ! -s /etc/munge/munge.key ]; then
    say "creating the munge key"
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key

# --- 3. slurm.conf ----------------------------------------------------------------------------
HOST=$(hostname -s)
CPUS=$(nproc)
# RealMemory a little under what the kernel reports, so that slurmd never drains the node for
# having less memory than configured.
MEM_MB=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.95 }' /proc/meminfo)
mkdir -p "$STATE/ctld" "$STATE/d" /etc/slurm
conf=$(
    cat <<EOF
# Written by fracseal's scripts/setup-slurm.sh: one node, this machine.
ClusterName=fracseal
SlurmctldHost=$HOST
SlurmUser=root
AuthType=auth/munge
CryptoType=crypto/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# The node's own count of sockets and cores may differ from CPUs= below: trust the config.
SlurmdParameters=config_overrides
ReturnToService=2
# Jobs may be requeued (fracseal's job.slurm requeues itself on its time-limit warning); a
# job's processes get SIGTERM, then SIGKILL after KillWait seconds.
JobRequeue=1
KillWait=10
MinJobAge=300
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_min_interval=100000
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$STATE/ctld
SlurmdSpoolDir=$STATE/d
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$STATE/slurmctld.log
SlurmdLogFile=$STATE/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
)
# Daemons started before a package was installed (slurmd loads the pmix plugin when it
# starts) restart as for a new configuration.
changed=$installed_now
if [ ! -f "$CONF" ] || [ "$(cat "$CONF")" != "$conf" ]; then
    printf '%s\n' "$conf" >"$CONF"
    changed=1
    say "wrote $CONF ($HOST, $CPUS CPUs, $MEM_MB MB)"
fi

# --- 4. the daemons ---------------------------------------------------------------------------
if [ -n "$changed" ]; then
    # A new configuration: restart whatever runs with the old one.
    stop_one slurmd "$SLURMD_PID"
    stop_one slurmctld "$CTLD_PID"
fi
if ! alive "$MUNGE_PID"; then
    rm -f "$MUNGE_PID" /run/munge/munge.socket.2*
    runuser -u munge -- munged --pid-file="$MUNGE_PID" || die "munged did not start: see /var/log/munge/munged.log"
    say "started munged (pid $(cat "$MUNGE_PID"))"
fi
munge -n | unmunge >/dev/null || die "munge does not work (munge -n | unmunge)"
if ! alive "$CTLD_PID"; then
    # -c: start with no jobs. This is a test cluster: jobs that an interrupted test left in the
    # saved state must not run when the daemons start again.
    slurmctld -c || die "slurmctld did not start: see $STATE/slurmctld.log"
    for _ in $(seq 50); do alive "$CTLD_PID" && break; sleep 0.1; done
    alive "$CTLD_PID" || die "slurmctld exited: see $STATE/slurmctld.log"
    say "started slurmctld (pid $(cat "$CTLD_PID"))"
fi
if ! alive "$SLURMD_PID"; then
    slurmd || die "slurmd did not start: see $STATE/slurmd.log"
    for _ in $(seq 50); do alive "$SLURMD_PID" && break; sleep 0.1; done
    alive "$SLURMD_PID" || die "slurmd exited: see $STATE/slurmd.log"
    say "started slurmd (pid $(cat "$SLURMD_PID"))"
fi

# --- 5. wait for the node ---------------------------------------------------------------------
state=
for _ in $(seq 120); do
    state=$(sinfo -h -n "$HOST" -o '%T' 2>/dev/null || true)
    case "$state" in
    idle | mixed | allocated) break ;;
    drain* | down*)
        # A node drained by an earlier configuration (e.g. "Low RealMemory") comes back now.
        scontrol update NodeName="$HOST" State=RESUME >/dev/null 2>&1 || true
        ;;
    esac
    sleep 0.5
done
case "$state" in
idle | mixed | allocated) ;;
*) die "the node $HOST is '${state:-not known}' after 60 s: see $STATE/slurmctld.log, $STATE/slurmd.log and 'scontrol show node'" ;;
esac
say "node $HOST is $state ($CPUS CPUs); ready in $((SECONDS - t0)) s"
