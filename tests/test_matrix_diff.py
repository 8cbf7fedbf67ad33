"""scripts/matrix_diff.py: two matrices side by side, counted per controller."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pandas as pd

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "matrix_diff.py"


def table(errors: list[float], guarded: list[float]) -> pd.DataFrame:
    n = len(errors)
    return pd.DataFrame(
        {
            "plan_experiment": ["fig3"] * n,
            "perturbation": [f"cell {i}" for i in range(n)],
            "noisy": [False] * n,
            "seed": [-1] * n,
            "controller": ["tvlqr"] * n,
            "trial": [1] * n,
            "plannable": [True] * (n - 1) + [False],
            "position_error": errors,
            "guarded_share": guarded,
        }
    )


def diff(tmp_path, capsys, monkeypatch, before, after, *flags) -> list[str]:
    before.to_parquet(tmp_path / "off.parquet")
    after.to_parquet(tmp_path / "on.parquet")
    spec = importlib.util.spec_from_file_location("matrix_diff", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    paths = [str(tmp_path / "off.parquet"), str(tmp_path / "on.parquet")]
    monkeypatch.setattr(sys, "argv", ["matrix_diff.py", *paths, *flags])
    module.main()
    return capsys.readouterr().out.splitlines()


def test_the_diff_counts_farther_and_closer_plannable_cells_and_the_guarded_share(
    tmp_path, capsys, monkeypatch
):
    before = table([0.001, 0.010, 0.030, 5.0], [0.0] * 4)
    out = diff(tmp_path, capsys, monkeypatch, before, table([0.001, 0.015, 0.010, 4.0], [0.0, 0.1, 0.2, 0.5]))
    assert out[0] == (
        "tvlqr: 3 plannable cells, 1 more than 1 mm farther (at most 0.005 m), 1 closer (at most 0.02 m); "
        "within 2 cm 2 -> 3"
    )
    assert out[1] == "guarded_share, all cells: {'tvlqr': '20 %'}"
    assert out[2] == "guarded_share, plannable cells: {'tvlqr': '10 %'}"


def test_the_diff_of_every_trial_pairs_each_trial_with_the_same_one(tmp_path, capsys, monkeypatch):
    """Trial 2 of a cell against trial 2 of the same cell: only with --all-trials, counted as loops."""
    first, second = table([0.01, 0.01], [0.0] * 2), table([0.05, 0.05], [0.0] * 2).assign(trial=2)
    later = table([0.01, 0.01], [0.0] * 2), table([0.03, 0.05], [0.0] * 2).assign(trial=2)
    before, after = pd.concat([first, second]), pd.concat(later)
    first_only = diff(tmp_path, capsys, monkeypatch, before, after)
    assert first_only[0].startswith(
        "tvlqr: 1 plannable cells, 0 more than 1 mm farther (at most 0 m), 0 closer"
    )
    out = diff(tmp_path, capsys, monkeypatch, before, after, "--all-trials")
    assert out[0] == (
        "tvlqr: 2 plannable loops, 0 more than 1 mm farther (at most 0 m), 1 closer (at most 0.02 m); "
        "within 2 cm 1 -> 1"
    )
