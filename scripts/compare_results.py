"""Compare two result trees value for value: ``python scripts/compare_results.py OLD NEW``.

Compares results/summary.parquet, results/table3.md (without its wall-time column),
results/robustness.parquet, results/study/summary.parquet and the summary of every run directory
under results/runs/ of two checkouts, row by row
(matched by run_id, or by plan and perturbation), every column except the wall times and the
provenance; prints one line per file and exits 1 if any differs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

WALL = {"wall_s", "max_simulation_s"}  # machine-speed columns
KEYS = {
    "summary.parquet": ["run_id"],
    "study/summary.parquet": ["run_id"],
    "robustness.parquet": ["plan_run_id", "executed_surface", "perturbation"],
}


def differences(old: pd.DataFrame, new: pd.DataFrame, keys: list[str]) -> list[str]:
    """Each (row, column) whose values differ, as text; [] if the frames are equal value for value."""
    if sorted(old.columns) != sorted(new.columns):
        return [f"columns differ: {sorted(set(old.columns) ^ set(new.columns))}"]
    old, new = old.set_index(keys).sort_index(), new.set_index(keys).sort_index()
    if not old.index.equals(new.index):
        return [f"rows differ: {len(old.index.symmetric_difference(new.index))} keys"]
    found = []
    for col in (c for c in old.columns if c not in WALL):
        for key, a, b in zip(old.index, old[col], new[col], strict=True):
            if not same(a, b):
                found.append(f"{key} {col}: {a!r} != {b!r}")
    return found


def same(a, b) -> bool:
    if isinstance(a, (list, np.ndarray)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return a == b


def table3_without_wall(path: Path) -> list[str]:
    """The lines of table3.md with the first table's wall-time column (its 6th) left out."""
    lines = path.read_text().splitlines()
    wall = lines[0].split("|").index(" wall [s] ")
    first_table = lines[: lines.index("")] if "" in lines else lines
    out = []
    for line in first_table:
        cells = line.split("|")
        del cells[wall]
        out.append("|".join(cells))
    return out + lines[len(first_table) :]


def every_run(results: Path) -> pd.DataFrame:
    """The summaries of every run directory under results/runs (the paper's, stop rules, optimum, study)."""
    return pd.concat([pd.read_parquet(p) for p in sorted(results.glob("runs/*/summary.parquet"))])


def main(old_root: str, new_root: str) -> int:
    old, new, bad = Path(old_root) / "results", Path(new_root) / "results", 0
    for name, keys in {**KEYS, "runs/*/summary.parquet": ["run_id"]}.items():
        if "*" in name:
            a, b = every_run(old), every_run(new)
        elif not (old / name).exists() or not (new / name).exists():
            print(f"{name}: missing in {'old' if not (old / name).exists() else 'new'}")
            bad += 1
            continue
        else:
            a, b = pd.read_parquet(old / name), pd.read_parquet(new / name)
        found = differences(a, b, keys)
        print(
            f"{name}: {len(a)} rows, {'equal value for value' if not found else f'{len(found)} differences'}"
        )
        for line in found[:20]:
            print("   ", line)
        bad += bool(found)
    a, b = table3_without_wall(old / "table3.md"), table3_without_wall(new / "table3.md")
    print(f"table3.md (wall column aside): {'equal' if a == b else 'differs'}")
    for x, y in zip(a, b, strict=False):
        if x != y:
            print("    old:", x, "\n    new:", y)
    return 1 if bad or a != b else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
