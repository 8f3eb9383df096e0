"""Actuation: from the controller's command u to the force the joint receives.

The loop sends every row's u through one `Actuation` object and writes what it returns to
MuJoCo's `ctrl`; the actuators then clamp it to their `ctrlrange` (sat of eq. 1) and the loop
reads back what was applied (`actuator_force`). `withheld` says which u - sat(u) the compensators
are fed (eq. 18's input); with the command sent unchanged it is exactly the clamp's excess.
Actuator dynamics (rate limits, lag) belong here, once, for the saturated rows and the twin.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Actuation(ABC):
    """The actuators between u and MuJoCo's ctrl, for all rows at once."""

    def reset(self, rows: int, nu: int) -> None:
        """Called once before the first step with the shape (rows, nu) of every u it will see.
        Stateless steps keep nothing."""
        return None

    @abstractmethod
    def command(self, k: int, u: np.ndarray) -> np.ndarray:
        """What step k writes to MuJoCo's ctrl for the commands u (rows, nu) [N or N m]."""

    @abstractmethod
    def withheld(self, u: np.ndarray, applied: np.ndarray, out: np.ndarray) -> None:
        """u - sat(u) as the compensators see it, into out (rows, nu): u the controller's command,
        applied what the actuators delivered."""


class DirectActuation(Actuation):
    """u goes to the actuators unchanged; they saturate it, and nothing else (the paper's eq. 1)."""

    def command(self, k, u):
        return u

    def withheld(self, u, applied, out):
        np.subtract(u, applied, out=out)
