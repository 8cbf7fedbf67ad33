"""The MuJoCo plant (truth.plant=mujoco): its model, state map, agreement with slipplan, failures."""

import dataclasses
import functools
import math

import numpy as np
import pytest

from slipplan.app.track_config import composed_track, to_track_spec
from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.planning.planner import plan
from slipplan.simulation.sampled import held_step
from slipplan.tracking.loop import LoopStatus, closed_loop
from slipplan.tracking.mujoco.mjcf import WHEEL_MASS
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.mujoco.plant import MujocoPlant
from slipplan.tracking.mujoco.state import from_x, to_x
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.plant import PlantChoice
from slipplan.tracking.reference import sample_plan
from tests.conftest import paper_problem

pytest.importorskip("mujoco")

#: The regime where neither physics slips much: dry asphalt (mu 1.17), torques of 0.2 N m.
GENTLE = 0.2
#: The agreement checks' tolerances (docs/tracking.md gives the measured figures).
ACCELERATION_RTOL = 5e-3
MANOEUVRE_ATOL = 0.01  # m, the end points of the slow manoeuvre (about 2.5 m of path)


@functools.cache
def plant(**options) -> MujocoPlant:
    return MujocoPlant(SlipModel(), MujocoOptions(**options))


def both(u_of, x0, n, ts=0.05):
    """(slipplan's, MuJoCo's) states at the n + 1 samples under the held torques u_of(t_mid)."""
    mj = plant()
    mj.start(x0)
    ours, theirs = [np.asarray(x0, dtype=float)], [np.asarray(x0, dtype=float)]
    for k in range(n):
        u = np.asarray(u_of((k + 0.5) * ts), dtype=float)
        ours.append(held_step(SlipModel(), u, ours[-1], ts).x)
        theirs.append(mj.step(u, ts).x)
    return np.array(ours), np.array(theirs)


def mean_acceleration(x: np.ndarray, column: int, ts: float = 0.05, skip: int = 2) -> float:
    """The mean acceleration of x[:, column] after the first ``skip`` samples (the start-up)."""
    return (x[-1, column] - x[skip, column]) / ((x.shape[0] - 1 - skip) * ts)


def test_the_mapping_of_mujocos_state_to_x_round_trips():
    mj = plant()
    rng = np.random.default_rng(0)
    l, r = SlipModel().robot.half_axle, SlipModel().robot.wheel_radius
    for _ in range(20):
        x = rng.normal(size=10)
        x[2] = rng.uniform(-4 * math.pi, 4 * math.pi) * l  # headings beyond one turn
        qpos, qvel = from_x(x, l, r, mj.rest)
        np.testing.assert_allclose(to_x(qpos, qvel, l, r, x[2] / l + 0.3), x, rtol=0, atol=1e-12)
        mj.start(x)  # and through MuJoCo's own data
        np.testing.assert_allclose(mj.state(), x, rtol=0, atol=1e-12)


def test_the_mjcf_robot_has_the_robot_configs_mass_and_wheel_inertia():
    import mujoco

    mj = plant()
    m = mujoco.MjModel.from_xml_string(mj.xml)
    robot = SlipModel().robot
    assert m.body_subtreemass[m.body("chassis").id] == pytest.approx(robot.mass, rel=1e-12)
    for wheel in ("wheel1", "wheel2"):  # about the axle: the wheel's disc and the motor's armature
        own, armature = m.body_inertia[m.body(wheel).id][1], m.dof_armature[m.joint(wheel).dofadr[0]]
        assert own == pytest.approx(WHEEL_MASS * robot.wheel_radius**2 / 2.0, rel=1e-12)
        assert own + armature == pytest.approx(robot.wheel_inertia, rel=1e-12)
    assert (m.nq, m.nv, m.nu) == (9, 8, 2)


def wheel_loads(mj: MujocoPlant) -> dict[str, float]:
    """The normal force [N] of each wheel's contact in MuJoCo's current state."""
    import mujoco

    m, d, force, loads = mj._m, mj._d, np.zeros(6), {}
    for i in range(d.ncon):
        body = m.body(m.geom_bodyid[d.contact[i].geom2]).name
        mujoco.mj_contactForce(m, d, i, force)
        loads[body] = force[0]
    return loads


def test_only_the_wheels_own_discs_move_load_between_them_in_a_turn():
    """Driving a left turn at 2.6 m/s (3.8 rad/s) on dry asphalt, the wheels' spin and the chassis' yaw
    put a gyroscopic moment on the chassis that moves load from one wheel to the other.  It is the
    wheel discs' alone, |N1 - N2| = I_disc (phi_dot_1 + phi_dot_2) theta_dot / l: the rest of I_w, the
    motors' armature, spins no body (with all of I_w in the wheels the formula gives 15x as much,
    35 % of the weight)."""
    robot = SlipModel().robot
    mj = MujocoPlant(SlipModel())
    mj.start(np.zeros(10))
    for _ in range(40):
        x = mj.step(np.array([1.0, 0.6]), 0.05).x
    loads = wheel_loads(mj)
    disc = WHEEL_MASS * robot.wheel_radius**2 / 2.0
    theta_dot, spin = x[7] / robot.half_axle, (x[8] + x[9]) / robot.wheel_radius
    assert np.hypot(x[5], x[6]) > 2.5 and theta_dot > 3.5
    gyroscopic = disc * spin * theta_dot / robot.half_axle
    assert abs(loads["wheel1"] - loads["wheel2"]) == pytest.approx(gyroscopic, rel=0.1)


def test_mujoco_and_slipplan_agree_on_the_straight_line_acceleration_under_equal_torques():
    ours, theirs = both(lambda t: (GENTLE, GENTLE), np.zeros(10), 10)
    a_ours, a_theirs = mean_acceleration(ours, 5), mean_acceleration(theirs, 5)
    assert a_ours > 0 and a_theirs == pytest.approx(a_ours, rel=ACCELERATION_RTOL)
    assert np.max(np.abs(theirs[:, [1, 2, 6, 7]])) < 1e-9  # straight: no y, no turn


def test_mujoco_and_slipplan_agree_on_the_yaw_acceleration_under_opposite_torques():
    """The right wheel (1) forward, the left back: theta grows (counter-clockwise) in both."""
    ours, theirs = both(lambda t: (GENTLE, -GENTLE), np.zeros(10), 10)
    a_ours, a_theirs = mean_acceleration(ours, 7), mean_acceleration(theirs, 7)
    assert a_ours > 0 and a_theirs == pytest.approx(a_ours, rel=ACCELERATION_RTOL)
    assert np.max(np.abs(theirs[:, [0, 1, 5, 6]])) < 1e-5  # a spin on the spot


def test_mujoco_and_slipplan_end_a_slow_fig3_like_manoeuvre_within_a_centimetre():
    """Forward, turning left then right (4 s, about 2.5 m): the two end points within MANOEUVRE_ATOL."""

    def u_of(t):
        turn = 0.25 * GENTLE * math.sin(math.pi * t / 2.0)
        return (GENTLE + turn, GENTLE - turn)

    ours, theirs = both(u_of, np.zeros(10), 80)
    assert np.hypot(*ours[-1, :2]) > 2.0
    assert np.hypot(*(ours[-1, :2] - theirs[-1, :2])) < MANOEUVRE_ATOL
    assert theirs[-1, 2] == pytest.approx(ours[-1, 2], abs=0.01 * SlipModel().robot.half_axle)


def test_the_floors_friction_is_the_surfaces_burckhardt_peak_or_the_explicit_one():
    snow = dataclasses.replace(SlipModel(), surface=SURFACES["snow"])
    assert MujocoPlant(snow).friction == pytest.approx(SURFACES["snow"].peak_friction)
    assert MujocoPlant(snow, MujocoOptions(friction=0.5)).friction == 0.5
    assert 'friction="0.5 0 0"' in MujocoPlant(snow, MujocoOptions(friction=0.5)).xml


class _Crazy:
    """A controller that asks for 10 kN m on both wheels at every sample."""

    def control(self, k, j, x):
        return np.array([1e4, 1e4])


def test_a_mujoco_simulation_that_goes_unstable_ends_the_loop_with_plant_failure_and_a_message(
    tmp_path, monkeypatch, capfd
):
    monkeypatch.chdir(tmp_path)  # where MuJoCo would write its MUJOCO_LOG.TXT
    problem, options = paper_problem("fig3")
    lam = plan(problem, options, n_output=0).lam
    robot = dataclasses.replace(problem.model.robot, torque_limit=1e4)  # the motors give what it asks
    problem = dataclasses.replace(problem, model=dataclasses.replace(problem.model, robot=robot))
    reference = sample_plan(problem, lam, 0.05, "left")
    loop = closed_loop(reference, _Crazy(), MujocoPlant(problem.model), TrackingOptions())
    assert loop.status is LoopStatus.plant_failure
    assert "MuJoCo" in loop.message and loop.message.startswith(LoopStatus.plant_failure.value)
    assert loop.t.size == loop.x.shape[0] < reference.t.size and np.all(np.isfinite(loop.x))
    assert "WARNING" not in capfd.readouterr().out and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "setting, key",
    [
        ("truth.mujoco.frction=1", "truth.mujoco.frction"),
        ("truth.mujoco.timestep=1", "truth.mujoco.timestep"),
        ("truth.mujoco.cone=round", "truth.mujoco.cone"),
        ("truth.mujoco.solref=[0.001,1]", "truth.mujoco.solref"),
        ("truth.mujoco.solimp=[0.9,0.95]", "truth.mujoco.solimp"),
        ("truth.mujoco.caster_load=0.9", "truth.mujoco.caster_load"),
        ("truth.plant=bullet", "truth.plant"),
    ],
)
def test_a_bad_mujoco_key_exits_2_with_its_name(setting, key, capsys):
    from slipplan.app.track import main

    with pytest.raises(SystemExit) as exit_:
        main(["plan=fig3", "truth.plant=mujoco", setting])
    assert exit_.value.code == 2
    assert key in capsys.readouterr().err


def test_a_truth_key_mujoco_has_no_counterpart_of_is_refused_on_the_mujoco_plant(capsys):
    from slipplan.app.track import main

    with pytest.raises(SystemExit) as exit_:
        main(["plan=fig3", "truth.plant=mujoco", "truth.lateral_attenuation=0.9"])
    assert exit_.value.code == 2
    assert "truth.lateral_attenuation" in capsys.readouterr().err


def test_the_default_plant_renames_no_stored_loop_and_the_mujoco_plant_does():
    default = to_track_spec(composed_track(["plan=fig3"]))
    mujoco = to_track_spec(composed_track(["plan=fig3", "truth.plant=mujoco"]))
    assert default.plant == PlantChoice() and mujoco.plant == PlantChoice("mujoco")
    without = {k: v for k, v in default.resolved["truth"].items() if k not in ("plant", "mujoco")}
    old = dataclasses.replace(default, resolved={**default.resolved, "truth": without})
    assert default.loop_id("run") == old.loop_id("run") != mujoco.loop_id("run")


def test_the_mujoco_matrix_drives_each_plan_at_three_frictions_and_refuses_a_slipplan_only_axis():
    from slipplan.app.config import ConfigError
    from slipplan.app.track_matrix import MUJOCO_MATRIX, plan_cells, track_spec

    spec, matrix = track_spec(list(MUJOCO_MATRIX))
    assert spec.plant.name == "mujoco"
    cells = plan_cells(matrix, spec.options, "asphalt_dry")
    assert [spec.plant.label(m) for m, _ in cells] == ["mujoco", "mujoco, c1 x0.9", "mujoco, c1 x1.1"]
    assert not any(o.noisy for _, o in cells)
    with pytest.raises(ConfigError, match="matrix.lateral_attenuation"):
        track_spec(["truth.plant=mujoco"])


def largest_lift(plant: MujocoPlant, u, seconds: float = 0.4) -> float:
    """The largest rise [m] of the chassis above its rest height from rest under the held torques u."""
    plant.start(np.zeros(10))
    for _ in range(round(seconds / 0.05)):
        plant.step(np.asarray(u, dtype=float), 0.05)
    return plant.largest_lift


def test_wheels_sliding_fast_in_mujoco_lift_the_robot_and_rolling_ones_do_not():
    """MuJoCo's convex contact makes a sliding contact move along its normal: a wheel spinning on snow
    (3 N m for 1 s) hops the robot by millimetres; rolling under gentle torques on dry asphalt leaves it
    down."""
    snow = MujocoPlant(dataclasses.replace(SlipModel(), surface=SURFACES["snow"]))
    assert largest_lift(snow, (3.0, 3.0), seconds=1.0) > 1e-3
    assert largest_lift(plant(), (GENTLE, GENTLE)) < 1e-6


def estimates_in_mujoco(reference, peak_friction_max: float) -> list:
    """The identification's estimate after each interval of ``reference`` driven open loop in MuJoCo."""
    from slipplan.tracking.controllers import open_loop
    from slipplan.tracking.identification import Identifier, Interval

    model = reference.problem.model
    loop = closed_loop(reference, open_loop.Controller(reference), MujocoPlant(model), TrackingOptions())
    identifier = Identifier(model, reference.sample_period, reference.options, 4, 1e-12, 8, peak_friction_max)
    return [
        identifier.update(Interval(loop.x[k - 1], loop.u[k - 1], loop.x[k]))
        for k in range(1, loop.u.shape[0])
    ]


def test_the_learning_controllers_identified_peak_friction_stays_within_its_bound(fig3, fig3_options):
    """MuJoCo's wheels roll on dry asphalt without creep (Coulomb friction below mu): the intervals of
    Fig. 3's plan ask for an ever steeper curve and say nothing of its peak.  The steepness goes to the
    curve's c2: at zero slip it ends steeper than every Table 2 curve, while the peak friction stays
    within ``controller.peak_friction_max`` and, the peak unseen, within the plan's surface's."""
    from slipplan.tracking.controllers import learning
    from slipplan.tracking.identification import PEAK_FRICTION_MAX

    assert learning.Settings().peak_friction_max == PEAK_FRICTION_MAX
    lam = plan(fig3, fig3_options, n_output=0).lam
    reference = sample_plan(fig3, lam, 0.05, tol=fig3_options.tol, options=fig3_options.simulation)
    estimates = estimates_in_mujoco(reference, PEAK_FRICTION_MAX)
    plans_peak = fig3.model.surface.peak_friction
    assert max(e.peak_friction for e in estimates) <= min(plans_peak, PEAK_FRICTION_MAX) + 1e-12
    steepest = max(c.c1 * c.c2 for c in SURFACES.values())
    assert estimates[-1].c1 * estimates[-1].c2 > 2.0 * steepest


def test_where_mujoco_hides_the_peak_a_later_trial_may_identify_up_to_the_peak_the_task_was_planned_for(
    fig3, fig3_options
):
    """A later trial's nominal model is the one identified over the trial before, whose peak friction
    can be too low (fitted while MuJoCo's wheels chatter).  Fig. 3's plan driven open loop in MuJoCo
    on dry asphalt, identified from a nominal model of half its peak (0.585): where the intervals do
    not show the peak it stays within the nominal's by default, and within the peak the task was
    planned for (1.17) when that is the believed one, which it then reaches within 1 %."""
    from slipplan.model.surfaces import Surface
    from slipplan.tracking.controllers import open_loop
    from slipplan.tracking.identification import Identifier, Interval

    lam = plan(fig3, fig3_options, n_output=0).lam
    reference = sample_plan(fig3, lam, 0.05, tol=fig3_options.tol, options=fig3_options.simulation)
    loop = closed_loop(reference, open_loop.Controller(reference), MujocoPlant(fig3.model), TrackingOptions())
    s = fig3.model.surface
    low = dataclasses.replace(fig3.model, surface=Surface("half", s.c1 / 2, s.c2, s.c3 / 2))
    peaks = {}
    for believed in (None, s.peak_friction):
        identifier = Identifier(low, 0.05, reference.options, 4, 1e-12, 8, believed_peak=believed)
        intervals = (Interval(loop.x[k - 1], loop.u[k - 1], loop.x[k]) for k in range(1, loop.u.shape[0]))
        peaks[believed] = [identifier.update(interval).peak_friction for interval in intervals]
    assert max(peaks[None]) <= low.surface.peak_friction + 1e-12
    assert max(peaks[s.peak_friction]) <= s.peak_friction + 1e-12
    assert peaks[s.peak_friction][-1] == pytest.approx(s.peak_friction, rel=0.01)


@pytest.mark.e2e
def test_in_mujoco_each_trial_on_table3_2a_ends_closer_than_the_one_before():
    """Table 3's 2(a) plan drives both wheels to the friction limit for its last half second, where
    MuJoCo's wheels chatter and the peak identified over the trial falls well below the floor's 0.80.
    Trial 2 is planned on that model; its own identification may find the floor's peak again (the
    plan's, the believed one), so it does not lose what trial 1 reached.  How much closer each
    trial ends moves with the BLAS kernels' rounding (docs/tracking.md, "The same matrix with other
    BLAS kernels"): 4.2, 3.2 and 2.3 cm with OpenBLAS's Haswell kernels, 4.4, 3.0 and 1.6 cm with
    OPENBLAS_CORETYPE=Prescott; each step is about a centimetre either way."""
    from slipplan.tracking.controllers import learning
    from slipplan.tracking.trials import end_error, trial_loops

    problem, options = paper_problem("table3_2a")
    lam = plan(problem, options, n_output=0).lam
    reference = sample_plan(problem, lam, 0.05, tol=options.tol, options=options.simulation)
    out = trial_loops(reference, learning.Controller, MujocoPlant(problem.model), TrackingOptions(trials=3),
                      options.tol)  # fmt: skip
    errors = [end_error(problem.target, loop, problem.model) for *_, loop in out]
    assert len(errors) == 3 and errors[0] > errors[1] > errors[2]


def test_nothing_but_the_mujoco_plant_imports_mujoco_and_without_it_the_choice_fails_by_its_key(monkeypatch):
    import subprocess
    import sys

    from slipplan.tracking.plant import make_plant
    from slipplan.validation import InvalidValue

    code = "import sys, slipplan.app.track, slipplan.analysis.tracking; assert 'mujoco' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # as if it were not installed
    with pytest.raises(InvalidValue, match="truth.plant: mujoco cannot be imported"):
        make_plant(PlantChoice("mujoco"), SlipModel(), None)
