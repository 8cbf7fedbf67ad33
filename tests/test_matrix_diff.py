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


def test_the_diff_counts_farther_and_closer_plannable_cells_and_the_guarded_share(
    tmp_path, capsys, monkeypatch
):
    table([0.001, 0.010, 0.030, 5.0], [0.0] * 4).to_parquet(tmp_path / "off.parquet")
    table([0.001, 0.015, 0.010, 4.0], [0.0, 0.1, 0.2, 0.5]).to_parquet(tmp_path / "on.parquet")
    spec = importlib.util.spec_from_file_location("matrix_diff", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    paths = [str(tmp_path / "off.parquet"), str(tmp_path / "on.parquet")]
    monkeypatch.setattr(sys, "argv", ["matrix_diff.py", *paths])
    module.main()
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (
        "tvlqr: 3 plannable cells, 1 more than 1 mm farther (at most 0.005 m), 1 closer; within 2 cm 2 -> 3"
    )
    assert out[1] == "guarded_share, all cells: {'tvlqr': '20 %'}"
    assert out[2] == "guarded_share, plannable cells: {'tvlqr': '10 %'}"
