"""The tracking matrix stored by chunk (slipplan.app.track_matrix): which (plan, cell) pairs a chunk
drives, and rows that do not depend on the number of chunks."""

import dataclasses

import pandas as pd
import pytest

from slipplan.analysis.mismatch_matrix import mismatches, noise_options
from slipplan.analysis.tracking import track_plan
from slipplan.app.track_matrix import chunk_cells, plan_cells, track_block, track_spec
from slipplan.app.workflow import sweep_index
from slipplan.app.workflow_config import TRACKING_CHUNKS
from slipplan.planning.planner import plan
from tests.conftest import paper_spec

WALL = ["step_wall_median_ms", "step_wall_p95_ms", "step_wall_max_ms"]


@pytest.fixture(scope="module")
def small():
    """Two plans on different surfaces (fig3 on dry asphalt, fig6 on snow) and a five-cell matrix:
    fig3 nominal, on snow and with mass x1.1; fig6 nominal and with mass x1.1 (snow is its own)."""
    spec, matrix = track_spec([])
    axes = dict(surfaces=("snow",), mass_factor=(1.1,), lateral_attenuation=(), c1_factor=())
    matrix = dataclasses.replace(
        matrix, controllers=("open_loop", "tvlqr"), seeds=(), contact_speed_eps=(), **axes
    )
    plans = []
    for name in ("fig3", "fig6"):
        run = paper_spec(name, "planner.stop_rule=first")
        summary = {"run_id": name, "experiment": name, "surface": run.problem.model.surface.name,
                   "final_error": 0.0}  # fmt: skip
        plans.append((run, plan(run.problem, run.options, n_output=0).lam, summary))
    return plans, matrix, spec.options, spec.settings_of(matrix.controllers)


def values(rows) -> pd.DataFrame:
    return pd.DataFrame(rows).drop(columns=WALL).sort_values("run_id", ignore_index=True)


def test_the_matrix_rows_do_not_depend_on_the_number_of_chunks(small):
    plans, matrix, options, settings = small
    surfaces = [stored[2]["surface"] for stored in plans]

    def chunk_rows(chunk, chunks):
        block = chunk_cells(surfaces, matrix, options, chunk, chunks)
        return track_block(plans, block, matrix, options, settings)

    whole, whole_frames = chunk_rows(0, 1)
    assert len(whole) == 5 * 2
    rows, frames = [], []
    for chunk in range(3):  # blocks of 1, 2 and 2 cells: the last straddles the two plans
        r, f = chunk_rows(chunk, 3)
        rows += r
        frames += f
    pd.testing.assert_frame_equal(values(rows), values(whole))
    pd.testing.assert_frame_equal(
        pd.concat(frames, ignore_index=True), pd.concat(whole_frames, ignore_index=True)
    )
    before = [row for stored in plans for row in track_plan(*stored, matrix, options, settings)[0]]
    pd.testing.assert_frame_equal(values(whole), values(before))  # the rows of a plan driven whole


def test_a_chunk_is_a_contiguous_block_of_the_plan_cell_list_and_builds_at_most_two_references():
    spec, matrix = track_spec([])
    surfaces = sorted((r["run_id"], r["config"]["surface"]["name"]) for r in sweep_index("paper"))
    surfaces = [s for _, s in surfaces]
    pairs = [(i, cell) for i, s in enumerate(surfaces) for cell in plan_cells(matrix, spec.options, s)]
    assert len(pairs) == 12 * 16 * 3  # docs/tracking.md: 12 plans x 16 mismatches x (no noise, 2 seeds)
    chunks = [chunk_cells(surfaces, matrix, spec.options, k, TRACKING_CHUNKS) for k in range(TRACKING_CHUNKS)]
    assert [(i, c) for chunk in chunks for i, cells in chunk for c in cells] == pairs
    assert all(1 <= len(chunk) <= 2 for chunk in chunks)
    sizes = [sum(len(cells) for _, cells in chunk) for chunk in chunks]
    assert max(sizes) - min(sizes) <= 1


def test_the_cells_of_a_plan_are_the_ones_track_plan_drives():
    spec, matrix = track_spec([])
    expected = [(m, o) for m in mismatches(matrix, "snow") for o in noise_options(matrix, spec.options)]
    assert plan_cells(matrix, spec.options, "snow") == expected
