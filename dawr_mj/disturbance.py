"""Disturbances d of eq. (1): generalised forces on time windows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointForce:
    """d_j = value on [start, end) for joint `index`, zero elsewhere. Enters eq. (1) on the left."""

    index: int
    value: float
    start: float
    end: float

    def sample(self, t: np.ndarray, nv: int) -> np.ndarray:
        """t: (n,) [s] -> d: (n, nv)."""
        d = np.zeros((t.size, nv))
        on = (t >= self.start - 1e-12) & (t < self.end - 1e-12)
        d[on, self.index] = self.value
        return d


def sample_all(disturbances: list[JointForce], t: np.ndarray, nv: int) -> np.ndarray:
    """Sum of all disturbances: (n, nv)."""
    total = np.zeros((t.size, nv))
    for dist in disturbances:
        total += dist.sample(t, nv)
    return total
