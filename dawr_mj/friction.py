"""Joint friction laws. Each law gives the friction force F of eq. (1) for a batch of velocities.

The plant applies `-F` (eq. 1 has `sat(u) - F_R` on the right); the controller adds its own
estimate `+F_hat` (eq. 9 with alpha of eq. 5). When both use the same law and parameters the
friction cancels exactly, which Theorem 1's exact identity relies on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoFriction:
    """F = 0."""

    def force(self, qd: np.ndarray) -> np.ndarray:
        """qd: (..., nv) [m/s or rad/s] -> F: (..., nv)."""
        return np.zeros_like(qd)


@dataclass(frozen=True)
class CoulombViscous:
    """Eq. (4): F_j = f_c,j sgn(qd_j) + sigma_2,j qd_j, with sgn(0) = 0.

    coulomb: (nv,) f_c [N or N m]; viscous: (nv,) sigma_2 [N s/m or N m s/rad].
    """

    coulomb: np.ndarray
    viscous: np.ndarray

    def __post_init__(self) -> None:
        for name in ("coulomb", "viscous"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim != 1 or np.any(value < 0) or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be a 1-D array of finite values >= 0, got {value!r}")
            value = value.copy()
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    def force(self, qd: np.ndarray) -> np.ndarray:
        """qd: (..., nv) [m/s or rad/s] -> F: (..., nv)."""
        return self.coulomb * np.sign(qd) + self.viscous * qd
