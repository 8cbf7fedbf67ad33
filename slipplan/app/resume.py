"""What the Snakefile does before it plans the DAG, so that re-running the same command resumes any stop.

* A lock left in ``.snakemake/locks`` by a workflow that no longer runs is removed; a lock held by a
  live one is kept, and Snakemake then refuses to start as usual.  The workflow that holds the lock
  records itself in ``.snakemake/slipplan-owner.json`` (host, pid, and the process's start time, so
  that a reused pid is not mistaken for it); a lock is stale when that process is gone on this host
  and no other snakemake runs in this directory.
* Every stored file the workflow depends on is verified (:mod:`slipplan.app.integrity`); a damaged one
  is deleted, so that the workflow recomputes it (:func:`resume_workflow`, on the jobs of
  :func:`slipplan.app.dag.plan_workflow`).

Files interrupted mid-job are handled by Snakemake itself: ``profiles/default/config.yaml`` sets
``rerun-incomplete``, so their jobs run again.
"""

from __future__ import annotations

import json
import os
import re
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


#: Snakemake's options for a call that runs no job: a dry run, the graphs, the summaries, the lint, the
#: rule list, and --touch (which only marks outputs as new); the short ones may come in a cluster (-np).
NO_JOB_LONG = ("--dry-run", "--dryrun", "--dag", "--rulegraph", "--filegraph", "--summary",
               "--detailed-summary", "--lint", "--list-rules", "--list", "--touch")  # fmt: skip
NO_JOB_SHORT = set("nSDlt")


def dry_run_asked(argv: list[str]) -> bool:
    """``argv`` asks Snakemake for a call that runs no job (:data:`NO_JOB_LONG`, or a short flag of
    :data:`NO_JOB_SHORT` alone or in a cluster such as ``-np`` or ``-nj2``): Snakemake's own
    ``workflow.dryrun`` is still False while the Snakefile is parsed, so resume would delete files."""
    for arg in argv[1:]:
        if arg.split("=")[0] in NO_JOB_LONG:
            return True
        flags = re.match(r"-([A-Za-z]+)", arg) if not arg.startswith("--") else None
        if flags and NO_JOB_SHORT & set(flags.group(1)):
            return True
    return False


def checked_files(plan, root: Path = Path(".")) -> list[str]:
    """The files checked before the DAG is planned: each vouches for the files made with it."""
    runs = [p for job in plan.run_jobs for p in job.outputs if p.endswith("summary.parquet")]
    results = root / "results"
    chunks = sorted(results.glob("*/chunks/*/summary.parquet")) + sorted(
        results.glob("tracking/chunks/*/tracking.parquet")
    )
    return runs + plan.aggregates + [str(p.relative_to(root)) for p in chunks]


def resume_workflow(plan, rules, dry_run: bool) -> list[str]:
    """Make a re-run of the same command resume: a stale lock removed; every checked file that is
    damaged deleted, and so every output of a rule one of whose inputs is missing (nothing deleted
    in a dry run). ``rules`` are Snakemake's; paths are relative to the working directory. Returns
    the messages, one a line."""
    from slipplan.app.integrity import remove_damaged

    said = [f"slipplan: removed the lock of a workflow that no longer runs: {lock}"
            for lock in clear_stale_locks(Path.cwd())]  # fmt: skip
    redo = "a run without --dry-run recomputes it" if dry_run else "it will be recomputed"
    for path, why in remove_damaged(checked_files(plan), dry_run=dry_run):
        said.append(f"slipplan: {path} is damaged ({why}); {redo}")
    edges = [(list(map(str, r.output)), list(map(str, r.input))) for r in rules if not r.has_wildcards()]
    for path in outputs_of_missing_inputs(
        edges, lambda p: any(r.is_producer(p) for r in rules), dry_run=dry_run
    ):
        said.append(f"slipplan: {path} depends on a file that is missing; {redo}")
    return said
