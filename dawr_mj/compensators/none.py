"""No compensation: the integrator runs on, which is what winds up."""

from __future__ import annotations

import numba
import numpy as np

from dawr_mj.compensators.base import Compensator, StepSignals
from dawr_mj.compensators.declaration import BuiltIn


class NoCompensator(Compensator):
    """xi = 0:  x_c' = e  (eq. 33 without the xi term)."""

    name = "none"

    def advance(self, s: StepSignals) -> np.ndarray:
        return s.x_c + s.h * s.e

    def advance_in_place(self, s: StepSignals) -> None:
        """x_c += h e: the same numbers as `advance`, without a temporary array."""
        _integrate(s.x_c, s.e, s.h)


LAW = BuiltIn(
    NoCompensator, rank=10, description="No anti-windup: the integrator runs on.",
    colour=(213, 94, 0),  # vermillion (Okabe-Ito): the windup every other law is measured against
    marker="o",
)


@numba.njit(cache=True)
def _integrate(x_c, e, h):
    rows, m = x_c.shape
    for r in range(rows):
        for j in range(m):
            x_c[r, j] = x_c[r, j] + h * e[r, j]
