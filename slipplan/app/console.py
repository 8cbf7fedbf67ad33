"""What ``slipplan`` prints and how it ends: one line per run, the runs it skipped, Ctrl-C, ``strict``.

* **One line per run** on the console by default: the run_id, its status, its iterations and
  error, and where it is stored (a run that did not converge alone adds its message on a second
  line).  ``slipplan -v`` (``verbose=true``) also prints every iteration.  A log file gets every
  line either way: a file handler, or a stdout that is a file (``> run.log``, a batch job's log).
* **Resume**: a run already stored and sound under ``output_root`` is skipped and reported from its
  stored summary (:func:`stored_outcome`); a multirun ends with one line counting both.
* **Ctrl-C** ends the command with one line and exit code 130; the same command resumes.
* **strict=true**: the command exits 3, saying so in one line, unless every run converged.
"""

from __future__ import annotations

import logging
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

log = logging.getLogger("slipplan")
INTERRUPTED_EXIT = 130  # 128 + SIGINT, as a shell reports a Ctrl-C'd command
STRICT_EXIT = 3
#: ``extra=`` of a record that only ``-v`` shows on the console (a log file always has it).
DETAIL = {"detail": True}


@dataclass(frozen=True)
class Outcome:
    """How one run of the command ended, planned now or read back from its stored summary."""

    run_id: str
    status: str
    iterations: int
    error: float
    out: Path
    message: str
    skipped: bool = False


@dataclass
class Session:
    """The runs this process has stored or skipped, and the switches of its command."""

    outcomes: list[Outcome] = field(default_factory=list)
    interrupted: bool = (
        False  # Ctrl-C came, even if a library turned its KeyboardInterrupt into another error
    )
    strict: bool = False
    multirun: bool = False


SESSION = Session()


def stored_outcome(out: Path) -> Outcome:
    """The outcome recorded in the summary of the stored run in ``out``."""
    import pyarrow.parquet as pq

    columns = ["run_id", "status", "iterations", "final_error", "message"]
    (row,) = pq.read_table(Path(out) / "summary.parquet", columns=columns).to_pylist()
    return Outcome(
        row["run_id"], row["status"], row["iterations"], row["final_error"], Path(out), row["message"], True
    )


def report(outcome: Outcome) -> None:
    """Record ``outcome`` and log its line (and, in a single run that did not converge, its message)."""
    SESSION.outcomes.append(outcome)
    where = "stored and sound (skipped)" if outcome.skipped else "stored"
    log.info(
        "%s: %s, %d iterations, |0e| = %.2e, %s -> %s",
        outcome.run_id, outcome.status, outcome.iterations, outcome.error, where, outcome.out,
    )  # fmt: skip
    if outcome.status != "converged" and not SESSION.multirun:
        log.info("  %s", outcome.message)


def summary_line(n_runs: int, summary: Path) -> str:
    """The last line of a multirun: its runs, how many were skipped, how they ended, where their table is."""
    done = SESSION.outcomes
    if not done:  # the runs ran in other processes (a cluster launcher): only the count is known here
        return f"slipplan: {n_runs} runs; their summary: {summary}"
    skipped = sum(o.skipped for o in done)
    ends = ", ".join(f"{n} {status}" for status, n in sorted(Counter(o.status for o in done).items()))
    table = "their summary" if n_runs == len(done) else f"the summary of all {n_runs} runs stored there"
    return (
        f"slipplan: {len(done)} runs, {skipped} stored and sound (skipped), {len(done) - skipped} planned"
        f" ({ends}); {table}: {summary}"
    )


def strict_exit() -> None:
    """With ``strict=true``: exit 3 in one line unless every run of the command converged."""
    failed = Counter(o.status for o in SESSION.outcomes if o.status != "converged")
    if SESSION.strict and failed:
        what = ", ".join(f"{status}: {n}" for status, n in sorted(failed.items()))
        total = len(SESSION.outcomes)
        print(f"slipplan: strict: {sum(failed.values())} of {total} runs did not converge ({what})",
              file=sys.stderr)  # fmt: skip
        sys.exit(STRICT_EXIT)


def record_interrupts() -> None:
    """Remember Ctrl-C before raising it: Hydra can turn a KeyboardInterrupt that lands in its compose
    into an error of its own and exit 1, and the command must still end as interrupted."""
    import signal

    def interrupted(signum, frame):
        SESSION.interrupted = True
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupted)


def stop_if_interrupted() -> None:
    """Raise KeyboardInterrupt once Ctrl-C has come. Called before a job starts and before a run is
    stored: an interrupt that compiled code or Hydra turned into a job's error must neither let a
    multirun go on with its next job nor store a run whose planning it cut short."""
    if SESSION.interrupted:
        raise KeyboardInterrupt


def interrupted_exit() -> None:
    """After Ctrl-C: one line and exit 130 (a second Ctrl-C while it prints is ignored)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    stored = len(SESSION.outcomes)
    runs = "run" if stored == 1 else "runs"
    print(f"slipplan: interrupted; the same command resumes ({stored} {runs} stored)", file=sys.stderr)
    sys.exit(INTERRUPTED_EXIT)


class OneLinePerRun(logging.Filter):
    """Passes the command's own lines (not its details) and every warning; drops the iterations."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno >= logging.WARNING:
            return True
        return record.name == log.name and not getattr(record, "detail", False)


def set_console(verbose: bool) -> None:
    """Show every record on the console handlers of the root logger (``verbose``), or one line per run."""
    for handler in logging.getLogger().handlers:
        if not _is_console(handler):
            continue
        for old in [f for f in handler.filters if isinstance(f, OneLinePerRun)]:
            handler.removeFilter(old)
        if not verbose:
            handler.addFilter(OneLinePerRun())


class Kept(logging.Filter):
    """Passes every warning and the records ``keep(record)`` passes."""

    def __init__(self, keep) -> None:
        super().__init__()
        self.keep = keep

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.WARNING or bool(self.keep(record))


def keep_on_console(keep) -> None:
    """Show on the console handlers of the root logger every warning and the records ``keep(record)``
    passes, in place of an earlier such filter (``slipplan-track``'s console)."""
    for handler in logging.getLogger().handlers:
        if _is_console(handler):
            for old in [f for f in handler.filters if isinstance(f, Kept)]:
                handler.removeFilter(old)
            handler.addFilter(Kept(keep))


def _is_console(handler: logging.Handler) -> bool:
    """A stream handler on stdout or stderr, whatever they are (a terminal, a pipe or a file)."""
    if type(handler) is not logging.StreamHandler:  # FileHandler, pytest's capture: not the console
        return False
    return handler.stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__)
