"""Road surfaces: Burckhardt parameters c1, c2, c3 of Table 2 (after Kiencke & Nielsen [19])."""

from __future__ import annotations

import math
from dataclasses import dataclass

from slipplan.validation import check


@dataclass(frozen=True)
class Surface:
    """Burckhardt friction curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s (Eq. 4)."""

    name: str
    c1: float
    c2: float
    c3: float

    def __post_init__(self) -> None:
        for field in ("c1", "c2", "c3"):
            check(f"surface.{field}", getattr(self, field))

    @property
    def peak_slip(self) -> float:
        """s* = ln(c1 c2 / c3) / c2, where d mu/ds = 0 (inf for a monotone curve)."""
        if self.c3 == 0.0 or self.c1 * self.c2 <= self.c3:
            return math.inf if self.c3 == 0.0 else 0.0
        return math.log(self.c1 * self.c2 / self.c3) / self.c2

    @property
    def peak_friction(self) -> float:
        """mu(s*), the largest friction coefficient of the curve."""
        s = self.peak_slip
        if math.isinf(s):
            return self.c1
        return self.c1 * (1.0 - math.exp(-self.c2 * s)) - self.c3 * s


#: Table 2 of the paper, in its order.
SURFACES: dict[str, Surface] = {
    s.name: s
    for s in (
        Surface("asphalt_dry", 1.2801, 23.99, 0.52),
        Surface("asphalt_wet", 0.857, 33.822, 0.347),
        Surface("concrete_dry", 1.1973, 25.168, 0.5373),
        Surface("cobblestones_dry", 1.3713, 6.4565, 0.6691),
        Surface("cobblestones_wet", 0.4004, 33.7080, 0.1204),
        Surface("snow", 0.1946, 94.129, 0.0646),
        Surface("ice", 0.05, 306.39, 0.0),
    )
}
