"""The controlled output y of the normal form (eqs. 5, 6) and the maps the controller needs.

An output says how to measure y and y' from the plant, how to turn a commanded output
acceleration into joint accelerations (the inverse of J_y; `command_accel` adds what a task-space
output needs besides, -J_y^# Jdot_y qd and a null-space term), how to turn joint accelerations back
into output accelerations (J_y, used for the compensator's input J_y M^-1 (u - sat(u)), eq. 18),
which generalised force the controller feeds forward, and the output's inertia (for gains given
at force level).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dawr_mj.model import RobotModel
from dawr_mj.plant import Plant


class JointPositions:
    """y = q (eq. 6): J_y = I."""

    def __init__(self, names: list[str]):
        self.names = list(names)

    def measure(self, plant: Plant, row: int, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return q, qd

    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        return a_y

    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return qdd

    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd of eq. (9): y = q has Jdot_y = 0 and no null space, so a_y itself."""
        return self.joint_accel(q, a_y)

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        return 0.0

    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """diag M(q0): the mass each joint's force-level gain is divided by (eq. 35)."""
        return np.diag(model.inertia(q0)).copy()


class WallForce:
    """Section 5.2: y = f_e, the wall's normal contact force measured from MuJoCo's contacts.

    With pen the end effector's depth behind the wall, f_e = k_e pen, so y' = k_e j q' with
    j = d pen / dq = -n^T J_p (n the wall normal towards the robot, J_p the contact point's
    translational Jacobian). One joint: J_y = k_e j is a scalar. The wall pushes back with the
    generalised force -j f_e, which eq. (41) feeds forward as +f_e.

    The measured force is the one MuJoCo applied in the previous step, as a sampled force
    sensor would deliver it.
    """

    names = ["f_e"]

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

    def measure(self, plant: Plant, row: int, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.array([plant.wall_force(row)]), self.k_e * self.j * qd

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
