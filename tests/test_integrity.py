"""Stored files that verify themselves: each kind of damage is found, and only damaged files are removed."""

import json
import os

import pandas as pd
import pytest

from slipplan.app.aggregate import main as aggregate
from slipplan.app.atomic import write_atomic
from slipplan.app.integrity import damage, read_provenance, remove_damaged
from slipplan.app.resume import clear_stale_locks, outputs_of_missing_inputs, record_owner
from slipplan.app.store import RUN_FILES, stored_run_is_complete, write_run
from slipplan.planning import plan
from tests.conftest import paper_spec


@pytest.fixture
def stored_run(tmp_path):
    spec = paper_spec("fig3", "planner.max_iter=2", "n_output=21")
    return write_run(spec, plan(spec.problem, spec.options, n_output=spec.n_output), tmp_path)


def flip_bit(path, offset):
    data = bytearray(path.read_bytes())
    data[offset] ^= 0x10
    path.write_bytes(bytes(data))


def test_a_run_written_whole_is_sound_and_its_summary_vouches_for_the_other_files(stored_run):
    assert damage(stored_run / "summary.parquet") == "" and stored_run_is_complete(stored_run)
    recorded = read_provenance(stored_run / "summary.parquet")["files"]
    assert sorted(recorded) == sorted(RUN_FILES[:-1])


@pytest.mark.parametrize(
    "harm, expected",
    [
        (lambda run: os.truncate(run / "trajectory.parquet", 3000), "trajectory.parquet differs"),
        (lambda run: (run / "iterations.parquet").unlink(), "iterations.parquet is missing"),
        (lambda run: (run / "config.yaml").write_text("planner: {}\n"), "config.yaml differs"),
        (lambda run: os.truncate(run / "summary.parquet", 3000), "unreadable"),
        (lambda run: (run / "summary.parquet").unlink(), "missing"),
    ],
    ids=["truncated trajectory", "deleted iterations", "edited config", "truncated summary", "no summary"],
)
def test_each_kind_of_damage_to_a_run_is_found_and_named(stored_run, harm, expected):
    harm(stored_run)
    assert expected in damage(stored_run / "summary.parquet")
    assert not stored_run_is_complete(stored_run)


def test_64_overwritten_bytes_inside_the_trajectory_are_found(stored_run):
    path = stored_run / "trajectory.parquet"
    data = bytearray(path.read_bytes())
    data[1000:1064] = b"\xff" * 64
    path.write_bytes(bytes(data))
    assert "trajectory.parquet differs" in damage(stored_run / "summary.parquet")


def test_a_flipped_bit_anywhere_in_the_summary_is_found_or_changes_nothing_it_reads_back(stored_run):
    """The case behind this: one flipped exponent bit turned energy_int 1.02 into 1.6e-05 unnoticed."""
    path = stored_run / "summary.parquet"
    original, before = path.read_bytes(), repr(pd.read_parquet(path).to_dict("records"))
    found = 0
    step = max(1, len(original) // 200)
    for offset in range(0, len(original), step):
        flip_bit(path, offset)
        if damage(path):
            found += 1
        else:
            assert repr(pd.read_parquet(path).to_dict("records")) == before, offset
        path.write_bytes(original)
    assert found > 0.5 * len(original) / step


def test_remove_damaged_deletes_exactly_the_damaged_files(tmp_path):
    runs = []
    for name in ("fig3", "fig4"):
        spec = paper_spec(name, "planner.max_iter=1", "n_output=11")
        runs.append(write_run(spec, plan(spec.problem, spec.options, n_output=11), tmp_path))
    os.truncate(runs[0] / "trajectory.parquet", 100)
    removed = remove_damaged([r / "summary.parquet" for r in runs] + [tmp_path / "absent.parquet"])
    assert [p for p, _ in removed] == [runs[0] / "summary.parquet"]
    assert (runs[1] / "summary.parquet").exists() and not (runs[0] / "summary.parquet").exists()


def test_table3_parquet_is_written_last_and_vouches_for_its_csv_and_markdown(tmp_path, stored_run):
    summary = tmp_path / "summary.parquet"
    aggregate(["summary", "--out", str(summary), str(stored_run / "summary.parquet")])
    aggregate(["table3", "--summary", str(summary), "--out-prefix", str(tmp_path / "table3")])
    assert damage(tmp_path / "table3.parquet") == ""
    (tmp_path / "table3.md").write_text("edited by hand\n")
    assert "table3.md differs" in damage(tmp_path / "table3.parquet")


def test_an_interrupted_atomic_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")

    def dies(tmp):
        open(tmp, "w").write("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, dies)
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_a_lock_left_by_a_workflow_that_no_longer_runs_is_removed(tmp_path):
    locks = tmp_path / ".snakemake" / "locks"
    locks.mkdir(parents=True)
    (locks / "0.input.lock").write_text("x")
    owner = {"host": os.uname().nodename, "pid": 2**22 + 12345, "start": "0"}  # no such process
    (tmp_path / ".snakemake" / "slipplan-owner.json").write_text(json.dumps(owner))
    assert clear_stale_locks(tmp_path) == [locks / "0.input.lock"] and not any(locks.iterdir())


def test_a_lock_held_by_a_live_workflow_is_kept(tmp_path):
    locks = tmp_path / ".snakemake" / "locks"
    locks.mkdir(parents=True)
    (locks / "0.output.lock").write_text("x")
    record_owner(tmp_path / ".snakemake")  # this process: alive
    assert clear_stale_locks(tmp_path) == [] and (locks / "0.output.lock").exists()


def test_the_outputs_that_depend_on_a_missing_file_are_deleted_down_the_whole_chain(tmp_path):
    """Snakemake does not rerun a target whose intermediate input went missing; deleting the target does."""
    a, b, c, d = (tmp_path / n for n in "abcd")
    for p in (b, c, d):
        p.write_text("x")
    edges = [([str(b)], [str(a)]), ([str(c)], [str(b)]), ([str(d)], [])]  # a -> b -> c; d independent
    removed = outputs_of_missing_inputs(edges, produced=lambda path: path in {str(a), str(b)})
    assert removed == [b, c] and d.exists()
