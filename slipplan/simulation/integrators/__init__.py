"""Integrator backends of the augmented system, one module each, all with one signature.

    integrate(system: System, z0, t_out) -> Attempt

``BDF`` (the default) runs its whole loop compiled; ``LSODA`` and ``Radau``
call the compiled right-hand side from scipy.  Switch location and result assembly
are in :mod:`slipplan.simulation.simulate`, apart from every backend.
"""

from slipplan.simulation.integrators import bdf, lsoda, radau

METHODS = {"BDF": bdf.integrate, "LSODA": lsoda.integrate, "Radau": radau.integrate}
