"""The saturation sat(u) of eq. (1): how a torque vector beyond the actuators' limits is cut back.

Two policies (`plant.saturation.policy`), for a command u (nu,) and limits l (nu,) > 0:

    clip:   sat(u)_i = min(max(u_i, -l_i), l_i)        each joint on its own (the paper's eq. 1)
    scale:  sat(u) = u / r,  r = max(1, max_i |u_i| / l_i)

`scale` is the direction-preserving saturation: the whole vector shrinks by the smallest factor
s = 1 / r in (0, 1] that brings every joint within its limit, so the joint that needed the
largest cut ends exactly at its limit and every other joint is cut by the same factor. With one
joint the two are the same function, to the bit. In floating point u_j / r lands on l_j only to
within a rounding, so the binding joint (|u_j| / l_j = r > 1) is set to +-l_j exactly, and the
others are clipped to their limits against the division's last ulp: |sat(u)_i| <= l_i holds
exactly, and MuJoCo's own clamp of the result (its `ctrlrange`) then changes nothing.
"""

from __future__ import annotations

from typing import Literal

import numba
import numpy as np

SaturationPolicy = Literal["clip", "scale"]
SATURATION_POLICIES: tuple[SaturationPolicy, ...] = ("clip", "scale")


def clip_to_limits(u: np.ndarray, limit: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Each joint clamped to [-limit, limit]: u (rows, nu), limit (nu,), into out; returns out."""
    return np.clip(u, -limit, limit, out=out)


def scale_to_limits(u: np.ndarray, limit: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Each row of u (rows, nu) divided by r = max(1, max_i |u_i| / limit_i), into out; returns
    out. A row with a non-finite entry gives no meaningful row (the loop ends such rows anyway)."""
    _scale_rows(u.reshape(-1, u.shape[-1]), limit, out.reshape(-1, out.shape[-1]))
    return out


@numba.njit(cache=True)
def _scale_rows(u, limit, out):
    """`scale_to_limits` on (rows, nu) arrays, compiled: the loop calls it every plant step, where
    the same few numpy calls cost some 20 us."""
    rows, nu = u.shape
    for i in range(rows):
        r = 1.0
        for j in range(nu):
            r = max(r, abs(u[i, j]) / limit[j])
        for j in range(nu):
            if r > 1.0 and abs(u[i, j]) / limit[j] == r:  # the joint that sets r: on its limit
                out[i, j] = limit[j] if u[i, j] > 0.0 else -limit[j]
            else:
                out[i, j] = min(max(u[i, j] / r, -limit[j]), limit[j])


SATURATIONS = {"clip": clip_to_limits, "scale": scale_to_limits}
"""Policy name -> its sat(u, limit, out)."""


class Saturation:
    """sat of one policy with fixed limits (nu,) [N or N m], applied as `sat(u, out)` to (rows, nu)
    arrays; a ValueError for a policy not in SATURATION_POLICIES."""

    def __init__(self, policy: SaturationPolicy, limit: np.ndarray):
        if policy not in SATURATION_POLICIES:
            raise ValueError(f"saturation must be one of {', '.join(SATURATION_POLICIES)}, got {policy!r}")
        self.policy = policy
        self._apply = SATURATIONS[policy]
        # a writable copy: numba's dispatch takes some 20 us per call on a read-only array
        self.limit = np.array(limit, dtype=float)

    def __call__(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        return self._apply(u, self.limit, out)


def saturate(policy: SaturationPolicy, u: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """sat(u) of `policy` as a new array: u (..., nu), limit (nu,)."""
    u = np.asarray(u, dtype=float)
    return SATURATIONS[policy](u, np.asarray(limit, dtype=float), np.empty_like(u))
