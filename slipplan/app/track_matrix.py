"""The mismatch matrix of ``snakemake --cores 2 tracking`` in chunks, and its config checked up front.

The matrix's work is one list of (plan, cell) pairs: the plans in the order of their directory
names, each plan's cells in the order :func:`slipplan.analysis.tracking.track_plan` drives them (each
mismatch, noise-free then once per seed).  Chunk ``k`` of ``n`` is the ``k``-th of ``n`` contiguous,
nearly equal blocks of that list, so that it builds the sampled reference (the costly setup) of one
plan, or of two where its block straddles them; a row's values do not depend on the chunk that
makes it.  :func:`matrix_chunks` checks ``tracking_set`` and ``tracking_case`` when the Snakefile is
parsed (with :func:`track_spec`, ``tracking_set``), so that a bad value is one line before any job runs.
"""

from __future__ import annotations

from slipplan.analysis.mismatch_matrix import Matrix, mismatches, noise_options
from slipplan.app.errors import did_you_mean
from slipplan.app.track_config import TrackSpec, composed_track, matrix_of, to_track_spec
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.plant import PlantChoice
from slipplan.validation import require

#: The MuJoCo matrix of ``snakemake --cores 2 tracking_mujoco`` (overrides of conf/track.yaml): every
#: plan driven in MuJoCo at its own surface's mu and with the matrix's c1 factors (x0.9, x1.1: the peak
#: friction about 10 % down and up), noise-free, by every controller (docs/tracking.md).
MUJOCO_MATRIX = (
    "truth.plant=mujoco",
    "matrix.surfaces=[]",
    "matrix.mass_factor=[]",
    "matrix.lateral_attenuation=[]",
    "matrix.contact_speed_eps=[]",
    "matrix.seeds=[]",
)
#: The paths figure of the MuJoCo matrix (paper_figures/tracking_mujoco.png): its cases.
MUJOCO_CASES = "fig3/mujoco,table3_2a_slip/mujoco"


def track_spec(overrides: list[str]) -> tuple[TrackSpec, Matrix]:
    """conf/track.yaml with ``overrides``, validated, and its matrix; :class:`ConfigError` in one line
    naming the dotted key (the wording of ``slipplan-track``)."""
    spec = to_track_spec(composed_track(overrides))
    matrix = matrix_of(spec.resolved)
    for axis in ("lateral_attenuation", "contact_speed_eps"):  # MuJoCo's contact has neither
        require(
            spec.plant.name == "slipplan" or not getattr(matrix, axis),
            f"matrix.{axis}",
            "must be [] with truth.plant=mujoco (slipplan's model only)",
        )
    return spec, matrix


def plan_cells(matrix: Matrix, options: TrackingOptions, surface: str) -> list:
    """The cells of the matrix on a plan made on ``surface``: (mismatch, options), in their order."""
    return [(m, o) for m in mismatches(matrix, surface) for o in noise_options(matrix, options)]


def chunk_cells(surfaces: list[str], matrix: Matrix, options: TrackingOptions, chunk: int, chunks: int):
    """[(plan index, its cells)] of chunk ``chunk`` of ``chunks``: a contiguous block of the (plan,
    cell) list of the plans made on ``surfaces`` (empty if the list has fewer pairs than chunks)."""
    work = [(i, cell) for i, s in enumerate(surfaces) for cell in plan_cells(matrix, options, s)]
    mine = work[chunk * len(work) // chunks : (chunk + 1) * len(work) // chunks]
    by_plan: dict[int, list] = {}
    for i, cell in mine:
        by_plan.setdefault(i, []).append(cell)
    return list(by_plan.items())


def track_block(
    plans: list,
    block: list,
    matrix: Matrix,
    options: TrackingOptions,
    settings: dict,
    memo=None,
    physics: PlantChoice = PlantChoice(),
):
    """The rows and trajectories of a chunk's ``block`` (:func:`chunk_cells`) of the matrix on ``plans``
    (each a stored (spec, lambda, summary row), in the matrix's plan order); ``memo``
    (:func:`plannability`, by default one in memory) plans each cell's plannability once;
    ``physics``: the plant every cell is driven on (``truth.plant``)."""
    from slipplan.analysis.plannable import Memo
    from slipplan.analysis.tracking import track_plan

    memo = Memo() if memo is None else memo
    rows, frames = [], []
    for i, cells in block:
        r, f = track_plan(*plans[i], matrix, options, settings, cells=cells, memo=memo, physics=physics)
        rows += r
        frames += f
    return rows, frames


def plannability(cache: str | None):
    """A :class:`~slipplan.analysis.plannable.Memo` on the directory ``cache``
    (:class:`~slipplan.app.plannable_store.DiskStore`; None: in memory)."""
    from slipplan.analysis.plannable import Memo
    from slipplan.app.plannable_store import DiskStore

    return Memo(None if cache is None else DiskStore(cache))


def matrix_chunks(tracking, surfaces: dict[str, str], case: str | None, chunks: int) -> int:
    """The number of chunks of the matrix ``tracking`` (:func:`track_spec`'s) on the plans ``surfaces``
    (experiment -> its plan's surface): ``chunks``, or one per (plan, cell) pair if there are fewer.
    :class:`ConfigError` (one line) for a ``tracking_case`` (``case``: comma-separated cases; None: not
    checked) that is not ``<experiment>/<perturbation>`` of the matrix on a plan of the sweep."""
    spec, matrix = tracking
    for one in case.split(",") if case is not None else []:
        check_case(one, surfaces, matrix)
    return min(chunks, sum(len(plan_cells(matrix, spec.options, s)) for s in surfaces.values()))


def check_case(case: str, surfaces: dict[str, str], matrix: Matrix) -> None:
    """:class:`ConfigError` unless ``case`` is ``<experiment>/<perturbation>`` of the matrix on a plan."""
    experiment, _, perturbation = case.partition("/")
    require(
        experiment in surfaces and "/" in case,
        "tracking_case",
        f"give <experiment>/<perturbation> of a plan of the sweep ({', '.join(surfaces)}), got {case!r}"
        f"{did_you_mean(experiment, surfaces)}",
    )
    labels = [m.label() for m in mismatches(matrix, surfaces[experiment])]
    require(
        perturbation in labels,
        "tracking_case",
        f"{perturbation!r} is not a mismatch of the matrix on {experiment}"
        f"{did_you_mean(perturbation, labels)} (mismatches: {', '.join(labels)})",
    )
