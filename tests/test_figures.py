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


def legends(fig):
    return list(fig.legends) + [a.get_legend() for a in fig.axes if a.get_legend() is not None]


def overlap_px(a, b) -> float:
    """The area [px^2] two window extents share (0 if they only touch or are apart)."""
    width = min(a.x1, b.x1) - max(a.x0, b.x0)
    height = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(width, 0.0) * max(height, 0.0)


def assert_no_legend_covers_an_axes(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # the saved figure is closed: draw it again, off screen
    canvas.draw()
    renderer = canvas.get_renderer()
    assert legends(fig), "the figure has a legend"
    for legend in legends(fig):
        box = legend.get_window_extent(renderer)
        for axes in fig.axes:
            assert overlap_px(box, axes.get_window_extent(renderer)) < 1.0, axes.get_title(loc="left")


def shown_texts(fig):
    import matplotlib.text

    return [t for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text().strip()]


def outside_math(text: str) -> str:
    """``text`` without its mathtext ($...$) parts."""
    return "".join(text.split("$")[::2])


@pytest.mark.parametrize("figure", list(FIGURE_RUNS))
def test_no_legend_of_a_paper_figure_covers_any_axes(stored_run, tmp_path, figure, monkeypatch):
    kept = drawn_figure(monkeypatch, slipplan.figures.paper)
    draw(figure, stored_run, stored_run if FIGURE_RUNS[figure][1] else None, tmp_path / figure)
    assert_no_legend_covers_an_axes(kept[0])


ASCII_LABELS = ("theta", "s_L", "s_S", "dx/dt", "wheel 1 ", "wheel 2")


@pytest.mark.parametrize("figure", ["fig6", "fig7", "fig10"])
def test_paper_figure_labels_are_mathtext_and_at_least_8_pt(stored_run, tmp_path, figure, monkeypatch):
    kept = drawn_figure(monkeypatch, slipplan.figures.paper)
    draw(figure, stored_run, stored_run if FIGURE_RUNS[figure][1] else None, tmp_path / figure)
    for text in shown_texts(kept[0]):
        plain = outside_math(text.get_text())
        assert not any(ascii in plain for ascii in ASCII_LABELS), plain
        assert text.get_fontsize() >= 8, text.get_text()


def test_fig6_explains_its_mode_labels_braking_driving_and_the_wheel_order(stored_run, tmp_path, monkeypatch):
    kept = drawn_figure(monkeypatch, slipplan.figures.paper)
    draw("fig6", stored_run, None, tmp_path / "fig6")
    entries = [t.get_text() for legend in legends(kept[0]) for t in legend.get_texts()]
    assert any("b = braking" in e and "d = driving" in e and "(right, left)" in e for e in entries)


def table3_rows():
    from slipplan.analysis.paper import TABLE3
    from slipplan.simulation.augmented import INTEGRAL_NAMES

    return pd.DataFrame(
        [{"experiment": name, "status": "converged", **dict(zip(INTEGRAL_NAMES, paper, strict=True)),
          **{f"{k}_paper": v for k, v in zip(INTEGRAL_NAMES, paper, strict=True)}}
         for name, paper in TABLE3.items()]
    )  # fmt: skip


def test_the_table3_figure_has_no_minor_tick_labels_and_mathtext_titles(tmp_path, monkeypatch):
    from matplotlib.ticker import NullFormatter

    import slipplan.figures.table3

    kept = drawn_figure(monkeypatch, slipplan.figures.table3)
    slipplan.figures.table3.table3_figure(table3_rows(), tmp_path / "table3")
    for axes in kept[0].axes:
        assert isinstance(axes.yaxis.get_minor_formatter(), NullFormatter)
        assert axes.get_title(loc="left").startswith("$")
    assert_no_legend_covers_an_axes(kept[0])


def test_the_robustness_cells_hold_at_most_four_characters_at_8_pt_or_more(tmp_path, monkeypatch):
    import slipplan.figures.robustness
    from slipplan.analysis.robustness import PERTURBATIONS

    kept = drawn_figure(monkeypatch, slipplan.figures.robustness)
    rows = [{"plan_experiment": plan, "plan_surface": "snow", "perturbation": p, "executed_surface": surface,
             "position_error": 10.0 ** -k}
            for plan in ("fig3", "fig6") for k, (p, surface) in enumerate(
                [("none", "snow"), ("none", "ice"), *((p, "snow") for p in PERTURBATIONS)])]  # fmt: skip
    slipplan.figures.robustness.robustness_figure(pd.DataFrame(rows), tmp_path / "robustness")
    cells = [t for a in kept[0].axes for t in a.texts]
    assert len(cells) == 2 * (2 + len(PERTURBATIONS))
    assert all(len(t.get_text()) <= 4 and t.get_fontsize() >= 8 for t in cells)


CONTROLLERS_SHOWN = ("open_loop", "tvlqr")
MISMATCHES = ("none", "snow", "ice", "mass x1.1", "c1 x0.9")


def tracking_table() -> pd.DataFrame:
    """Two plans x MISMATCHES x two controllers, every cell driven; fig3 on ice is not plannable."""
    rows = []
    for name in ("fig3", "fig4"):
        for k, perturbation in enumerate(MISMATCHES):
            for c, controller in enumerate(CONTROLLERS_SHOWN):
                out = name == "fig3" and perturbation == "ice"
                rows.append({"plan_run_id": name, "plan_experiment": name, "plan_surface": "asphalt_dry",
                             "perturbation": perturbation, "controller": controller, "noisy": False,
                             "status": "completed", "sample_period": 0.05, "plannable": not out,
                             "run_id": f"{name}-{perturbation}-{controller}",
                             "position_error": 3.0 if out else 10.0 ** -(k + 3 * c)})  # fmt: skip
    return pd.DataFrame(rows)


def test_the_tracking_overview_writes_one_number_per_cell_over_the_plannable_cells(tmp_path, monkeypatch):
    import slipplan.figures.tracking as tracking

    kept = drawn_figure(monkeypatch, tracking)
    table = tracking_table()
    median, maximum = tracking.overview_grids(table)
    assert list(median.columns) == ["none", "other surface", "mass", "c1"]
    assert median.loc["tvlqr", "other surface"] == np.median([1e-4, 1e-4, 1e-5])  # fig3 on ice: not plannable
    assert maximum.loc["open_loop", "other surface"] == 1e-1
    tracking.tracking_figure(table, tmp_path / "tracking")
    for axes in kept[0].axes[:2]:
        assert len(axes.texts) == len(CONTROLLERS_SHOWN) * 4
    words = " ".join(t.get_text() for t in shown_texts(kept[0])).split()
    assert "1 of 10 (plan, mismatch) cells are not plannable" in " ".join(words)
    assert_no_legend_covers_an_axes(kept[0]) if legends(kept[0]) else None


def test_the_tracking_detail_shows_every_cell_and_frames_the_plannable_ones(tmp_path, monkeypatch):
    import slipplan.figures.tracking as tracking

    kept = drawn_figure(monkeypatch, tracking)
    tracking.tracking_detail_figure(tracking_table(), tmp_path / "tracking_detail")
    for axes in kept[0].axes[:2]:
        assert len(axes.texts) == 2 * len(MISMATCHES)  # every cell driven, out of reach too
        frames = [p for p in axes.patches if not p.get_fill() and p.get_linewidth() > 0]
        assert len(frames) == 2 * len(MISMATCHES) - 1 and not [p for p in axes.patches if p.get_hatch()]
    entries = [t.get_text() for legend in legends(kept[0]) for t in legend.get_texts()]
    assert tracking.PLANNABLE_FRAME in entries and "robust planner" in tracking.PLANNABLE_FRAME
    assert_no_legend_covers_an_axes(kept[0])


def test_tracking_paths_draws_one_titled_row_per_comma_separated_case_and_names_wheels_right_left(
    tmp_path, monkeypatch
):
    import slipplan.figures.tracking_paths as paths
    from slipplan.figures import cli

    assert paths.parse_cases("fig3/mass x1.1, fig4/snow") == [("fig3", "mass x1.1"), ("fig4", "snow")]
    assert paths.parse_cases(None) == [tuple(c.split("/")) for c in paths.DEFAULT_CASES]
    table = tracking_table()
    t = np.linspace(0.0, 1.0, 5)
    trajectories = pd.concat([pd.DataFrame({"run_id": r, "t": t, "x": t, "y": t * e, "x_ref": t, "y_ref": t,
                                            "u1": t, "u2": -t}) for r, e in zip(table["run_id"],
                                            table["position_error"].fillna(1), strict=True)])  # fmt: skip
    kept = drawn_figure(monkeypatch, paths)
    argv = ["tracking_paths", "--table", "x", "--trajectories", "y", "--out", str(tmp_path / "paths")]
    args = cli.parse(cli.parser(), [*argv, "--case", "fig3/mass x1.1,fig3/ice"])
    paths.paths_figure(table, trajectories, paths.parse_cases(args.case), args.out)
    fig = kept[0]
    assert len(fig.axes) == 10  # per case: paths, distance, two torques, the identified peak friction
    texts = [t.get_text() for t in shown_texts(fig)]
    assert any("identified peak friction" in t for t in texts)
    assert any("mass x1.1: feedback corrects the mismatch" in t for t in texts)
    assert any("ice: target out of reach on the true model (not plannable)" in t for t in texts)
    assert any("right wheel" in t for t in texts) and any("left wheel" in t for t in texts)
    assert not any("wheel 1" in t or "wheel 2" in t for t in texts)
    assert_no_legend_covers_an_axes(fig)


def test_tracking_trials_draws_the_largest_error_per_trial_and_true_surface(tmp_path, monkeypatch):
    import slipplan.figures.trials as trials

    rows = [
        dict(
            controller="learning",
            truth_surface=s,
            trial=n,
            noisy=False,
            plannable=True,
            position_error=e / n**3,
        )
        for s, e in (("snow", 0.02), ("ice", 0.01))
        for n in (1, 2, 3)
    ]
    rows += [dict(controller="open_loop", truth_surface="snow", trial=1, noisy=False, plannable=True,
                  position_error=0.5)]  # fmt: skip
    errors = trials.trial_errors(pd.DataFrame(rows))
    assert set(errors["controller"]) == {"learning"}  # one trial only: not drawn
    assert (
        errors[(errors["truth_surface"] == "snow") & (errors["trial"] == 3)]["position_error"].item()
        == 0.02 / 27
    )
    kept = drawn_figure(monkeypatch, trials)
    trials.trials_figure(pd.DataFrame(rows), tmp_path / "trials")
    ax = kept[0].axes[0]
    assert len([line for line in ax.get_lines() if line.get_label() in ("snow", "ice")]) == 2
    assert_no_legend_covers_an_axes(kept[0])
