"""Joint friction laws. Each law gives the friction force F of eq. (1) for a batch of velocities.

The plant applies `-F` (eq. 1 has `sat(u) - F_R` on the right); the controller adds its own
estimate `+F_hat` (eq. 9 with alpha of eq. 5). When both use the same law and parameters the
friction cancels exactly, which Theorem 1's exact identity relies on.

As a plant law, every class offers `plant_force(qd, z, h) -> (F, z_next)`: the force to apply
during one step from the velocity at its start, and the law's own state after the step (an
empty array for the static laws, the bristle deflection for LuGre). `MujocoJointFriction` is
applied by MuJoCo itself (joint `frictionloss` and `damping`), so its `plant_force` is zero.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numba
import numpy as np


@numba.njit(cache=True)
def _eq4_joint(qd, coulomb, viscous, smoothing):
    """Eq. (4) for one joint: f_c sgn(qd) + sigma_2 qd, with sgn(0) = 0; with a smoothing velocity
    v_s > 0, f_c tanh(qd / v_s) + sigma_2 qd instead (sgn is tanh's limit as v_s -> 0)."""
    if smoothing > 0.0:
        sgn = math.tanh(qd / smoothing)
    else:
        sgn = 1.0 if qd > 0.0 else (-1.0 if qd < 0.0 else 0.0)
    return coulomb * sgn + viscous * qd


@numba.vectorize(["float64(float64, float64, float64, float64)"], cache=True)
def _eq4(qd, coulomb, viscous, smoothing):
    """`_eq4_joint` as a ufunc, so it broadcasts over rows in one call (a batch step costs one
    call, not four array operations)."""
    return _eq4_joint(qd, coulomb, viscous, smoothing)


@numba.njit(cache=True)
def _eq4_rows(qd, coulomb, viscous, smoothing, d, add, out):
    """Per row r and joint j, with F = eq. (4): out += F (add) or out = -F - d (the plant's
    applied force, eq. 1), in one pass over (rows, nv) arrays; the parameters are (1, nv), shared
    by every row, or (rows, nv), one row each (`stack_rows`)."""
    rows, nv = qd.shape
    shared = coulomb.shape[0] == 1  # one parameter row for every row, or one per row
    for r in range(rows):
        p = 0 if shared else r
        for j in range(nv):
            force = _eq4_joint(qd[r, j], coulomb[p, j], viscous[p, j], smoothing[p, j])
            if add:
                out[r, j] += force
            else:
                out[r, j] = -force - d[r, j]


class FrictionLaw:
    """What the simulation loop asks of a plant friction law (see the module docstring)."""

    state_size: int = 0
    """Entries of the law's state per joint."""

    def force(self, qd: np.ndarray) -> np.ndarray:
        """qd: (..., nv) [m/s or rad/s] -> F: (..., nv), for a law without state."""
        raise NotImplementedError

    def initial_state(self, nv: int) -> np.ndarray:
        """The law's state at rest: (state_size * nv,)."""
        return np.zeros(self.state_size * nv)

    def plant_force(self, qd: np.ndarray, z: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """F to apply over one step of h [s] from velocity qd (nv,), and the state after it."""
        return self.force(qd), z

    def add_force(self, qd: np.ndarray, out: np.ndarray) -> None:
        """out += F(qd) for a law without state: qd, out (rows, nv) (the controller's estimate)."""
        out += self.force(qd)

    def applied_force(
        self, qd: np.ndarray, z: np.ndarray, h: float, d: np.ndarray, out: np.ndarray
    ) -> np.ndarray:
        """out = -F - d over one step of h [s] (eq. 1's forces besides the actuators), for all rows:
        qd, d, out (rows, nv), z (rows, state_size * nv); returns the state after the step."""
        force, z = self.plant_force(qd, z, h)
        np.negative(force, out=out)
        out -= d
        return z


@dataclass(frozen=True)
class NoFriction(FrictionLaw):
    """F = 0."""

    def force(self, qd: np.ndarray) -> np.ndarray:
        """qd: (..., nv) [m/s or rad/s] -> F: (..., nv)."""
        return np.zeros_like(qd)

    def add_force(self, qd: np.ndarray, out: np.ndarray) -> None:
        """Adds nothing."""

    def applied_force(self, qd, z, h, d, out):
        """out = -d (which is -0 - d to the bit)."""
        np.negative(d, out=out)
        return z


def _frozen_arrays(obj, names: tuple[str, ...], *, positive: tuple[str, ...] = ()) -> None:
    """Validate finite arrays >= 0 (> 0 for `positive`), (nv,), or (rows, nv) for a law whose
    parameters differ between the rows of a batch (`stack_rows`); store read-only copies on a
    frozen obj."""
    for name in names:
        value = np.array(getattr(obj, name), dtype=float, ndmin=1)
        strict = name in positive
        bad = np.any(value <= 0) if strict else np.any(value < 0)
        if value.ndim not in (1, 2) or bad or not np.all(np.isfinite(value)):
            bound = "> 0" if strict else ">= 0"
            raise ValueError(f"{name} must be a 1-D (or rows x joints) array of finite values {bound}, "
                             f"got {value!r}")
        value.flags.writeable = False
        object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class CoulombViscous(FrictionLaw):
    """Eq. (4): F_j = f_c,j sgn(qd_j) + sigma_2,j qd_j, with sgn(0) = 0.

    coulomb: (nv,) f_c [N or N m]; viscous: (nv,) sigma_2 [N s/m or N m s/rad].

    smoothing_velocity: (nv,) v_s [m/s or rad/s], or None (all zero, the default): a joint with v_s > 0
    gets f_c tanh(qd_j / v_s,j) + sigma_2,j qd_j instead, a smoothed estimate for the controller
    (`controller.friction_estimate.shape: tanh`). The exact sgn flips the estimate by 2 f_c in one
    step whenever qd crosses zero, which is every step while a stuck joint jitters about rest;
    tanh's slope, at most f_c / v_s, bounds it by (f_c / v_s + sigma_2) |qd_k+1 - qd_k|.
    """

    coulomb: np.ndarray
    viscous: np.ndarray
    smoothing_velocity: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.smoothing_velocity is None:  # eq. (4)'s exact sgn on every joint
            object.__setattr__(self, "smoothing_velocity", np.zeros(np.shape(np.atleast_1d(self.coulomb))))
        _frozen_arrays(self, ("coulomb", "viscous", "smoothing_velocity"))
        # the compiled pass reads (rows or 1, nv) parameters: the views are made once
        rows = tuple(np.atleast_2d(a) for a in (self.coulomb, self.viscous, self.smoothing_velocity))
        object.__setattr__(self, "_rows", rows)

    def force(self, qd: np.ndarray) -> np.ndarray:
        """qd: (..., nv) [m/s or rad/s] -> F: (..., nv)."""
        return _eq4(qd, self.coulomb, self.viscous, self.smoothing_velocity)

    def add_force(self, qd: np.ndarray, out: np.ndarray) -> None:
        """out += F(qd), qd and out (rows, nv): one compiled pass, the same numbers as `force`."""
        _eq4_rows(qd, *self._rows, out, True, out)

    def applied_force(self, qd, z, h, d, out):
        """out = -F - d, one compiled pass with `force`'s numbers; no state."""
        _eq4_rows(qd, *self._rows, d, False, out)
        return z

    def scaled(self, factor: float) -> CoulombViscous:
        """The same law with f_c and sigma_2 times `factor` (a deliberately wrong estimate); the
        same smoothing."""
        return CoulombViscous(self.coulomb * factor, self.viscous * factor, self.smoothing_velocity)


@dataclass(frozen=True)
class MujocoJointFriction(FrictionLaw):
    """MuJoCo's own joint friction: `frictionloss` f_c [N m] and `damping` sigma_2 [N m s/rad].

    Set on the MjSpec joints (`PlantDescription.joint_frictionloss`, `joint_damping`); MuJoCo then
    applies them inside its step, so the loop adds nothing (`force` is zero). They differ from
    eq. (4) on purpose: the dry friction is a soft constraint solved with the contacts (it holds
    a joint at rest up to f_c instead of chattering, with a slow creep set by the constraint's
    softness), and MuJoCo's Euler integrates the damping
    implicitly, `(M + h D) v+ = ...`. The controller's eq. (4) estimate therefore cancels them only
    approximately, and Theorem 1 is no longer exact.
    """

    coulomb: np.ndarray
    viscous: np.ndarray

    def __post_init__(self) -> None:
        _frozen_arrays(self, ("coulomb", "viscous"))

    def force(self, qd: np.ndarray) -> np.ndarray:
        """Zero: MuJoCo applies this law itself. qd: (..., nv) -> (..., nv)."""
        return np.zeros_like(qd)


@dataclass(frozen=True)
class LuGre(FrictionLaw):
    """Eqs. (2)-(3), per joint j, with the bristle deflection z_j as the law's state:

        F   = sigma_0 z + sigma_1 z' + sigma_2 qd
        z'  = qd - alpha(qd) |qd| z,     alpha(qd) = sigma_0 / (f_c + (f_s - f_c) exp(-(qd / qd_s)^2))

    Integrated per step semi-implicitly (the decay term at the new z, which stays stable for stiff
    bristles): z+ = (z + h qd) / (1 + h alpha |qd|), z' = (z+ - z) / h, and F from z+, z'. At a
    steady velocity F tends to (f_c + (f_s - f_c) exp(-(qd/qd_s)^2)) sgn(qd) + sigma_2 qd: eq. (4)
    plus the Stribeck bump, which is what the controller's eq. (4) estimate misses.

    The bristle spring sigma_0 against the joint's inertia I oscillates at sqrt(sigma_0 / I); the
    plant's step h must resolve it (h sqrt(sigma_0 / I) well below 2), or the stuck joint rings.

    Per-joint (nv,) arrays: coulomb f_c, stiction f_s [N m], stribeck_velocity qd_s [rad/s] (> 0),
    stiffness sigma_0 [N m/rad] (> 0), damping sigma_1 [N m s/rad], viscous sigma_2 [N m s/rad].
    """

    coulomb: np.ndarray
    stiction: np.ndarray
    stribeck_velocity: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    viscous: np.ndarray
    state_size = 1

    def __post_init__(self) -> None:
        _frozen_arrays(
            self, ("coulomb", "stiction", "stribeck_velocity", "stiffness", "damping", "viscous"),
            positive=("stribeck_velocity", "stiffness"),
        )
        if np.any(self.coulomb + self.stiction <= 0):
            raise ValueError("LuGre needs f_c > 0 or f_s > 0 on every joint (alpha of eq. 3 is finite)")

    def alpha(self, qd: np.ndarray) -> np.ndarray:
        """Eq. (3) [1/rad]: sigma_0 / g(qd). qd: (nv,)."""
        g = self.coulomb + (self.stiction - self.coulomb) * np.exp(-((qd / self.stribeck_velocity) ** 2))
        return self.stiffness / g

    def steady_state(self, qd: np.ndarray) -> np.ndarray:
        """F at constant velocity qd (z' = 0): (nv,)."""
        return self.stiffness / self.alpha(qd) * np.sign(qd) + self.viscous * qd

    def force(self, qd: np.ndarray) -> np.ndarray:
        """LuGre has a state: use `plant_force`."""
        raise TypeError("LuGre friction has a bristle state; call plant_force(qd, z, h)")

    def plant_force(self, qd: np.ndarray, z: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One semi-implicit step of eq. (2): qd, z (nv,) -> F (nv,), z+ (nv,)."""
        z_next = (z + h * qd) / (1.0 + h * self.alpha(qd) * np.abs(qd))
        dz = (z_next - z) / h
        return self.stiffness * z_next + self.damping * dz + self.viscous * qd, z_next


def stack_rows(laws: list[FrictionLaw]) -> FrictionLaw:
    """One law for the rows of a batch, row r's parameters those of laws[r]: the same class with
    every parameter (rows, nv). The laws must be of one class; the same object for every row is
    returned as it is. Elementwise, so each row gets the numbers its own law would give it."""
    first = laws[0]
    if all(law is first for law in laws):
        return first
    kinds = {type(law).__name__ for law in laws}
    if len(kinds) > 1:
        raise ValueError(f"the rows' friction laws differ in kind ({', '.join(sorted(kinds))}); a batch "
                         "stacks parameters of one law only")
    stacked = {
        field.name: np.stack([np.asarray(getattr(law, field.name), dtype=float) for law in laws])
        for field in dataclasses.fields(first)
    }
    return type(first)(**stacked)
