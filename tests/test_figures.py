"""Every figure draws from stored Parquet results and writes non-empty files."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from slipplan.figures.paper import FIGURE_RUNS, draw
from slipplan.figures.study import study_figure

BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def stored_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("figure_runs")
    res = subprocess.run(
        [str(BIN / "slipplan"), "experiment=table3_2a", "n_output=101", f"output_root={root}"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    (run_dir,) = root.iterdir()
    return run_dir


@pytest.mark.parametrize("figure", list(FIGURE_RUNS))
def test_each_paper_figure_draws_from_a_stored_run(stored_run, tmp_path, figure):
    paths = draw(figure, stored_run, stored_run if FIGURE_RUNS[figure][1] else None, tmp_path / figure)
    assert [Path(p).suffix for p in paths] == [".png", ".pdf"]
    assert all(Path(p).stat().st_size > 5_000 for p in paths)


def test_study_figure_draws_from_a_summary(stored_run, tmp_path):
    row = pd.read_parquet(stored_run / "summary.parquet")
    rows = []
    for surface in ("asphalt_dry", "snow", "ice"):
        for order in (2, 3):
            rows.append(row.assign(surface=surface, fourier_order=order, converged=surface != "ice"))
    paths = study_figure(pd.concat(rows, ignore_index=True), tmp_path / "study")
    assert all(Path(p).stat().st_size > 5_000 for p in paths)
