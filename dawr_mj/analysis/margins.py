"""The saturation margins of eq. (10), the over-range condition (11), and the hold check of one run.

Per joint j, with symmetric limits u_max,j = -u_min,j = the plant's effort limit, and d on the
left of eq. (1) (the actuator holds the joint at rest with u = G(q) + d, friction aside):

    upper margin_j = u_max,j - max_q G_j(q) - f_c,j                                 (10)
    lower margin_j = |u_min,j - min_q G_j(q) + f_c,j|
    condition (11) holds if  d_M,j > upper margin_j  or  d_M,j > lower margin_j    (11)

where f_c is the plant's Coulomb friction and d_M the largest |d_j| of the scenario's
disturbances. Then, at some pose of the range, the actuator cannot hold the joint against the
disturbance, gravity and friction together: it saturates for as long as the disturbance lasts.
That is no fault of the setup but the case anti-windup is for (the paper's section 5 runs
under (11) on purpose), so a run only notes it (`Margins.over_range`).

A run is nonsense in another case, which (11) does not tell apart: the disturbance exceeds all
that can resist it anywhere in the range, the effort limit, the friction and the most that gravity
ever helps, so there is no pose at which the joint could be held and it is driven through its
range (or to its stop) for the whole window, whatever the controller does:

    d_max,j > u_max,j + f_c,j - min_q G_j(q)      (pushed towards -q: no q with G_j(q) + d <= u_max + f_c)
    -d_min,j > u_max,j + f_c,j + max_q G_j(q)     (pushed towards +q)

with d_max, d_min the most positive and the most negative d_j of the run. Friction counts for the
holding here (at rest it resists up to f_c; moving with the push, it brakes it), against it in
eq. (10). Joint by joint, like (10): the other joints' motion is not followed. This is what a run
warns about (`Margins.unholdable`).

All are properties of the setup, not of a run: d sums the windows active together (joint forces
exactly; an end-effector push as its generalised force -J(q0)^T w at the initial pose, which the
arm holds or starts from), and G's extremes over the joint ranges are optimised
(`dawr_mj.analysis.gravity_extremes`; q0 counts too), with the plant's unperturbed model and
payload.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dawr_mj.analysis.gravity_extremes import gravity_extremes
from dawr_mj.plant.disturbances import sample_all
from dawr_mj.robot.model import RobotModel


@dataclass(frozen=True)
class Margins:
    """What eq. (10)'s margins and eq. (11)'s disturbance are made of, and they, each (nv,)
    [N or N m]."""

    effort_limit: np.ndarray
    coulomb: np.ndarray
    """f_c: the plant's Coulomb friction."""
    gravity_min: np.ndarray
    gravity_max: np.ndarray
    """min_q G and max_q G over the joint ranges."""
    d_min: np.ndarray
    d_max: np.ndarray
    """The most negative (<= 0) and most positive (>= 0) d_j over the run."""

    @property
    def upper(self) -> np.ndarray:
        """u_max - max_q G - f_c (eq. 10)."""
        return self.effort_limit - self.gravity_max - self.coulomb

    @property
    def lower(self) -> np.ndarray:
        """|u_min - min_q G + f_c|, u_min = -u_max (eq. 10)."""
        return np.abs(-self.effort_limit - self.gravity_min + self.coulomb)

    @property
    def disturbance(self) -> np.ndarray:
        """d_M: the largest |d_j| over the run (eq. 11)."""
        return np.maximum(-self.d_min, self.d_max)

    @property
    def over_range(self) -> np.ndarray:
        """(nv,) bool: the joints on which the disturbance exceeds a margin (eq. 11)."""
        return (self.disturbance > self.upper) | (self.disturbance > self.lower)

    @property
    def condition_11(self) -> bool:
        """Whether the disturbance exceeds a margin on some joint (eq. 11)."""
        return bool(np.any(self.over_range))

    @property
    def hold_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(against d > 0, against d < 0), each (nv,): the largest |d| the joint can be held
        against at some pose of its range, u_max + f_c - min_q G and u_max + f_c + max_q G."""
        return (self.effort_limit + self.coulomb - self.gravity_min,
                self.effort_limit + self.coulomb + self.gravity_max)

    @property
    def unholdable(self) -> np.ndarray:
        """(nv,) bool: the joints that no pose of the range holds against the disturbance (see
        the module docstring)."""
        against_positive, against_negative = self.hold_limits
        return (self.d_max > against_positive) | (-self.d_min > against_negative)


def disturbance_extremes(experiment) -> tuple[np.ndarray, np.ndarray]:
    """(d_min, d_max) per joint, each (nv,): the most negative and most positive d_j over the
    instants where a window opens (d is constant between them), pushes as -J(q0)^T w; 0 where d
    never has that sign."""
    plant = experiment.compiled_plant[0]
    data = mujoco.MjData(plant)
    data.qpos[:] = experiment.q0
    mujoco.mj_forward(plant, data)
    windows = [*experiment.disturbances, *experiment.wrenches]
    starts = np.array(sorted({w.start for w in windows}), dtype=float)
    d = np.vstack([np.zeros(plant.nv), sample_all(experiment.disturbances, starts, plant.nv)])
    for push in experiment.wrenches:
        d[1:][[push.active(t) for t in starts]] -= push.generalized_force(plant, data)
    return d.min(axis=0), d.max(axis=0)


def disturbance_peak(experiment) -> np.ndarray:
    """d_M per joint, (nv,): the largest |d_j| over the run (`disturbance_extremes`)."""
    d_min, d_max = disturbance_extremes(experiment)
    return np.maximum(-d_min, d_max)


def margins(experiment) -> Margins:
    """The margins of a built experiment (see the module docstring)."""
    limit = np.asarray(experiment.plant.effort_limit, dtype=float)
    coulomb = np.broadcast_to(np.asarray(getattr(experiment.plant_friction, "coulomb", 0.0), dtype=float),
                              limit.shape)
    description = experiment.plant.robot_description()
    plant_model = RobotModel(description, payload=experiment.plant.payload)  # the plant's G, unperturbed
    g_min, g_max = gravity_extremes(plant_model, description.joint_range)
    at_q0 = plant_model.gravity(experiment.q0)  # the pose held or started from, even outside the ranges
    g_min, g_max = np.minimum(g_min, at_q0), np.maximum(g_max, at_q0)
    d_min, d_max = disturbance_extremes(experiment)
    return Margins(effort_limit=limit, coulomb=np.array(coulomb), gravity_min=g_min, gravity_max=g_max,
                   d_min=d_min, d_max=d_max)
