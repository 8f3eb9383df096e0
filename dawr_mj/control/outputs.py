"""The controlled output y of the normal form (eqs. 5, 6) and the maps the controller needs.

`Output` declares what the loop and the controller ask of an output; the joint-position and
wall-force outputs are here, the task-space ones in `dawr_mj.control.task_space`. Every method exists
for one row (`q`: (nv,)) and for a batch (`*_rows`, `q`: (rows, nv)); the batch forms default to
a loop over rows, and an output whose maps are cheap overrides them with array arithmetic that
gives the same numbers.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numba
import numpy as np
import pinocchio as pin

from dawr_mj.robot.model import RobotModel


class Output(ABC):
    """One kind of controlled output y (m coordinates) of a robot with nv joints.

    With J_y = dy/dq (m, nv) and b_y = Jdot_y qd: y' = J_y qd and y'' = J_y qdd + b_y. Units are
    the output's own (m or rad for positions, N for a force).
    """

    names: list[str]
    """The m outputs' names, in order."""
    units: list[str]
    """The m outputs' units: "m", "rad" or "N" (metrics.json and the tables say them)."""
    is_joint_position: bool = False
    """y = q and y' = qd exactly (J_y = I): the loop may then record q as y without a copy, and
    solve M^-1 (u - sat(u)) straight into the output acceleration."""

    @abstractmethod
    def initial(self, q0: np.ndarray) -> np.ndarray:
        """y at the initial configuration, where the reference starts: (m,)."""

    @abstractmethod
    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        """(y, y') from the sensed q, qd (nv,) and the sensed wall force [N]: (m,), (m,)."""

    @abstractmethod
    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """A joint acceleration giving the output acceleration a_y (m,), linear part only: (nv,)."""

    @abstractmethod
    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd of eq. (9) for the commanded output acceleration a_y (m,): (nv,)."""

    @abstractmethod
    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """J_y qdd (m,) for a joint acceleration qdd (nv,): the compensator's input map applied to
        M^-1 (u - sat(u)) (eq. 18)."""

    @abstractmethod
    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray | float:
        """The generalised force the controller adds to eq. (9) [N or N m]: (nv,) or 0."""

    @abstractmethod
    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """The inertia along each output that force-level gains are divided by (eq. 35): (m,)."""

    def recording_groups(self, joint_names: list[str]) -> tuple[tuple[str, ...], str, str]:
        """(entity groups, y leaf, y_d leaf) under which the recording logs y and its reference:
        one group per output named after it, leaves `y` and `y_d`."""
        return tuple(self.names), "y", "y_d"

    # ---- batch forms: (rows, ...) in, (rows, ...) out -------------------------------------------

    def measure_rows(
        self, q: np.ndarray, qd: np.ndarray, wall_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """`measure` for every row: q, qd (rows, nv), wall_force (rows,) -> (rows, m) twice."""
        pairs = [self.measure(q[r], qd[r], float(wall_force[r])) for r in range(q.shape[0])]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    def command_accel_rows(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """`command_accel` for every row: (rows, nv)."""
        return np.array([self.command_accel(q[r], qd[r], a_y[r]) for r in range(q.shape[0])])

    def output_accel_rows(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """`output_accel` for every row: (rows, m)."""
        return np.array([self.output_accel(q[r], qdd[r]) for r in range(q.shape[0])])

    def feedforward_rows(self, q: np.ndarray, y: np.ndarray) -> np.ndarray | float:
        """`feedforward` for every row: (rows, nv), or 0 if it is zero for every row."""
        forces = [self.feedforward(q[r], y[r]) for r in range(q.shape[0])]
        if all(np.isscalar(f) and f == 0.0 for f in forces):
            return 0.0
        return np.array([np.broadcast_to(f, q.shape[1]) for f in forces])


class JointPositions(Output):
    """y = q (eq. 6): J_y = I."""

    is_joint_position = True

    def __init__(self, names: list[str], units: list[str] | None = None):
        """units: per joint, "m" (prismatic) or "rad" (revolute); default "rad"."""
        self.names = list(names)
        self.units = list(units) if units is not None else ["rad"] * len(self.names)

    def initial(self, q0: np.ndarray) -> np.ndarray:
        return np.array(q0, dtype=float)

    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        return q, qd

    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        return a_y

    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return qdd

    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd of eq. (9): y = q has Jdot_y = 0 and no null space, so a_y itself."""
        return self.joint_accel(q, a_y)

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> float:
        return 0.0

    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """diag M(q0): the mass each joint's force-level gain is divided by (eq. 35)."""
        return np.diag(model.inertia(q0)).copy()

    def recording_groups(self, joint_names: list[str]) -> tuple[tuple[str, ...], str, str]:
        """One group per joint (the output is the joint), leaves `q` and `q_d`."""
        return tuple(joint_names), "q", "q_d"

    def measure_rows(self, q, qd, wall_force):
        return q, qd

    def command_accel_rows(self, q, qd, a_y):
        return a_y

    def output_accel_rows(self, q, qdd):
        return qdd

    def feedforward_rows(self, q, y):
        return 0.0


class WallForce(Output):
    """Section 5.2: y = f_e, the wall's normal contact force measured from MuJoCo's contacts.

    With pen the end effector's depth behind the wall, f_e = k_e pen, so y' = k_e j q' with
    j = d pen / dq = -n^T J_p (n the wall normal towards the robot, J_p the contact point's
    translational Jacobian). One joint: J_y = k_e j is a scalar. The wall pushes back with the
    generalised force -j f_e, which eq. (41) feeds forward as +f_e.

    The measured force is the one MuJoCo applied in the previous step, as a sampled force
    sensor would deliver it.
    """

    names = ["f_e"]
    units = ["N"]

    def __init__(
        self, model: RobotModel, *, body: str, point: np.ndarray, normal: np.ndarray, stiffness: float
    ):
        if model.nv != 1:
            raise ValueError("a force output on the joints needs exactly one joint")
        self.k_e = float(stiffness)
        frame = model.model.getFrameId(body)
        q = np.zeros(model.nv)
        pin.forwardKinematics(model.model, model.data, q)
        pin.updateFramePlacements(model.model, model.data)
        placement = model.data.oMf[frame]
        offset = placement.rotation @ np.asarray(point, dtype=float)
        jac = pin.computeFrameJacobian(model.model, model.data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        jac = np.reshape(jac, (6, model.nv))  # Pinocchio returns a 1-D array when nv == 1
        v_point = jac[:3] + np.cross(jac[3:].T, offset).T
        n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        # a prismatic joint's j is the same at every q; rotation would need it per step
        self.j = float(-(n @ v_point)[0])
        if abs(self.j) < 1e-9:
            raise ValueError("the joint does not move the end effector towards the wall")

    def initial(self, q0: np.ndarray) -> np.ndarray:
        """The reference starts from no force: the slider starts clear of the wall (0,)."""
        return np.zeros(1)

    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        return np.array([wall_force]), self.k_e * self.j * qd

    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        return a_y / (self.k_e * self.j)

    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.k_e * self.j * qdd

    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd of eq. (9): one prismatic joint, j constant (Jdot_y = 0), so J_y^-1 a_y."""
        return self.joint_accel(q, a_y)

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.j * y

    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """M / (k_e j^2): eq. (42)'s divisor, M / k_e for the slider."""
        return np.diag(model.inertia(q0)) / (self.k_e * self.j**2)

    def recording_groups(self, joint_names: list[str]) -> tuple[tuple[str, ...], str, str]:
        """The `wall` group, leaves `f_e` and `f_d` (section 5.2's names)."""
        return (WALL_GROUP,), "f_e", "f_d"

    # The batch forms run every control step on a row or two: each is one compiled pass, with
    # the per-row forms' numbers (the factor k_e j is formed first, as `k_e * j * qd` does).

    def measure_rows(self, q, qd, wall_force):
        return _wall_measurement(wall_force, qd, self.k_e * self.j)

    def command_accel_rows(self, q, qd, a_y):
        return _divided(a_y, self.k_e * self.j)

    def output_accel_rows(self, q, qdd):
        return _times(self.k_e * self.j, qdd)

    def feedforward_rows(self, q, y):
        return _times(self.j, y)


@numba.njit(cache=True)
def _wall_measurement(wall_force, qd, rate):
    """(y, y'): the force (rows,) as a (rows, 1) column, and rate * qd (rows, 1)."""
    return wall_force.copy().reshape(-1, 1), rate * qd


@numba.njit(cache=True)
def _times(factor, a):
    return factor * a


@numba.njit(cache=True)
def _divided(a, divisor):
    return a / divisor


WALL_GROUP = "wall"
"""The recording's entity group of the wall-force output (and of the wall's own signals)."""
