"""``slipplan-figure``: draw a figure from stored results.

slipplan-figure fig7 --run results/runs/<id> --overlay results/runs/<id0S> --out paper_figures/fig7
slipplan-figure study --summary results/study/summary.parquet --out paper_figures/study_integrals
"""

from __future__ import annotations

import argparse


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="slipplan-figure", description=__doc__)
    ap.add_argument(
        "figure",
        help="fig3 ... fig10, table3, study, robustness, calibration, slip_accrual, tracking, tracking_paths",
    )
    ap.add_argument("--run", help="the run directory the figure shows")
    ap.add_argument("--overlay", help="a 0S run directory drawn dashed")
    ap.add_argument("--optimum", help="the optimal plan's run directory, drawn dotted where it differs")
    ap.add_argument("--summary", help="study summary Parquet (for `study`)")
    ap.add_argument("--table", help="results/table3.parquet, robustness.parquet or calibration.parquet")
    ap.add_argument("--runs", nargs="*", help="run directories (for `slip_accrual`)")
    ap.add_argument("--trajectories", help="results/tracking/trajectories.parquet (for `tracking_paths`)")
    ap.add_argument("--case", default="fig3/snow", help="tracking_paths: <experiment>/<perturbation>")
    ap.add_argument("--out", required=True, help="output stem; .png and .pdf are written")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    if args.figure == "table3":
        import pandas as pd

        from slipplan.figures.table3 import table3_figure

        table3_figure(pd.read_parquet(args.table), args.out)
    elif args.figure == "calibration":
        import pandas as pd

        from slipplan.figures.calibration import calibration_figure

        calibration_figure(pd.read_parquet(args.table), args.out)
    elif args.figure == "slip_accrual":
        from slipplan.figures.accrual import accrual_figure

        accrual_figure(args.runs, args.out)
    elif args.figure == "robustness":
        import pandas as pd

        from slipplan.figures.robustness import robustness_figure

        robustness_figure(pd.read_parquet(args.table), args.out)
    elif args.figure in ("tracking", "tracking_paths"):
        import pandas as pd

        from slipplan.figures.tracking import paths_figure, tracking_figure

        table = pd.read_parquet(args.table)
        if args.figure == "tracking":
            tracking_figure(table, args.out)
        else:
            experiment, _, perturbation = args.case.partition("/")
            paths_figure(table, pd.read_parquet(args.trajectories), experiment, perturbation, args.out)
    elif args.figure == "study":
        import pandas as pd

        from slipplan.figures.study import study_figure

        study_figure(pd.read_parquet(args.summary), args.out)
    else:
        from slipplan.figures.paper import FIGURE_RUNS, draw

        if args.figure not in FIGURE_RUNS:
            ap.error(f"unknown figure {args.figure!r}; allowed: {', '.join(FIGURE_RUNS)}, study")
        if not args.run:
            ap.error("--run is required for a paper figure")
        draw(args.figure, args.run, args.overlay, args.out, args.optimum)


if __name__ == "__main__":
    main()
