"""The tracking controllers, one module each, all with one interface (as the planning methods).

Each module has a frozen ``Settings`` dataclass (config keys ``controller.<field>``, checked
against :data:`slipplan.validation.LIMITS`) and a ``Controller`` built once per reference,

    Controller(reference: SampledReference, settings: Settings)
    Controller.control(k: int, j: int, x_measured: np.ndarray) -> np.ndarray   # (u1, u2) [N m]

which returns the torque held over [t_k, t_k+1) from the state measured at sample j <= k
(j < k when the measurement is late), and ``STATELESS``: true when ``control`` depends on its
arguments only, so that one Controller (and its gains) serves every closed loop on the reference.
The controllers know only the nominal model, through the reference (``adaptive_nmpc`` also
estimates two of its parameters from the measurements).  Adding a controller is one module and
one line here.
"""

from slipplan.registry import LazyRegistry

CONTROLLERS = LazyRegistry(
    __name__,
    {
        "open_loop": "open_loop",
        "tvlqr": "tvlqr",
        "nmpc": "nmpc",
        "adaptive_nmpc": "adaptive_nmpc",
        "backstepping": "backstepping",
    },
)
