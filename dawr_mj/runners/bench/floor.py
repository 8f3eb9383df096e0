"""The floor: one `mj_step` and one Pinocchio `rnea` per plant step, on a workload's own plant
(see `dawr_mj.runners.bench`), and the controls that hold an arm in `q0` against its wall."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from dawr_mj.plant.mujoco_plant import compile_plant
from dawr_mj.sim.experiment import Experiment

WALL_PUSH = 10.0  # [N] into the wall, in the floor and in the MuJoCo stepping comparison
FLOOR = "mj_step + rnea"


def _reset(model: mujoco.MjModel, data: mujoco.MjData, q0: np.ndarray) -> None:
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)


def _wall_push(model: mujoco.MjModel, exp: Experiment) -> np.ndarray:
    """(nv,) J(q0)^T f: `WALL_PUSH` newtons at the contact sphere's centre, into the wall."""
    wall = exp.plant.wall
    if wall is None:
        return np.zeros(model.nv)
    data = mujoco.MjData(model)
    _reset(model, data, exp.q0)
    body = model.body(wall.body).id
    centre = data.xpos[body] + data.xmat[body].reshape(3, 3) @ wall.sphere_center
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, centre, body)
    return jacp.T @ (-WALL_PUSH * np.asarray(wall.normal, dtype=float))


def hold(model: mujoco.MjModel, exp: Experiment) -> np.ndarray:
    """(nu,) the computed torque at rest in q0 and the wall push: the arm stays, the contact closes."""
    pm, pd = exp.model.model, exp.model.data
    zero = np.zeros(model.nv)
    return pin.rnea(pm, pd, np.asarray(exp.q0, dtype=float), zero, zero) + _wall_push(model, exp)


class Floor:
    """The floor of `exp` for `steps` plant steps; each call runs them from `q0` (see the module)."""

    def __init__(self, exp: Experiment, steps: int):
        self.exp, self.steps = exp, steps
        self.model = compile_plant(exp.plant, saturated=True)
        self.data = mujoco.MjData(self.model)
        self.push = _wall_push(self.model, exp)

    def __call__(self) -> None:
        model, data, push = self.model, self.data, self.push
        pm, pd = self.exp.model.model, self.exp.model.data
        _reset(model, data, self.exp.q0)
        ctrl, qpos, qvel = data.ctrl, data.qpos, data.qvel
        zero = np.zeros(model.nv)
        for _ in range(self.steps):
            np.add(pin.rnea(pm, pd, qpos, qvel, zero), push, out=ctrl)
            mujoco.mj_step(model, data)
