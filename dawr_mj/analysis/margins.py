"""The saturation margins of eq. (10) and the over-range condition (11) of one run.

Per joint j, with symmetric limits u_max,j = -u_min,j = the plant's effort limit:

    upper margin_j = u_max,j - max_q G_j(q) - f_c,j                                 (10)
    lower margin_j = |u_min,j - min_q G_j(q) + f_c,j|
    condition (11) holds if  d_M,j > upper margin_j  or  d_M,j > lower margin_j    (11)

where f_c is the plant's Coulomb friction and d_M the largest |d_j| of the scenario's
disturbances. Then the actuator cannot hold the joint against the disturbance, gravity and
friction together: it saturates for as long as the disturbance lasts, which is where anti-windup
matters (the paper's section 5 runs under (11)). Both are properties of the setup, not of a run:
d_M sums the windows active together (joint forces exactly; an end-effector push as its
generalised force -J(q0)^T w at the initial pose, which the arm holds or starts from), and max_q,
min_q of G are taken over `GRAVITY_SAMPLES` configurations drawn in the joint ranges (and q0):
exact for the paper's slider, whose G is zero, a sampled estimate for an arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dawr_mj.plant.disturbances import sample_all

GRAVITY_SAMPLES = 256
"""Configurations (seeded, uniform in the joint ranges; +-pi where a joint has none) over which
G's extremes are taken."""
_SEED = 11


@dataclass(frozen=True)
class Margins:
    """Eq. (10)'s margins and eq. (11)'s disturbance, each (nv,) [N or N m]."""

    upper: np.ndarray
    lower: np.ndarray
    disturbance: np.ndarray
    """d_M: the largest |d_j| over the run."""

    @property
    def condition_11(self) -> bool:
        """Whether the disturbance exceeds a margin on some joint (eq. 11)."""
        return bool(np.any((self.disturbance > self.upper) | (self.disturbance > self.lower)))


def gravity_extremes(plant: mujoco.MjModel, joint_range, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min_q G, max_q G) of the plant (MuJoCo's bias force at rest), each (nv,), over q0 and
    `GRAVITY_SAMPLES` configurations in the ranges."""
    ranges = np.array(joint_range, dtype=float).reshape(-1, 2)
    low = np.where(np.isfinite(ranges[:, 0]), ranges[:, 0], -np.pi)
    high = np.where(np.isfinite(ranges[:, 1]), ranges[:, 1], np.pi)
    rng = np.random.default_rng(_SEED)
    samples = np.vstack([q0, rng.uniform(low, high, size=(GRAVITY_SAMPLES, len(low)))])
    data = mujoco.MjData(plant)
    gravity = np.empty_like(samples)
    for i, q in enumerate(samples):
        data.qpos[:], data.qvel[:] = q, 0.0
        mujoco.mj_forward(plant, data)
        gravity[i] = data.qfrc_bias
    return gravity.min(axis=0), gravity.max(axis=0)


def disturbance_peak(experiment) -> np.ndarray:
    """d_M per joint, (nv,): the largest |d_j| over the instants where a window opens (d is constant
    between them), pushes as -J(q0)^T w."""
    plant = experiment.compiled_plant[0]
    data = mujoco.MjData(plant)
    data.qpos[:] = experiment.q0
    mujoco.mj_forward(plant, data)
    windows = [*experiment.disturbances, *experiment.wrenches]
    starts = np.array(sorted({w.start for w in windows}), dtype=float)
    d = sample_all(experiment.disturbances, starts, plant.nv)
    for push in experiment.wrenches:
        d[[push.active(t) for t in starts]] -= push.generalized_force(plant, data)
    return np.abs(d).max(axis=0) if len(starts) else np.zeros(plant.nv)


def margins(experiment) -> Margins:
    """The margins of a built experiment (see the module docstring)."""
    limit = np.asarray(experiment.plant.effort_limit, dtype=float)
    coulomb = np.broadcast_to(np.asarray(getattr(experiment.plant_friction, "coulomb", 0.0), dtype=float),
                              limit.shape)
    joint_range = experiment.plant.robot_description().joint_range
    g_min, g_max = gravity_extremes(experiment.compiled_plant[0], joint_range, experiment.q0)
    return Margins(upper=limit - g_max - coulomb, lower=np.abs(-limit - g_min + coulomb),
                   disturbance=disturbance_peak(experiment))
