"""``slipplan-figure``: draw figures from stored results, several in one process if joined by ``--then``.

slipplan-figure fig7 --run results/runs/<id> --overlay results/runs/<id0S> --out paper_figures/fig7
slipplan-figure study --summary results/study/summary.parquet --out paper_figures/study_integrals
slipplan-figure obstacles --runs results/runs/<fig3> results/runs/<id> ... --out paper_figures/obstacles
slipplan-figure fig3 --run results/runs/<id> --out paper_figures/fig3
    --then table3 --table results/table3.parquet --out paper_figures/table3

Every figure's options are checked before the first one is drawn; ``--jobs N`` (given once, anywhere)
draws N at a time, in processes forked once the figure code is imported.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

from slipplan.figures.runs import FIGURE_RUNS

THEN = "--then"  # separates the figures of one command line


@dataclass(frozen=True)
class Entry:
    """A figure: the module that draws it (slipplan.figures.<module>), the options it needs, and how the
    module draws it from the parsed arguments."""

    module: str
    needs: tuple[str, ...]
    draw: Callable[[ModuleType, argparse.Namespace], object]


def parquet(path: str):
    import pandas as pd

    return pd.read_parquet(path)


def paper_figure(figure: str) -> Entry:
    """A paper figure of a stored run, with its 0S run overlaid and its optimum where they are given."""
    return Entry("paper", ("run",), lambda m, a: m.draw(figure, a.run, a.overlay, a.out, a.optimum))


def tracking_paths(module: ModuleType, a: argparse.Namespace):
    cases = module.parse_cases(a.case)  # comma-separated
    return module.paths_figure(parquet(a.table), parquet(a.trajectories), cases, a.out)


#: figure name -> what it needs and draws; adding a figure is one entry
FIGURES = {
    **{figure: paper_figure(figure) for figure in FIGURE_RUNS},
    "table3": Entry("table3", ("table",), lambda m, a: m.table3_figure(parquet(a.table), a.out)),
    "robustness": Entry("robustness", ("table",), lambda m, a: m.robustness_figure(parquet(a.table), a.out)),
    "calibration": Entry(
        "calibration", ("table",), lambda m, a: m.calibration_figure(parquet(a.table), a.out)
    ),
    "study": Entry("study", ("summary",), lambda m, a: m.study_figure(parquet(a.summary), a.out)),
    "slip_accrual": Entry("accrual", ("runs",), lambda m, a: m.accrual_figure(a.runs, a.out)),
    "obstacles": Entry("obstacles", ("runs",), lambda m, a: m.obstacles_figure(a.runs, a.out)),
    "tracking": Entry("tracking", ("table",), lambda m, a: m.tracking_figure(parquet(a.table), a.out)),
    "tracking_detail": Entry(
        "tracking", ("table",), lambda m, a: m.tracking_detail_figure(parquet(a.table), a.out)
    ),
    "tracking_paths": Entry("tracking_paths", ("table", "trajectories"), tracking_paths),
    "tracking_trials": Entry("trials", ("table",), lambda m, a: m.trials_figure(parquet(a.table), a.out)),
}


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="slipplan-figure", description=__doc__)
    ap.add_argument("figure", help=", ".join(FIGURES))
    ap.add_argument("--run", help="the run directory the figure shows")
    ap.add_argument("--overlay", help="a 0S run directory drawn dashed")
    ap.add_argument("--optimum", help="the optimal plan's run directory, drawn dotted where it differs")
    ap.add_argument("--summary", help="study summary Parquet (for `study`)")
    ap.add_argument("--table", help="results/table3.parquet, robustness.parquet, calibration.parquet, ...")
    ap.add_argument("--runs", nargs="*", help="run directories (for `slip_accrual`, `obstacles`)")
    ap.add_argument("--trajectories", help="results/tracking/trajectories.parquet (for `tracking_paths`)")
    ap.add_argument(
        "--case",
        help="tracking_paths: <experiment>/<perturbation>, several comma-separated, one row each "
        "(default: 'fig3/mass x1.1,fig3/snow': feedback works, every controller misses)",
    )
    ap.add_argument("--out", required=True, help="output stem; .png and .pdf are written")
    ap.add_argument("--jobs", type=int, default=1, help="draw this many of the figures at a time")
    return ap


def split(argv: list[str]) -> list[list[str]]:
    """The command line of each figure: ``argv`` cut at every ``--then``."""
    figures = [[]]
    for arg in argv:
        if arg == THEN:
            figures.append([])
        else:
            figures[-1].append(arg)
    return figures


def parse(ap: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """One figure's arguments, checked: a known figure, and every option it needs (exit 2 otherwise)."""
    args = ap.parse_args(argv)
    if args.figure not in FIGURES:
        ap.error(f"unknown figure {args.figure!r}; allowed: {', '.join(FIGURES)}")
    missing = [f"--{option}" for option in FIGURES[args.figure].needs if not getattr(args, option)]
    if missing:
        ap.error(f"{args.figure} needs {' and '.join(missing)}")
    return args


def draw(args: argparse.Namespace) -> str:
    """Draw one figure; the line that says what it wrote."""
    entry = FIGURES[args.figure]
    paths = entry.draw(importlib.import_module(f"slipplan.figures.{entry.module}"), args)
    return f"slipplan-figure: {args.figure}: {', '.join(map(str, paths or [args.out]))}"


def main(argv: list[str] | None = None) -> None:
    import sys

    ap = parser()
    figures = [parse(ap, one) for one in split(sys.argv[1:] if argv is None else argv)]
    jobs = max(a.jobs for a in figures)
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    if jobs > 1 and len(figures) > 1:
        lines = in_parallel(figures, jobs)
    else:
        lines = map(draw, figures)
    for line in lines:
        print(line, flush=True)


def in_parallel(figures: list[argparse.Namespace], jobs: int) -> list[str]:
    """Draw ``figures`` in ``jobs`` processes forked once their modules are imported (each imports once)."""
    import multiprocessing

    for module in sorted({FIGURES[a.figure].module for a in figures}):
        importlib.import_module(f"slipplan.figures.{module}")
    importlib.import_module("pandas")
    with multiprocessing.get_context("fork").Pool(min(jobs, len(figures))) as pool:
        return pool.map(draw, figures, chunksize=1)


if __name__ == "__main__":
    main()
