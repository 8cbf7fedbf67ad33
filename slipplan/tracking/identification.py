"""Online identification of the ground and the mass from what the robot measures.

At each sample t_j the robot measures its speeds (:func:`speeds`: |(x_dot, y_dot)|, l theta_dot and
the wheel rim speeds r phi_dot_i; the pose is noisy, the rates are not) and knows the torque u_j-1
it held over the last interval.  Every model below predicts that interval from the state measured
at t_j-1 under u_j-1 (one held step, :func:`slipplan.simulation.sampled.held_step`); its residual
is speeds(x_j) minus the predicted speeds.

(a) **The bank**: the nominal robot on each of the seven Table 2 surfaces, each with its own mass
    factor m_i.  Every model's residual r_e and its derivative by m_i (a forward difference) are
    kept over the last ``window`` intervals (:class:`~slipplan.tracking.fit.WindowFit`); m_i is the
    regularised least-squares fit over them (bounded to :data:`MASS_RANGE`) and the surface's score is the
    fit's sum of squares.  The bank names the surface of the smallest score once the window is full
    and the scores tell the surfaces apart: the next-best score exceeds the best by more than
    ``excitation`` per interval.  Until then the estimate holds (at the start: the nominal model).
    Once it has named the same surface over a whole window, the bank is settled: its decision is
    kept, and only (b) goes on.
(b) **The refinement**: from the named surface and its mass, the same least squares on four
    log-factors: kappa scales mu(s) (c1 and c3: the peak friction), gamma scales c2 (the peak slip
    is ~ 1/c2), the mass factor, and a factor of the lateral attenuation k_s (Eq. 3), regularised
    toward the bank's values, so that with little excitation the estimate stays the bank's, and
    bounded (:func:`~slipplan.tracking.fit.bounded_solve`): kappa to :data:`FACTOR_RANGE` and kappa c1 to
    ``peak_friction_max`` (:data:`PEAK_FRICTION_MAX`; the peak friction is below c1), gamma from
    :data:`FACTOR_RANGE`'s low end up to the limit of c2, the mass to :data:`MASS_RANGE`, k_s to
    :data:`K_S_RANGE`.  Where the wheels roll without creep (MuJoCo's Coulomb contact below mu) the
    intervals ask for an ever steeper curve, kappa gamma c1 c2, and say nothing of its peak: the
    steepness goes to gamma (a stiffer contact, not a grippier one), and once a fit would put the
    peak at ``peak_friction_max`` it is solved, from then on, with the peak at most
    ``believed_peak`` (by default the nominal surface's, the plan's; in a later trial the first
    trial's plan's, not the peak the trial before identified): the intervals have not shown the
    peak, and the one the task was planned for is the one there is reason to believe.  It is
    fitted twice: over the bank's window, where each new interval is linearised, and over the last
    ``memory`` intervals, which is the estimate.

The learned model (:func:`learned_model`) is the nominal model on the refined curve with the refined
mass and k_s; the rest of it (the load split, epsilon) stays the nominal's.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from slipplan.model.params import P_MASS, P_WHEEL_LOAD, SlipModel
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.sampled import held_step
from slipplan.tracking.fit import WindowFit
from slipplan.validation import LIMITS

MASS_RANGE = (0.5, 2.0)  # the mass factor of every estimate stays in this range
FACTOR_RANGE = (0.2, 5.0)  # kappa's range, gamma's low end: relative to the bank's surface
#: The refined peak friction's default bound: 1.5 x Table 2's largest peak (dry asphalt's 1.17), 35 %
#: above the grippiest ground of the matrix (dry asphalt with c1 x 1.1: 1.30).
PEAK_FRICTION_MAX = 1.5 * max(s.peak_friction for s in SURFACES.values())
K_S_RANGE = (0.5, 0.999)  # the refined k_s stays here (below 1: room for its forward difference)
RELATIVE_STEP = 1e-4  # of each forward difference


def speeds(x: np.ndarray) -> np.ndarray:
    """|(x_dot, y_dot)|, l theta_dot, r phi_dot_1, r phi_dot_2: what the identification fits.

    They are measured without noise and do not depend on the heading, so the pose noise of the
    measured state does not bias the fit (world-frame velocities would turn with it)."""
    return np.array([np.hypot(x[5], x[6]), x[7], x[8], x[9]])


@dataclass(frozen=True)
class Interval:
    """One sample interval as measured: the state at its start and end, the torque held over it."""

    x_start: np.ndarray
    u: np.ndarray
    x_end: np.ndarray


@dataclass(frozen=True)
class Estimate:
    """What the identification says at one sample."""

    surface: str | None  # the bank's surface (None: not yet told apart)
    c1: float  # the refined curve (the nominal's until a surface is named)
    c2: float
    c3: float
    mass_factor: float
    excitation: float  # the next-best bank score minus the best, per interval [(m/s)^2]
    lateral_attenuation: float | None = None  # the refined k_s (None: the nominal's)

    @property
    def curve(self) -> Surface:
        return Surface(f"learned_{self.surface or 'nominal'}", self.c1, self.c2, self.c3)

    @property
    def peak_friction(self) -> float:
        return self.curve.peak_friction


def learned_model(nominal: SlipModel, estimate: Estimate) -> SlipModel:
    """The nominal model on the estimate's curve with its mass (F_Z follows the mass)."""
    robot = dataclasses.replace(nominal.robot, mass=nominal.robot.mass * estimate.mass_factor)
    k_s = estimate.lateral_attenuation or nominal.lateral_attenuation
    return dataclasses.replace(nominal, robot=robot, surface=estimate.curve, lateral_attenuation=k_s)


def residual(p: np.ndarray, model: SlipModel, interval: Interval, ts: float, options) -> np.ndarray | None:
    """speeds(x_end) minus the prediction of ``p`` from x_start under u (None if it fails)."""
    step = held_step(model, interval.u, interval.x_start, ts, options=options, p=p)
    return speeds(interval.x_end) - speeds(step.x) if step.success else None


def linearised(packed, theta: np.ndarray, model: SlipModel, interval: Interval, ts: float, options):
    """(r, P): the residual at ``theta`` and the prediction's forward-difference derivative by theta
    (``packed(theta)`` is the parameter array), or None if a prediction fails."""
    here = residual(packed(theta), model, interval, ts, options)
    if here is None:
        return None
    columns = []
    for i in range(theta.size):
        d = np.zeros(theta.size)
        d[i] = RELATIVE_STEP * max(abs(theta[i]), 1.0)
        there = residual(packed(theta + d), model, interval, ts, options)
        if there is None:
            return None
        columns.append((here - there) / d[i])
    return here, np.array(columns).T


def _mass_packed(model: SlipModel):
    p, follows = model.pack(), model.wheel_load is None

    def packed(theta):
        q = p.copy()
        q[P_MASS] *= theta[0]
        if follows:
            q[P_WHEEL_LOAD] *= theta[0]
        return q

    return packed


def _curve_estimate(model: SlipModel, theta: np.ndarray, name: str | None, excitation: float) -> Estimate:
    """The estimate of theta = log (kappa, gamma, mass factor, k_s factor) on ``model``'s surface."""
    kappa, gamma, mass, k_s = np.exp(theta)
    s = model.surface
    return Estimate(name, s.c1 * kappa, s.c2 * gamma, s.c3 * kappa, float(mass), excitation,
                    float(model.lateral_attenuation * k_s))  # fmt: skip


def _curve_packed(model: SlipModel):

    def packed(theta):
        return learned_model(model, _curve_estimate(model, theta, None, 0.0)).pack()

    return packed


def _curve_bounds(model: SlipModel, peak_friction_max: float, believed_peak: float):
    """(lo, hi, unobserved): the bounds of theta = log (kappa, gamma, mass, k_s factor) on ``model``'s
    surface: the ranges of the module docstring, kappa c1 at most ``peak_friction_max``, and inside
    the limits of a surface's c1, c2, c3 (with a margin for the forward differences); unobserved: the
    same with kappa c1 at most ``believed_peak``."""
    s, k_s = model.surface, model.lateral_attenuation
    room = [LIMITS["surface.c1"].hi / s.c1, LIMITS["surface.c3"].hi / s.c3 if s.c3 else math.inf,
            peak_friction_max / s.c1]  # fmt: skip
    kappa = math.log(min(FACTOR_RANGE[1], 0.99 * min(room)))
    gamma = math.log(0.99 * LIMITS["surface.c2"].hi / s.c2)
    low = math.log(FACTOR_RANGE[0])
    lo = np.array([low, low, math.log(MASS_RANGE[0]), math.log(K_S_RANGE[0] / k_s)])
    hi = np.array([kappa, gamma, math.log(MASS_RANGE[1]), math.log(K_S_RANGE[1] / k_s)])
    cautious = hi.copy()
    cautious[0] = min(kappa, math.log(believed_peak / s.c1))
    return lo, hi, (np.minimum(lo, cautious), cautious)


class Identifier:
    """(a), then (b) of the module docstring: the estimate after every measured interval."""

    def __init__(self, nominal: SlipModel, ts: float, options: IntegratorOptions, window: int,
                 excitation: float, memory: int,
                 peak_friction_max: float = PEAK_FRICTION_MAX,
                 believed_peak: float | None = None) -> None:  # fmt: skip
        self.ts, self.options, self.window, self.excitation = ts, options, window, excitation
        self.memory, self.peak_friction_max = memory, peak_friction_max
        believed = nominal.surface.peak_friction if believed_peak is None else believed_peak
        self.believed_peak = min(believed, peak_friction_max)
        self.names = tuple(SURFACES)
        self.models = [dataclasses.replace(nominal, surface=SURFACES[n]) for n in self.names]
        self.packed = [_mass_packed(m) for m in self.models]
        one, lo, hi = np.ones(1), np.full(1, MASS_RANGE[0]), np.full(1, MASS_RANGE[1])
        self.bank = [WindowFit(window, one, lo, hi) for _ in self.names]
        self.intervals: deque = deque(maxlen=window)
        self.named: int | None = None
        self.curve: WindowFit | None = None  # (b) over the bank's window: where each interval is linearised
        self.remembered: WindowFit | None = None  # (b) over ``memory`` intervals: the estimate
        self.agreed = 0  # consecutive updates that named the same surface
        s = nominal.surface
        self.estimate = Estimate(None, s.c1, s.c2, s.c3, 1.0, 0.0)

    def settle_on(self, name: str, mass_factor: float) -> None:
        """Skip the bank: refine from Table 2 surface ``name`` and ``mass_factor`` from the next interval."""
        i = self.names.index(name)
        self.bank[i].theta = np.array([mass_factor])
        self.intervals.clear()
        self._start_curve(i)
        self.agreed = self.window
        self.estimate = _curve_estimate(self.models[i], self.remembered.theta, name, self.estimate.excitation)

    def _linearised(self, packed, theta, model, interval):
        return linearised(packed, theta, model, interval, self.ts, self.options)

    def update(self, interval: Interval) -> Estimate:
        """The estimate after one more measured interval (an interval a model cannot predict is dropped).

        Once the bank has named the same surface over a whole window it is settled: its decision is
        kept and only the refinement goes on."""
        if self.agreed >= self.window:
            if self._refine(self.named, self.curve, self.remembered, interval) is not None:
                self.intervals.append(interval)
                name, gap = self.names[self.named], self.estimate.excitation
                self.estimate = _curve_estimate(self.models[self.named], self.remembered.theta, name, gap)
            return self.estimate
        terms = [self._linearised(self.packed[i], fit.theta, self.models[i], interval)
                 for i, fit in enumerate(self.bank)]  # fmt: skip
        if any(t is None for t in terms):
            return self.estimate
        for fit, (r, p) in zip(self.bank, terms, strict=True):
            fit.add(r, p)
        self.intervals.append(interval)
        scores = np.array([fit.score for fit in self.bank])
        order = np.argsort(scores)
        gap = float(scores[order[1]] - scores[order[0]]) / len(self.intervals)
        if len(self.intervals) < self.window or gap <= self.excitation:  # not told apart: it holds
            self.estimate = dataclasses.replace(self.estimate, excitation=gap)
            return self.estimate
        i = int(order[0])
        self.agreed = self.agreed + 1 if i == self.named else 1
        if i != self.named and not self._start_curve(i):
            return self.estimate
        if i == self.named and self._refine(i, self.curve, self.remembered, interval) is None:
            return self.estimate
        self.estimate = _curve_estimate(self.models[i], self.remembered.theta, self.names[i], gap)
        return self.estimate

    def _start_curve(self, i: int) -> bool:
        """(b) afresh from surface i: the whole window linearised at the bank's mass."""
        prior = np.array([0.0, 0.0, math.log(self.bank[i].theta[0]), 0.0])
        bounds = _curve_bounds(self.models[i], self.peak_friction_max, self.believed_peak)
        curve, remembered = WindowFit(self.window, prior, *bounds), WindowFit(self.memory, prior, *bounds)
        if not all(self._refine(i, curve, remembered, interval) is not None for interval in self.intervals):
            return False
        self.named, self.curve, self.remembered = i, curve, remembered
        return True

    def _refine(self, i: int, curve: WindowFit, remembered: WindowFit, interval: Interval):
        """One more interval for (b) on surface i: linearised at ``curve``'s theta and added to both
        fits; its (r, P), or None if a prediction fails (the interval is then dropped)."""
        at = curve.theta.copy()
        term = self._linearised(_curve_packed(self.models[i]), at, self.models[i], interval)
        if term is not None:
            curve.add(*term, at)
            remembered.add(*term, at)
        return term
