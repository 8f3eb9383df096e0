"""Disturbances d of eq. (1): generalised forces on time windows."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dawr_mj.conventions import in_window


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
        on = in_window(t, self.start, self.end)
        d[on, self.index] = self.value
        return d


def sample_all(disturbances: list[JointForce], t: np.ndarray, nv: int) -> np.ndarray:
    """Sum of all disturbances: (n, nv)."""
    total = np.zeros((t.size, nv))
    for dist in disturbances:
        total += dist.sample(t, nv)
    return total


@dataclass(frozen=True)
class EndEffectorWrench:
    """A push on link `body`: `force` [N] and `torque` [N m] in the world frame at `point`
    (the link's frame [m]), on [start, end).

    MuJoCo applies J(q)^T [force; torque] at the point (`mj_applyFT`, with MuJoCo's own
    Jacobian); in eq. (1) this is d = -J^T [force; torque], which is what the trace records.
    """

    body: str
    point: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    start: float
    end: float

    def __post_init__(self) -> None:
        for name in ("point", "force", "torque"):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != (3,):
                raise ValueError(f"{name} must have 3 entries, got shape {value.shape}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    def active(self, t: float) -> bool:
        """Whether the push acts at time t [s] (same window rule as `JointForce`)."""
        return bool(in_window(t, self.start, self.end))

    def generalized_force(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """J(q)^T [force; torque]: (nv,), at the state in `data` (its kinematics are refreshed)."""
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        body = model.body(self.body).id
        point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ self.point
        qfrc = np.zeros(model.nv)
        mujoco.mj_applyFT(model, data, self.force, self.torque, point, body, qfrc)
        return qfrc
