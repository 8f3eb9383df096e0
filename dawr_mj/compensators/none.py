"""No compensation: the integrator runs on, which is what winds up."""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, StepSignals


class NoCompensator(Compensator):
    """xi = 0:  x_c' = e  (eq. 33 without the xi term)."""

    name = "none"

    def advance(self, s: StepSignals) -> np.ndarray:
        return s.x_c + s.h * s.e
