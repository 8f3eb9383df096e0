"""Sensing: what the controller measures of the plant, between the plant and the controller.

The loop hands every step's true joint positions, velocities and wall force of all rows to one
`Sensing` object and gives the controller (and the outputs' `measure`) only what it returns.
A real arm's effects (encoder quantisation, noise, filtered velocities, delay) belong here, once:
the saturated rows and the twin then see the same realisation.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Sensing(ABC):
    """Turns the plant's state into the controller's measurements, for all rows at once."""

    def reset(self, rows: int, nv: int) -> None:
        """Called once before the first step: (rows, nv) is the shape of every q it will see.
        Stateless steps keep nothing."""
        return None

    @abstractmethod
    def measure(
        self, k: int, q: np.ndarray, qd: np.ndarray, wall_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step k's measurements of q, qd (rows, nv) [rad or m, per s] and wall_force (rows,) [N]:
        the same shapes. The inputs must not be modified; they are the recorded plant state."""


class PerfectSensing(Sensing):
    """The controller measures the plant's state exactly (the paper's assumption)."""

    def measure(self, k, q, qd, wall_force):
        return q, qd, wall_force
