"""Integrator backends of the augmented system, one module each, all with one signature.

    integrate(system: System, z0, t_out) -> Attempt

and two properties: ``LOCATES_SWITCHES`` (the module also has ``integrate_with_switches``,
which finds the braking/driving switches itself; else :mod:`slipplan.simulation.switches`
refines them after a dense integration) and ``TIGHTENS_ATOL`` (whether
:meth:`~slipplan.simulation.simulate.IntegratorOptions.tightened` may shrink atol).
``BDF`` (the default) runs its whole loop compiled; ``LSODA`` and ``Radau`` call the
compiled right-hand side from scipy.  Adding a backend is one module and one line here.
"""

from slipplan.registry import LazyRegistry

METHODS = LazyRegistry(__name__, {"BDF": "bdf", "LSODA": "lsoda", "Radau": "radau"})
