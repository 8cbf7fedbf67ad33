"""The tracking controllers, one module each, all with one interface (as the planning methods).

Each module has

- ``LABEL``: the controller's name as figures and tables print it;
- a frozen ``Settings`` dataclass (config keys ``controller.<field>``) and ``BOUNDS``, the allowed
  value of each of its fields, which ``Settings`` checks naming the key ``controller.<field>``;
- ``STATELESS``: true when ``control`` depends on its arguments only, so that one Controller (and
  its gains) serves every closed loop on the reference;
- a ``Controller`` built once per reference,

    Controller(reference: SampledReference, settings: Settings)
    Controller.control(k: int, j: int, x_measured: np.ndarray) -> np.ndarray   # (u1, u2) [N m]

  which returns the torque held over [t_k, t_k+1) from the state measured at sample j <= k
  (j < k when the measurement is late), and may count in ``failures`` its own simulations that
  failed (the tracking table stores it; 0 for a controller without one).

The controllers know only the nominal model, through the reference (``adaptive_nmpc`` also
estimates two of its parameters from the measurements).  :data:`CONTROLLERS` is the single list
of them: its order is the matrix's default ``matrix.controllers`` and the order of the figures'
panels and the tables' columns.  Adding a controller is one module and one line here.
"""

from __future__ import annotations

from collections.abc import Iterable

from slipplan.registry import LazyRegistry

CONTROLLERS = LazyRegistry(
    __name__,
    {
        "learning": "learning",
        "open_loop": "open_loop",
        "tvlqr": "tvlqr",
        "nmpc": "nmpc",
        "adaptive_nmpc": "adaptive_nmpc",
        "backstepping": "backstepping",
    },
)


def label(name: str) -> str:
    """How figures and tables print controller ``name`` (its ``LABEL``; an unregistered name as itself)."""
    return CONTROLLERS[name].LABEL if name in CONTROLLERS else name


def in_order(names: Iterable[str]) -> list[str]:
    """The distinct ``names`` in :data:`CONTROLLERS`' order, unregistered ones after them, sorted."""
    present = set(names)
    return [c for c in CONTROLLERS if c in present] + sorted(present - set(CONTROLLERS))
