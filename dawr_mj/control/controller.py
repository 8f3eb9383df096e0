"""The feedback-linearising controller in normal form, eqs. (5)-(9), with the PID of section 5."""

from __future__ import annotations

import numpy as np

from dawr_mj.control.gains import PidGains
from dawr_mj.plant.friction import CoulombViscous, NoFriction
from dawr_mj.robot.model import RobotModel


class NormalFormController:
    """Eq. (9) with alpha of eq. (5), in joint coordinates:

        u = M(q) qdd_cmd + C(q, qd) qd + G(q) + F_hat(qd) + ff,
        a_y = y_d'' - kp e - kd e' - ki x_c          (beta + D_c psi + C_c x_c)
        qdd_cmd = J_y^-1 a_y     (the output's `command_accel`; a task-space output adds
                                  -J^# Jdot_y qd and a null-space posture, dawr_mj.control.task_space)

    The first three terms are one inverse-dynamics call, rnea(q, qd, qdd_cmd). F_hat is the
    controller's friction estimate (eq. 4 with `+sigma_2 qd`: eq. 9 cancels the friction of eq. 1,
    as eq. 41 has it; eq. 34 as printed has `-`, with which the loop is not linearised) and `ff` the
    output's feedforward (the wall force for section 5.2, eq. 41).
    """

    def __init__(self, model: RobotModel, output, gains: PidGains, friction: CoulombViscous | NoFriction):
        self.model = model
        self.output = output
        self.gains = gains
        self.friction = friction

    def output_accel_command(
        self, e: np.ndarray, de: np.ndarray, ydd_d: np.ndarray, x_c: np.ndarray
    ) -> np.ndarray:
        """a_y = y_d'' - kp e - kd e' - ki x_c: (..., m)."""
        g = self.gains
        return ydd_d - g.kp * e - g.kd * de - g.ki * x_c

    def force(self, q: np.ndarray, qd: np.ndarray, y: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """u of eq. (9) for one row: (nv,)."""
        qdd = self.output.command_accel(q, qd, a_y)
        return (
            self.model.inverse_dynamics(q, qd, qdd) + self.friction.force(qd) + self.output.feedforward(q, y)
        )

    def force_rows(
        self, q: np.ndarray, qd: np.ndarray, y: np.ndarray, a_y: np.ndarray, out: np.ndarray
    ) -> None:
        """u of eq. (9) for every row, into out (rows, nv): one batched inverse-dynamics call,
        then the friction estimate and the feedforward; the same numbers as `force` per row."""
        qdd = self.output.command_accel_rows(q, qd, a_y)
        self.model.inverse_dynamics_rows(q, qd, np.ascontiguousarray(qdd), out)
        self.friction.add_force(qd, out)
        feedforward = self.output.feedforward_rows(q, y)
        if isinstance(feedforward, np.ndarray):  # most outputs feed nothing forward
            out += feedforward
