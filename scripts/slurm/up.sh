#!/usr/bin/env bash
# Bring up a local single-node SLURM cluster for slipplan's tests (as root, no systemd).
#
#   sudo scripts/slurm/up.sh            # prints the SLURM_CONF to export; idempotent
#   export SLURM_CONF=/tmp/slipplan-slurm/slurm.conf
#
# Everything it starts and writes lives in $SLIPPLAN_SLURM_DIR (default /tmp/slipplan-slurm): its own
# munge key and socket, slurm.conf (node line from `slurmd -C`), state, logs and the PIDs of the three
# daemons it starts (munged, slurmctld, slurmd), which scripts/slurm/down.sh stops; the one file outside
# it is a link /etc/slurm/slurm.conf, made only where none exists and removed by down.sh. The daemons listen
# on 127.0.0.1 only. Exit codes: 0 up, 3 cannot be had here (not root, no packages), 1 failed to start.
set -euo pipefail
DIR=${SLIPPLAN_SLURM_DIR:-/tmp/slipplan-slurm}
WAIT=${SLIPPLAN_SLURM_WAIT:-60}
PACKAGES="slurmctld slurmd slurm-client munge"

say() { echo "slurm-up: $*" >&2; }
[ "$(id -u)" = 0 ] || { say "needs root"; exit 3; }
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  say "installing $PACKAGES"
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $PACKAGES) >/dev/null 2>&1 \
    || { say "apt-get could not install $PACKAGES"; exit 3; }
fi

alive() { [ -f "$DIR/$1.pid" ] && kill -0 "$(cat "$DIR/$1.pid")" 2>/dev/null; }
if alive munged && alive slurmctld && alive slurmd; then
  say "already up"; echo "$DIR/slurm.conf"; exit 0
fi
"$(dirname "$0")/down.sh" >/dev/null 2>&1 || true  # a half-started cluster is stopped first

mkdir -p "$DIR"/{state,spool,log,munge}
chmod 700 "$DIR/munge"
dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$DIR/munge/munge.key"
SOCKET="$DIR/munge/munge.socket"
munged --force --key-file="$DIR/munge/munge.key" --socket="$SOCKET" --pid-file="$DIR/munge/munged.pid" \
  --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed"
for _ in $(seq 50); do [ -s "$DIR/munge/munged.pid" ] && break; sleep 0.1; done
cp "$DIR/munge/munged.pid" "$DIR/munged.pid"

NODE=$(slurmd -C | head -1 | sed 's/UpTime=.*//')
NAME=$(echo "$NODE" | sed -E 's/^NodeName=([^ ]+).*/\1/')
CPUS=$(echo "$NODE" | sed -E 's/.* CPUs=([0-9]+).*/\1/')
MEMORY=$(echo "$NODE" | sed -E 's/.* RealMemory=([0-9]+).*/\1/')
cat > "$DIR/slurm.conf" <<CONF
# Written by slipplan's scripts/slurm/up.sh: one node, one partition, no accounting, no cgroups.
ClusterName=slipplan
SlurmctldHost=$NAME(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCKET
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=$((MEMORY / CPUS / 2))
ReturnToService=2
MinJobAge=300
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
$NODE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=${SLIPPLAN_SLURM_PARTITION:-debug} Nodes=$NAME Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$DIR/slurm.conf"
# snakemake-executor-plugin-slurm-jobstep (0.6.1) removes SLURM_CONF from a job's nested srun, which
# then only finds Slurm's default path: link it there if nothing is there, and note it for down.sh.
if [ ! -e /etc/slurm/slurm.conf ]; then
  mkdir -p /etc/slurm && ln -s "$SLURM_CONF" /etc/slurm/slurm.conf && touch "$DIR/linked-etc-slurm-conf"
fi
slurmctld -f "$SLURM_CONF" -i   # -i: ignore any state of an earlier run of this directory
slurmd -f "$SLURM_CONF"
for _ in $(seq $((WAIT * 2))); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    say "up: $(sinfo -h -o '%P %D %T %c CPUs')"; echo "$SLURM_CONF"; exit 0
  fi
  sleep 0.5
done
say "the node did not come up within ${WAIT}s; see $DIR/log/"; tail -5 "$DIR/log/"*.log >&2 || true
exit 1
