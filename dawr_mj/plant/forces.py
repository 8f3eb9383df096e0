"""The plant's forces besides the actuators, eq. (1): friction -F(qd) and disturbances -d.

One object applies them for every row of a batch: the friction law (advancing its own state,
if it has one, e.g. LuGre's bristles), the joint-force windows (the same for every row) and the
end-effector pushes, whose generalised force J(q)^T f depends on each row's own pose.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dawr_mj.plant.disturbances import EndEffectorWrench, JointForce, sample_all
from dawr_mj.plant.friction import FrictionLaw
from dawr_mj.plant.mujoco_plant import Plant


class PlantForces:
    """-F(qd) - d for all rows, step by step.

    `friction`: the plant's law (each row's parameters, `friction.stack_rows`); `joint_forces`,
    `pushes`: each row's windows of d and end-effector wrenches, (rows,) lists of one shape (the
    same windows; their values may differ between rows); `t`: (n,) the step instants [s]; `nv`:
    joints.
    """

    def __init__(
        self,
        friction: FrictionLaw,
        joint_forces: Sequence[list[JointForce]],
        pushes: Sequence[list[EndEffectorWrench]],
        t: np.ndarray,
        nv: int,
    ):
        self.friction = friction
        self.pushes = [list(row) for row in pushes]
        self.t = t
        sampled: dict[int, np.ndarray] = {}  # rows of one point share its list: sampled once
        self.joint_d = [sampled.setdefault(id(row), sample_all(row, t, nv)) for row in joint_forces]
        """(rows,) of (n, nv): d of each row's joint-force windows at every step."""
        self.z = np.zeros((0, 0))
        self.d = np.zeros((0, 0, 0))

    def reset(self, rows: int, nv: int) -> None:
        """The friction law's state at rest, for every row: (rows, state_size * nv); `d` (n, rows,
        nv), eq. (1)'s d of every row and step, starts as the joint-force windows."""
        self.z = np.tile(self.friction.initial_state(nv), (rows, 1))
        self.d = np.empty((self.t.size, rows, nv))
        for r, joint_d in enumerate(self.joint_d):
            self.d[:, r] = joint_d

    def apply(self, k: int, qd: np.ndarray, plant: Plant, alive, h: float, out: np.ndarray) -> None:
        """Step k: completes d[k] (rows, nv) with the pushes, and writes -F(qd) - d[k] into out.

        qd: (rows, nv) the plant's velocities at the start of the step; `alive`: the rows still
        running (a push is evaluated at each one's own pose in `plant.datas`, with its own force).
        """
        d = self.d[k]
        for i, push in enumerate(self.pushes[0] if self.pushes else []):
            if push.active(self.t[k]):
                for r in alive:
                    d[r] -= self.pushes[r][i].generalized_force(plant.models[r], plant.datas[r])
        self.z = self.friction.applied_force(qd, self.z, h, d, out)
