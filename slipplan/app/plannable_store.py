"""The plannability runs of the tracking matrix on disk: ``<root>/<key>.json``, one per robust run.

:class:`slipplan.analysis.plannable.Memo` asks a store for a run's outcome by its key (a hash of the
numbers that decide it) before it plans.  :class:`DiskStore` keeps each outcome in its own JSON
file, written atomically (:mod:`slipplan.app.atomic`), so that the matrix's chunks, which run in
parallel processes, share the runs, and an interrupted workflow keeps those that ended.  A file
that cannot be read or is not an outcome (truncated, edited by hand) counts as missing: its run is
planned again and the file rewritten.  Two chunks that miss the same key at once both plan it and
write the same numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from slipplan.analysis.plannable import FIELDS
from slipplan.app.atomic import write_atomic

#: Where ``slipplan-track`` keeps the runs (the ``plannable_cache`` key of conf/track.yaml).
PLANNABLE_DIR = Path("results/tracking/plannable")


class DiskStore:
    """``get(key)`` / ``put(key, outcome)`` on ``root/<key>.json``."""

    def __init__(self, root):
        self.root = Path(root)

    def path(self, key: str) -> Path:
        return self.root / f"{key}.json"

    def get(self, key: str) -> dict | None:
        try:
            outcome = json.loads(self.path(key).read_text())
        except (OSError, ValueError):
            return None
        if not isinstance(outcome, dict) or any(f not in outcome for f in FIELDS):
            return None
        return {k: _number(v) for k, v in outcome.items()}

    def put(self, key: str, outcome: dict) -> None:
        text = json.dumps({k: _json(v) for k, v in outcome.items()}, indent=1)
        write_atomic(self.path(key), lambda tmp: Path(tmp).write_text(text))


def _json(value):
    """NaN as null (JSON has no NaN)."""
    return None if isinstance(value, float) and math.isnan(value) else value


def _number(value):
    return math.nan if value is None else value
