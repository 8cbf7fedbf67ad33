"""docs/data.md lists every column of every stored table: compared with the files a run writes."""

import re
from pathlib import Path

import pandas as pd
import pytest

from slipplan.analysis.paper import TABLE3
from slipplan.analysis.table3 import comparison
from slipplan.analysis.tracking import track_plan
from slipplan.app.aggregate import robustness_table
from slipplan.app.store import provenance, write_chunk, write_run
from slipplan.app.tracking_store import load_plan, write_tracking
from slipplan.planning import plan
from slipplan.tracking.controllers.open_loop import Settings as OpenLoopSettings
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.truth import Mismatch
from tests.conftest import paper_spec

DOC = Path(__file__).resolve().parents[1] / "docs" / "data.md"


def documented() -> dict[str, list[str]]:
    """{table file name: its columns, in the order docs/data.md lists them}."""
    tables, current = {}, None
    for line in DOC.read_text().splitlines():
        heading = re.match(r"^## `(?:results/)?([\w.]+)`", line)
        if heading:
            current = tables.setdefault(heading.group(1), [])
        elif current is not None and line.startswith("| `"):
            current += re.findall(r"`(\w+)`", line.split("|")[1])
    return tables


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    root = tmp_path_factory.mktemp("schema")
    spec = paper_spec("table3_2b", "planner.max_iter=3", "n_output=11")
    result = plan(spec.problem, spec.options, n_output=spec.n_output)
    run_dir = write_run(spec, result, root / "runs")
    chunk = write_chunk([(spec, result)], root / "chunk", provenance({}))
    tables = {name: pd.read_parquet(run_dir / name) for name in ("trajectory.parquet", "iterations.parquet")}
    tables["summary.parquet"] = pd.read_parquet(run_dir / "summary.parquet")
    tables["configs.parquet"] = pd.read_parquet(chunk / "configs.parquet")
    tables["robustness.parquet"] = robustness_table([str(run_dir)])
    tables["table3.parquet"] = table3_of(tables["summary.parquet"].iloc[0])
    cells = [(Mismatch(mass_factor=1.1), TrackingOptions())]
    rows, frames = track_plan(
        *load_plan(run_dir), None, TrackingOptions(), {"open_loop": OpenLoopSettings()}, cells=cells
    )
    write_tracking(rows, frames, root / "tracking", provenance({}))
    tables["tracking.parquet"] = pd.read_parquet(root / "tracking" / "tracking.parquet")
    tables["trajectories.parquet"] = pd.read_parquet(root / "tracking" / "trajectories.parquet")
    return tables


def table3_of(row: pd.Series) -> pd.DataFrame:
    """Table 3's comparison of a summary with every Table 3 run and its stop-rule and optimal twins."""
    rows = []
    for name in TABLE3:
        objective = "none" if name.count("_") == 1 else name.rsplit("_", 1)[1]
        for method, rule in (("ecsa", "first"), ("ecsa", "secondary"), ("optimal", "first")):
            rows.append(row.to_dict() | {"experiment": name, "objective": objective, "method": method,
                                         "stop_rule": rule})  # fmt: skip
    summary = pd.DataFrame(rows)
    primary = summary[(summary["method"] == "ecsa") & (summary["stop_rule"] == "first")]
    return comparison(primary, summary.drop(primary.index))


def test_every_stored_table_is_documented():
    assert set(documented()) == {
        "trajectory.parquet", "iterations.parquet", "summary.parquet", "configs.parquet",
        "table3.parquet", "robustness.parquet", "tracking.parquet", "trajectories.parquet",
    }  # fmt: skip


@pytest.mark.parametrize("name", sorted(documented()))
def test_the_documented_columns_are_exactly_the_written_ones(written, name):
    assert sorted(documented()[name]) == sorted(written[name].columns)
