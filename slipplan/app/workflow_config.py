"""The Snakefile's ``--config`` values, checked when the Snakefile is parsed (a dry run too).

Every key the Snakefile reads is here with its default; an unknown key, a count that is not a
positive integer or a sweep that does not exist is a :class:`~slipplan.app.config.ConfigError` of
one line naming the key, so that a wrong value stops the workflow before any job runs.  The
tracking keys are checked against the track config by :func:`slipplan.app.track_matrix.matrix_chunks`.
"""

from __future__ import annotations

from dataclasses import dataclass

from slipplan.app.config import ConfigError
from slipplan.app.errors import did_you_mean
from slipplan.app.workflow import check_sweep

#: The chunks of the tracking matrix: small enough that an interrupt loses a few percent of it, and
#: each still builds the sampled reference of one plan or two (docs/workflow.md).
TRACKING_CHUNKS = 36
DEFAULTS = {
    "sweep": "paper",
    "study_sweep": "study",
    "paper_jobs": 2,
    "study_chunks": 2,
    "calibration_chunks": 8,
    "tracking_chunks": TRACKING_CHUNKS,
    "tracking_set": "",  # overrides of conf/track.yaml for the matrix, separated by spaces
    "tracking_case": "fig3/mass x1.1,fig3/snow",  # <experiment>/<perturbation>,... of tracking_paths.png
}
COUNTS = ("paper_jobs", "study_chunks", "calibration_chunks", "tracking_chunks")


@dataclass(frozen=True)
class WorkflowConfig:
    """The checked ``--config``: each key of :data:`DEFAULTS`."""

    sweep: str
    study_sweep: str
    paper_jobs: int
    study_chunks: int
    calibration_chunks: int
    tracking_chunks: int
    tracking_set: tuple[str, ...]
    tracking_case: str


def positive_count(key: str, value) -> int:
    """``value`` if it is a positive integer (``--config`` gives ``3`` as an int, ``3.0`` as a float)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{key}={value}: must be a positive integer (--config {key}=2)")
    return value


def checked_config(config: dict) -> WorkflowConfig:
    """Snakemake's ``config`` with the defaults, every value checked; :class:`ConfigError` for the first
    wrong one."""
    known = list(DEFAULTS)
    for key in config:
        if key not in DEFAULTS:
            listed = f"{did_you_mean(key, known)} (settings: {', '.join(known)})"
            raise ConfigError(f"{key}: no such setting of the workflow{listed}")
    c = {**DEFAULTS, **config}
    c["tracking_set"] = "" if c["tracking_set"] is None else c["tracking_set"]  # `tracking_set=`: none
    for key in ("sweep", "study_sweep", "tracking_set", "tracking_case"):
        if not isinstance(c[key], str):
            raise ConfigError(f"{key}={c[key]}: must be a text, got {type(c[key]).__name__} {c[key]!r}")
    check_sweep(c["sweep"])
    check_sweep(c["study_sweep"])
    counts = {key: positive_count(key, c[key]) for key in COUNTS}
    return WorkflowConfig(
        sweep=c["sweep"],
        study_sweep=c["study_sweep"],
        tracking_set=tuple(c["tracking_set"].split()),
        tracking_case=c["tracking_case"],
        **counts,
    )
