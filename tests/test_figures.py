"""Every figure draws what the stored Parquet results hold, and writes its PNG and PDF."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import slipplan.figures.paper
import slipplan.figures.study
from slipplan.app.store import write_run
from slipplan.figures.paper import FIGURE_RUNS, draw
from slipplan.figures.study import study_figure
from slipplan.planning import plan
from tests.conftest import paper_spec


@pytest.fixture(scope="module")
def stored_run(tmp_path_factory):
    """`slipplan experiment=table3_2a n_output=101`, planned and stored in-process."""
    spec = paper_spec("table3_2a", "n_output=101")
    return write_run(
        spec, plan(spec.problem, spec.options, n_output=spec.n_output), tmp_path_factory.mktemp("runs")
    )


def drawn_figure(monkeypatch, module):
    """Keep the figure ``module`` saves, so a test can read what it plots."""
    kept = []
    save = module.save

    def keep(fig, stem):
        kept.append(fig)
        return save(fig, stem)

    monkeypatch.setattr(module, "save", keep)
    return kept


def lines_data(fig):
    return [(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)) for a in fig.axes
            for line in a.get_lines()]  # fmt: skip


@pytest.mark.parametrize("figure", list(FIGURE_RUNS))
def test_each_paper_figure_plots_the_stored_path_and_torques(stored_run, tmp_path, figure, monkeypatch):
    kept = drawn_figure(monkeypatch, slipplan.figures.paper)
    paths = draw(figure, stored_run, stored_run if FIGURE_RUNS[figure][1] else None, tmp_path / figure)
    assert [Path(p).suffix for p in paths] == [".png", ".pdf"] and all(Path(p).exists() for p in paths)
    tr = pd.read_parquet(stored_run / "trajectory.parquet")
    data = lines_data(kept[0])
    for x, y in ((tr["x"], tr["y"]), (tr["t"], tr["u1"]), (tr["t"], tr["u2"])):
        assert any(np.array_equal(dx, x) and np.array_equal(dy, y) for dx, dy in data)


def test_the_study_figure_plots_the_median_of_each_surface_in_table2_order(stored_run, tmp_path, monkeypatch):
    kept = drawn_figure(monkeypatch, slipplan.figures.study)
    row = pd.read_parquet(stored_run / "summary.parquet")
    rows = []
    for k, surface in enumerate(("snow", "asphalt_dry", "ice")):
        for order in (2, 3):
            energy = [1.0 + k, 3.0 + k]  # two runs per (surface, order): median 2 + k
            rows += [
                row.assign(surface=surface, fourier_order=order, converged=True, energy_int=e) for e in energy
            ]
    summary = pd.concat(rows, ignore_index=True)
    study_figure(summary, tmp_path / "study")
    energy_panel = kept[0].axes[0]
    assert [t.get_text() for t in energy_panel.get_xticklabels()] == ["asphalt_dry", "snow", "ice"]
    for line in energy_panel.get_lines():
        np.testing.assert_array_equal(line.get_ydata(), [3.0, 2.0, 4.0])  # asphalt_dry, snow, ice


def test_the_table3_figure_sets_each_runs_value_beside_the_papers(tmp_path, monkeypatch):
    import slipplan.figures.table3
    from slipplan.analysis.paper import TABLE3
    from slipplan.figures.table3 import table3_figure
    from slipplan.simulation.augmented import INTEGRAL_NAMES

    kept = drawn_figure(monkeypatch, slipplan.figures.table3)
    rows = []
    for name, paper in TABLE3.items():
        ours = {key: 2.0 * value for key, value in zip(INTEGRAL_NAMES, paper, strict=True)}
        rows.append({"experiment": name, "status": "converged", **ours,
                     **{f"{k}_paper": v for k, v in zip(INTEGRAL_NAMES, paper, strict=True)}})  # fmt: skip
    table3_figure(pd.DataFrame(rows), tmp_path / "table3")
    energy = kept[0].axes[0]
    ours, paper = energy.containers
    assert [b.get_height() for b in paper] == [v[0] for v in TABLE3.values()]
    assert [b.get_height() for b in ours] == [2.0 * v[0] for v in TABLE3.values()]
