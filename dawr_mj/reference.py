"""Reference trajectories y_d(t) with their first two derivatives (beta of eq. 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PrefilteredStep:
    """Eqs. (37), (44): y_d = a0 / (s^2 + a1 s + a0) applied to a step of size `step` at t = 0.

    Sampled in closed form (no integration error), so both loops of a run see identical samples.
    With the poles p1, p2 of the filter (p1 != p2, possibly complex):
        y_d(t)  = y0 + r (1 + (p2 e^{p1 t} - p1 e^{p2 t}) / (p1 - p2))
        y_d'(t) = r p1 p2 (e^{p1 t} - e^{p2 t}) / (p1 - p2)
        y_d''(t)= r p1 p2 (p1 e^{p1 t} - p2 e^{p2 t}) / (p1 - p2)
    and the limit of these for a double pole.

    initial: (m,) y0; step: (m,) r; a1 [1/s], a0 [1/s^2].
    """

    initial: np.ndarray
    step: np.ndarray
    a1: float
    a0: float

    def __post_init__(self) -> None:
        if not (self.a1 > 0 and self.a0 > 0):
            raise ValueError(f"prefilter needs a1 > 0 and a0 > 0 (stable), got {self.a1}, {self.a0}")

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t: (n,) [s] -> y_d, y_d', y_d'': each (n, m)."""
        t = np.asarray(t, dtype=float)[:, None]
        disc = complex(self.a1 * self.a1 - 4.0 * self.a0)
        root = np.sqrt(disc)
        p1, p2 = (-self.a1 + root) / 2.0, (-self.a1 - root) / 2.0
        r = np.asarray(self.step, dtype=float)
        if abs(p1 - p2) < 1e-9 * max(1.0, abs(p1)):
            p = -self.a1 / 2.0
            ept = np.exp(p * t)
            shape = 1.0 - ept * (1.0 - p * t)
            rate = p * p * t * ept
            accel = p * p * ept * (1.0 + p * t)
        else:
            e1, e2 = np.exp(p1 * t), np.exp(p2 * t)
            shape = (1.0 + (p2 * e1 - p1 * e2) / (p1 - p2)).real
            rate = (p1 * p2 * (e1 - e2) / (p1 - p2)).real
            accel = (p1 * p2 * (p1 * e1 - p2 * e2) / (p1 - p2)).real
        return self.initial + r * shape, r * rate, r * accel
