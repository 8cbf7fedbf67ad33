"""What the Snakefile does before it plans the DAG, so that re-running the same command resumes any stop.

* A lock left in ``.snakemake/locks`` by a workflow that no longer runs is removed; a lock held by a
  live one is kept, and Snakemake then refuses to start as usual.  The workflow that holds the lock
  records itself in ``.snakemake/slipplan-owner.json`` (host, pid, and the process's start time, so
  that a reused pid is not mistaken for it); a lock is stale when that process is gone on this host
  and no other snakemake runs in this directory.
* Every stored file the workflow depends on is verified (:mod:`slipplan.app.integrity`); a damaged one
  is deleted, so that the workflow recomputes it.

Files interrupted mid-job are handled by Snakemake itself: ``profiles/default/config.yaml`` sets
``rerun-incomplete``, so their jobs run again.
"""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path

OWNER = "slipplan-owner.json"


def process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (field 22 of /proc/pid/stat), or None if it does not exist."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def record_owner(state_dir: Path) -> None:
    """Write who holds the lock now (called by the Snakefile's ``onstart``, after Snakemake locked)."""
    me = {"host": socket.gethostname(), "pid": os.getpid(), "start": process_start(os.getpid())}
    state_dir.mkdir(parents=True, exist_ok=True)
    (state_dir / OWNER).write_text(json.dumps(me))


def owner_alive(state_dir: Path) -> bool:
    """True unless the recorded owner is gone on this host (unknown owners on other hosts count as alive)."""
    try:
        owner = json.loads((state_dir / OWNER).read_text())
    except (OSError, ValueError):
        return False
    if owner.get("host") != socket.gethostname():
        return True
    return process_start(int(owner["pid"])) == owner.get("start")


def other_snakemake_here(workdir: Path) -> bool:
    """True if another snakemake process runs with ``workdir`` as its working directory."""
    mine = {os.getpid(), os.getppid()}
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if int(proc.name) in mine or Path(os.readlink(proc / "cwd")) != workdir.resolve():
                continue
            argv = (proc / "cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        if any(b"snakemake" in arg for arg in argv[:3]):
            return True
    return False


def clear_stale_locks(workdir: Path) -> list[Path]:
    """Remove the locks of a workflow that no longer runs; return the removed lock files."""
    state_dir = workdir / ".snakemake"
    locks = sorted((state_dir / "locks").glob("*.lock"))
    if not locks or owner_alive(state_dir) or other_snakemake_here(workdir):
        return []
    for lock in locks:
        lock.unlink(missing_ok=True)
    return locks


def outputs_of_missing_inputs(edges, produced, dry_run: bool = False) -> list[Path]:
    """Delete the existing outputs of every rule one of whose workflow-made inputs is missing, transitively.

    Snakemake does not rerun a target whose intermediate inputs went missing; deleting the target
    makes it.  ``edges``: (outputs, inputs) of each rule; ``produced(path)``: True if a rule makes it;
    ``dry_run``: delete nothing, return what would be deleted.
    """
    gone: set[str] = set()
    removed: list[Path] = []
    changed = True
    while changed:
        changed = False
        for outputs, inputs in edges:
            if not any(produced(i) and (i in gone or not Path(i).exists()) for i in inputs):
                continue
            for out in outputs:
                if out not in gone and Path(out).exists():
                    gone.add(out)
                    removed.append(Path(out))
                    changed = True
    if not dry_run:
        for path in removed:
            path.unlink()
    return removed
