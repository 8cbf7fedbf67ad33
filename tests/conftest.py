import functools
import shutil
from pathlib import Path

import numpy as np
import pytest

from slipplan.app.compose import CONF_DIR, experiment_spec
from slipplan.model.dynamics import output, output_matrix
from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.simulation.simulate import IntegratorOptions, simulate

ALL_SURFACES = tuple(SURFACES)
#: The twelve runs of the paper: conf/experiment/'s presets, read from the folder (nothing is composed
#: at collection; test_config checks that the paper sweep runs each of them once).
#: The presets beyond the paper (docs/planner.md's obstacles), in conf/experiment/ beside the paper's.
BEYOND_PAPER = ("obstacle_park", "obstacle_wet")
PAPER_EXPERIMENTS = tuple(
    sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml") if p.stem not in BEYOND_PAPER)
)
REPO = Path(__file__).resolve().parent.parent
#: What a copy of the workflow needs beside its Snakefile: the default profile, the rule environment,
#: the report captions and the figure code (the figure rules track the figure code beside the Snakefile).
WORKFLOW_FILES = ("Snakefile", "profiles/default", "envs", "report", "slipplan/figures")


@functools.cache
def paper_spec(name: str, *overrides: str):
    """The composed config of the paper's run ``name`` (cached: a compose takes ~0.3 s)."""
    return experiment_spec(name, *overrides)


@pytest.fixture(scope="session")
def fig3():
    """Fig. 3's planning problem (composed on first use)."""
    return paper_problem("fig3")[0]


@pytest.fixture(scope="session")
def fig3_options():
    """Fig. 3's planner options under the stop rule 'first'."""
    return paper_problem("fig3")[1]


def copy_workflow(work: Path) -> Path:
    """A runnable copy of the workflow in ``work`` (see :data:`WORKFLOW_FILES`)."""
    for name in WORKFLOW_FILES:
        source, target = REPO / name, work / name
        if source.is_dir():
            shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(source, target)
    return work


@pytest.fixture
def workflow_dir(tmp_path) -> Path:
    """An empty workflow copy in the test's own directory."""
    return copy_workflow(tmp_path)


def paper_problem(name: str, *overrides: str):
    """(PlanningProblem, PlannerOptions) of the paper's run ``name`` under the paper's stop rule 'first'.

    The energy presets stop by 'secondary' (docs/results.md); a test that wants it says so.
    """
    spec = paper_spec(name, "planner.stop_rule=first", *overrides)
    return spec.problem, spec.options


def endpoint_map(problem, lam, options=IntegratorOptions()):
    """K(lambda) = k(x(T)) and 0J(lambda) = C(T) J(T) (Eqs. 12, 43, 45) by one simulation."""
    sim = simulate(problem.model, problem.basis, lam, problem.x0, options=options)
    assert sim.success, sim.message
    p = problem.model.pack()
    return output(sim.x_final, p), output_matrix(p) @ sim.jacobian


@pytest.fixture(params=ALL_SURFACES)
def surface_model(request) -> SlipModel:
    """The default model on each surface of Table 2."""
    return SlipModel(surface=SURFACES[request.param])


def random_states(rng: np.random.Generator, n: int, half_axle: float) -> np.ndarray:
    """States of every kind the planner meets: ordinary, near rest, spinning,
    reversing, large slip, and next to the braking/driving switch."""
    x = np.zeros((n, 10))
    x[:, 0:2] = rng.normal(size=(n, 2))
    x[:, 2] = half_axle * rng.uniform(-np.pi, np.pi, n)
    kind = rng.integers(0, 6, n)
    speed = np.where(kind == 1, 1e-6, 1.0)[:, None]  # 1: near rest
    x[:, 5:8] = speed * rng.normal(size=(n, 3))
    x[:, 8:10] = speed * rng.normal(size=(n, 2))
    x[kind == 2, 8:10] *= 50.0  # spinning wheels
    x[kind == 3, 8:10] = -np.abs(x[kind == 3, 8:10]) * 3  # wheels reversing
    x[kind == 4, 5:8] *= 1e-5  # large slip: robot barely moving, wheels turning
    near = np.flatnonzero(kind == 5)  # v_R u_f = v_W^2 (1 +- 1e-6): next to the switch
    th = x[near, 2] / half_axle
    fwd = np.cos(th) * x[near, 5] + np.sin(th) * x[near, 6]
    lat = np.sin(th) * x[near, 5] - np.cos(th) * x[near, 6]
    for i, sign in ((0, 1.0), (1, -1.0)):
        u_f = fwd + sign * x[near, 7]
        u_f = np.where(np.abs(u_f) < 1e-3, 1e-3, u_f)
        x[near, 7] = np.where(np.abs(fwd + sign * x[near, 7]) < 1e-3, x[near, 7] + 1e-3, x[near, 7])
        v_w2 = u_f**2 + lat**2
        x[near, 8 + i] = v_w2 / u_f * (1 + rng.choice([-1e-6, 1e-6], near.size))
    return x
