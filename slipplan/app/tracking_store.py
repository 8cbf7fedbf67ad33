"""The stored plans that ``slipplan-track`` drives, and the tables it writes (TRACKING_FILES).

A plan is a stored run directory (:mod:`slipplan.app.store`): its config.yaml and summary.parquet.
:func:`find_plan` turns the ``plan`` key into one (an experiment's name into the paper's run under
:data:`RUNS`), :func:`load_plan` reads it or names what is wrong under the key ``plan``, and
:func:`write_tracking` stores the closed loops.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import yaml
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.compose import CONF_DIR, experiment_spec
from slipplan.app.config import ConfigError, to_run_spec
from slipplan.app.errors import did_you_mean
from slipplan.app.integrity import damage
from slipplan.app.store import TRACKING_FILES, write_parquet
from slipplan.validation import require

#: Where the workflow stores the runs (relative to the working directory): the paper's twelve,
#: Table 3's other stop rule and its optimum.
RUNS = Path("results/runs")

#: The tracking table's text columns.
STRINGS = (
    "run_id",
    "plan_run_id",
    "plan_experiment",
    "plan_surface",
    "perturbation",
    "plant",
    "truth_surface",
    "controller",
    "status",
    "hold",
    "message",
)
#: What reading a stored run can raise when its files are not what a run writes.
UNREADABLE = (OSError, ValueError, KeyError, IndexError, TypeError, AttributeError)
UNREADABLE += (OmegaConfBaseException, yaml.YAMLError, pa.ArrowException)


def experiments() -> list[str]:
    """The presets of conf/experiment/."""
    return sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))


@functools.cache
def paper_run_id(name: str) -> str:
    """The run_id of experiment ``name``'s own config: the paper's run (conf/ does not change while a
    process runs)."""
    return experiment_spec(name).run_id


def find_plan(value, runs: Path = RUNS) -> Path:
    """The run directory of the ``plan`` key: the paper's run of an experiment (its own config's
    run_id under ``runs``), or a path; :class:`ConfigError` if there is none."""
    text = "" if value is None else str(value)
    require(
        text not in ("", "???"),
        "plan",
        "give a stored run directory (plan=results/runs/<run_id>) or an experiment (plan=fig3)",
    )
    if text in experiments():
        run_dir = Path(runs) / paper_run_id(text)
        require(
            (run_dir / "summary.parquet").is_file(),
            "plan",
            f"{text}'s paper run {run_dir} is not stored; make it with `slipplan experiment={text} "
            f"output_root={runs}` (`snakemake --cores 2` makes those of the paper and of obstacle_park)",
        )
        return run_dir
    run_dir = Path(text)
    require(
        run_dir.is_dir(),
        "plan",
        f"{text!r} is neither an experiment of conf/experiment/ nor a stored run directory"
        f"{did_you_mean(text, experiments())}",
    )
    return run_dir


def load_plan(run_dir: Path):
    """(run spec, lambda, summary row) of a stored run directory; :class:`ConfigError` (key ``plan``)
    if it is not one, or a file of it is missing or damaged."""
    run_dir = Path(run_dir)
    summary_path, config_path = run_dir / "summary.parquet", run_dir / "config.yaml"
    require(summary_path.is_file(), "plan", f"{run_dir} is not a stored run (no summary.parquet)")
    require(
        config_path.is_file(),
        "plan",
        f"{run_dir} is not a stored run (a summary.parquet but no config.yaml; a run directory has both)",
    )
    why = damage(summary_path)
    require(not why, "plan", f"{run_dir} is damaged: {why if ' ' in why else 'summary.parquet ' + why}")
    try:
        spec = to_run_spec(OmegaConf.load(config_path))
        table = pd.read_parquet(summary_path)
        summary = table.iloc[0]
        lam = np.asarray(summary["lambda"], dtype=float)
    except ConfigError as err:
        raise ConfigError(f"plan: {config_path}: {err}") from None
    except UNREADABLE as err:
        first = next(iter(str(err).splitlines()), "") or type(err).__name__
        raise ConfigError(f"plan: {run_dir} is not a readable stored run ({first[:120]})") from None
    require(len(table) == 1, "plan", f"{run_dir} holds {len(table)} runs; a run directory holds one")
    require(
        summary["run_id"] == spec.run_id and lam.shape == spec.problem.lambda0.shape,
        "plan",
        f"{run_dir}: summary.parquet is not the run of its config.yaml ({spec.run_id})",
    )
    return spec, lam, summary


def write_tracking(rows: list[dict], frames: list[pd.DataFrame], out: Path, meta: dict) -> None:
    """``out``/trajectories.parquet, then ``out``/tracking.parquet (which vouches for the first)."""
    out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows).astype(dict.fromkeys(STRINGS, "string"))
    traj = pd.concat(frames, ignore_index=True)
    write_parquet(traj, out / TRACKING_FILES[0], meta, vouched=True)
    write_parquet(table, out / TRACKING_FILES[1], meta, vouch_for=[out / TRACKING_FILES[0]])
