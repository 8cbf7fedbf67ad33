#!/usr/bin/env bash
# `make test-slurm`: bring the local cluster up, run tests/slurm against it, take it down (always).
# If the cluster cannot be had here (not root, no packages), the tests are skipped and say why.
set -uo pipefail
cd "$(dirname "$0")/../.."
PYTHON=${PYTHON:-.venv/bin/python}
here=$(cd "$(dirname "$0")" && pwd)
trap '"$here/down.sh"' EXIT
start=$(date +%s)
conf=$(timeout 180 "$here/up.sh")
code=$?
if [ $code -eq 0 ]; then
  export SLURM_CONF=$conf
else
  export SLIPPLAN_SLURM_SKIP="scripts/slurm/up.sh exited with $code (3: not root or no packages; 1: the daemons did not start)"
fi
timeout 600 "$PYTHON" -m pytest -q -m slurm tests/slurm
status=$?
echo "test-slurm: $(( $(date +%s) - start )) s in all, cluster up and down included"
exit $status
