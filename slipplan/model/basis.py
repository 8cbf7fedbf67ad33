"""Truncated Fourier control basis u(t) = Ps(t) lambda (Sect. 3, before Eq. 43).

P(t) = [1, sin wt, cos wt, ..., sin pwt, cos pwt], w = 2 pi / T, and
Ps(t) = diag(P(t), ..., P(t)) for m = 2 wheels, so s = m (2p + 1) and
lambda = (lambda_1, lambda_2) holds one block of 2p + 1 coefficients per wheel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slipplan.validation import InvalidValue, check


@dataclass(frozen=True)
class FourierBasis:
    """The paper's control basis for ``n_inputs`` inputs on [0, T]."""

    order: int
    horizon: float
    n_inputs: int = 2

    def __post_init__(self) -> None:
        check("basis.order", self.order)
        check("scenario.T", self.horizon)

    @property
    def omega(self) -> float:
        """w = 2 pi / T."""
        return 2.0 * math.pi / self.horizon

    @property
    def n_per_input(self) -> int:
        """2p + 1 basis functions per input."""
        return 2 * self.order + 1

    @property
    def n_params(self) -> int:
        """s = m (2p + 1)."""
        return self.n_inputs * self.n_per_input

    def rows(self, t: np.ndarray) -> np.ndarray:
        """P(t), shape (len(t), 2p + 1)."""
        from slipplan.model.fourier import fourier_rows  # the compiled kernel, loaded on first use

        return fourier_rows(np.atleast_1d(np.asarray(t, dtype=float)), self.order, self.omega)

    def controls(self, t: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """u(t_j), shape (len(t), m)."""
        lam = self.check(lam)
        rows = self.rows(t)
        return rows @ lam.reshape(self.n_inputs, self.n_per_input).T

    def mean_rows(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The mean of P(t) over each [a_j, b_j], shape (len(a), 2p + 1) (in closed form).

        ``mean_rows(a, b) @ lambda_i`` is the torque that, held over [a, b], has the impulse of u_i.
        """
        a, b = np.atleast_1d(np.asarray(a, dtype=float)), np.atleast_1d(np.asarray(b, dtype=float))
        out = np.empty((a.size, self.n_per_input))
        out[:, 0] = 1.0
        for k in range(1, self.order + 1):
            w = k * self.omega
            out[:, 2 * k - 1] = (np.cos(w * a) - np.cos(w * b)) / (w * (b - a))
            out[:, 2 * k] = (np.sin(w * b) - np.sin(w * a)) / (w * (b - a))
        return out

    def gram(self, weight: tuple[float, ...] | None = None) -> np.ndarray:
        """Q = int_0^T Ps^T Gamma Ps dt (diagonal by orthogonality): energy = lambda^T Q lambda / 2."""
        weight = (1.0,) * self.n_inputs if weight is None else weight
        per = np.full(self.n_per_input, self.horizon / 2.0)
        per[0] = self.horizon
        return np.diag(np.concatenate([w * per for w in weight]))

    def check(self, lam: np.ndarray) -> np.ndarray:
        """``lam`` as a float array of shape (s,) with every entry finite (of any size)."""
        try:
            lam = np.asarray(lam, dtype=float)
        except (TypeError, ValueError):
            raise InvalidValue(f"lambda: must be an array of numbers, got {lam!r}") from None
        if lam.shape != (self.n_params,):
            raise InvalidValue(
                f"lambda: must have shape ({self.n_params},) for order {self.order}, got {lam.shape}"
            )
        if not np.all(np.isfinite(lam)):
            raise InvalidValue(f"lambda: every entry must be finite, got {lam.tolist()}")
        return lam

    def repeat(self, per_input: np.ndarray | list[float]) -> np.ndarray:
        """lambda with the same coefficients for every input (the paper's lambda_0i)."""
        per_input = np.asarray(per_input, dtype=float)
        if per_input.shape != (self.n_per_input,):
            raise ValueError(
                f"need {self.n_per_input} coefficients per input for order {self.order}, "
                f"got {per_input.shape}"
            )
        return np.tile(per_input, self.n_inputs)
