#!/usr/bin/env bash
# Stop the cluster of scripts/slurm/up.sh by the PIDs it recorded, and remove its directory.
# Idempotent: a cluster that is not up is not an error.
set -uo pipefail
DIR=${SLIPPLAN_SLURM_DIR:-/tmp/slipplan-slurm}
[ -d "$DIR" ] || exit 0
for daemon in slurmd slurmctld munged; do
  pidfile="$DIR/$daemon.pid"
  [ -f "$pidfile" ] || continue
  pid=$(cat "$pidfile")
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
  fi
done
if [ -f "$DIR/linked-etc-slurm-conf" ] && [ -L /etc/slurm/slurm.conf ]; then
  rm -f /etc/slurm/slurm.conf  # the link up.sh made; the directory belongs to the package
fi
rm -rf "$DIR"
echo "slurm-down: stopped and removed $DIR" >&2
