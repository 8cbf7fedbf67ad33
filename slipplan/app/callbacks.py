"""A Hydra callback: a multirun ends with one ``summary.parquet`` of all its runs in its output root,
and one line: how many runs, how many were stored and sound (skipped), how they ended, where the table is."""

from __future__ import annotations

import sys
from pathlib import Path

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from slipplan.app import console


class MultirunSummary(Callback):
    """After ``slipplan -m ...``: ``<output_root>/summary.parquet``, one row per run of the multirun."""

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        from slipplan.app.aggregate import combine, inputs_provenance
        from slipplan.app.store import write_parquet

        root = Path(config.output_root)
        inputs = sorted(str(p) for p in root.glob("*/summary.parquet"))
        if not inputs:
            return
        frame = combine(inputs).sort_values("run_id", kind="stable", ignore_index=True)
        write_parquet(frame, root / "summary.parquet", inputs_provenance(inputs))
        print(console.summary_line(len(inputs), root / "summary.parquet"), file=sys.stderr)
