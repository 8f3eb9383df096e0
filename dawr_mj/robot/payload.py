"""A payload at the end effector: a solid sphere rigidly attached to a link."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Payload:
    """mass [kg] at `point` (3,) [m] in the frame of link `body`, a solid sphere of `radius` [m].

    `known`: whether the controller's model carries it too; a payload only the plant has is a
    disturbance d = G_payload(q) + ... of eq. (1) the controller does not cancel.
    """

    body: str
    mass: float
    point: np.ndarray
    radius: float = 0.05
    known: bool = True

    def __post_init__(self) -> None:
        if not (self.mass > 0 and self.radius > 0):
            raise ValueError(f"a payload needs mass > 0 and radius > 0, got {self.mass}, {self.radius}")
        if not np.isfinite(self.rotational_inertia):
            raise ValueError(
                f"a payload's rotational inertia 2/5 m r^2 must be finite: got {self.mass} kg and "
                f"{self.radius} m"
            )
        point = np.array(self.point, dtype=float)
        if point.shape != (3,):
            raise ValueError(f"payload point must have 3 entries, got {point.shape}")
        point.flags.writeable = False
        object.__setattr__(self, "point", point)

    @property
    def rotational_inertia(self) -> float:
        """2/5 m r^2 [kg m^2] about each axis through the centre."""
        return 0.4 * self.mass * self.radius * self.radius  # (not r**2: that raises on overflow)
