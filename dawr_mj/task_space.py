"""Task-space outputs of the normal form (eqs. 5-9): the end effector's pose, or its wall force.

The joint-space normal form of the paper (eq. 6, y = q) becomes a task-space one when the
output is a function of q with a full-row-rank Jacobian: y = phi(q), m = 6 outputs, nv >= 6
joints. With J_y = d phi / dq (m, nv) and b_y = Jdot_y qd (m,):

    y'  = J_y qd,      y'' = J_y qdd + b_y                                              (i)

The controller (`NormalFormController`, eq. 9) asks the output for the joint acceleration that
makes y'' equal the commanded a_y = y_d'' - kp e - kd e' - ki x_c. Every right inverse of J_y
does; this module takes the dynamically consistent one, J^# = M^-1 J_y^T (J_y M^-1 J_y^T)^-1,
and fills the remaining nv - m joint directions with a posture task:

    qdd_cmd = J^# (a_y - b_y) + N qdd_0,        N = I - J^# J_y,                          (ii)
    qdd_0   = -K_n (q - q_n) - D_n qd                  (posture; K_n, D_n (nv,) [1/s^2, 1/s])

so that J_y qdd_cmd + b_y = a_y exactly (J_y N = 0). The joint torque is eq. (9) with this qdd:

    u = M qdd_cmd + C qd + G          (rnea: M J^# (a_y - b_y) = J_y^T Lambda (a_y - b_y), the
                                       operational-space force mapped to the joints, Lambda =
                                       (J_y M^-1 J_y^T)^-1; M N qdd_0 = N^T M qdd_0, the posture
                                       torque filtered by the dynamically consistent projector,
                                       which moves no output)
      + F_hat(qd)                     (friction estimate, eq. 4)
      + ff                            (the wall force, fed forward: -J_c^T n f_e, `TaskSpaceWallForce`)

**The compensator's input.** With saturation the plant's acceleration is qdd = qdd_cmd -
M^-1 (u - sat(u)) (eq. 1 with the model exact), so by (i)

    y'' = a_y - J_y M^-1 (u - sat(u)):

in the error dynamics (eq. 16) the map from the torque excess to the output's acceleration is
J_y M^-1 where the joint-space case has M^-1, and eq. (18) becomes

    x_aw' = (A_p + B_p D_c) x_aw + B_p J_y M^-1 (u - sat(u)).

Adding it to the error dynamics gives eq. (31) for psi + x_aw, the twin's equation, so Theorem 1
carries over in continuous time whenever J_y, b_y, M, C, G are the plant's and d = 0. The part
of M^-1 (u - sat(u)) that J_y annihilates moves only the posture (the null space): it does not
enter the identity, and the posture of the saturated run may drift from the twin's while its
outputs and x_c follow the twin. `output_accel(q, qdd) = J_y(q) qdd` is that map; the loop
applies it to M^-1 (u - sat(u)).

**In discrete time the continuous form keeps the identity to O(h), not to round-off.** The
plant advances q by semi-implicit Euler (NOTES.md sec. 3), which is linear in q; the output is a
nonlinear function of q. Over one step, y'_(k+1) - y'_k = h a_y + r_k with r_k = (J_y(q_k+1) -
J_y(q_k)) qd_k+1 - h b_y(q_k, qd_k) = O(h^2), and y_k+1 - y_k - h y'_k+1 = O(h^2) likewise.
These residuals depend on the state, which differs between the saturated run and its twin, so
they do not cancel in psi + x_aw: per step the identity is off by O(h^2) times the difference
of the states, over a run of fixed length by O(h). For y = q (eq. 6) they vanish.

**The exact discrete form** (`timestep` given; the pose output only) makes the output obey
under semi-implicit Euler what y = q obeys, y_k+1 = y_k + h y'_k+1 and y'_k+1 = y'_k + h
(a_y - excess), so that NOTES.md sec. 3 applies word for word:

    y'_k = (y_k - y_k-1) / h,          y_k-1 = y(q_k - h qd_k)                          (iii)
    y(q_k + h qd_k + h^2 qdd_cmd) = 2 y_k - y_k-1 + h^2 a_y        (6 equations, Newton   (iv)
                                      from eq. ii's qdd_cmd, steps J^#(z) residual / h^2)
    excess_k = (y(z_k) - y(z_k - h^2 M^-1 (u - sat u))) / h^2,   z_k = q_k + h qd_k + h^2 qdd_cmd  (v)

For y = q, (iii) is qd_k itself (q_k - q_k-1 = h qd_k) and (iv), (v) are eq. (9) and M^-1 (u -
sat u): the joint-space loop is this form's special case. (v) is the secant of J_y M^-1 (u -
sat u) along the step, which it tends to as h -> 0. With the model exact and d = 0, both runs'
outputs then follow the same linear recursion and x_c equals the twin's to round-off.

Outputs, in order: three coordinates of the contact point c (the centre of the wall's contact
sphere, or a point on a link) in the task frame, and the rotation error

    y_r = 1/2 vee(E - E^T),   E = R R_0^T        (world frame; |y_r| = sin(angle) [rad-ish])

of the link's rotation R against its rotation R_0 at the initial configuration. Its rate is
y_r' = L(E) w with L(E) = 1/2 (tr(E) I - E) and w the link's angular velocity in the world frame,
and y_r'' = L(E) w' + 1/2 (tr(W E) I - W E) w with W = [w]x: exact, with no series, and L is
invertible for rotation errors below 90 degrees.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from dawr_mj.model import RobotModel
from dawr_mj.outputs import Output

_POINT_FRAME = "dawr_task_point"
TASK_DIM = 6
NEWTON_ITERATIONS = 12
NEWTON_TOLERANCE = 4.0 * np.finfo(float).eps
"""Relative residual of eq. (iv) at which the discrete form's Newton solve stops: round-off."""


def task_axes(normal: np.ndarray) -> np.ndarray:
    """Rows (n, t1, t2): the unit wall normal n (towards the robot) and two tangents, (3, 3).

    t2 is the world's up (+z) projected into the wall plane (world +x if the wall is level),
    t1 = t2 x n, so (t1, t2, n) is right-handed: for a wall facing -x, t1 = -y and t2 = +z.
    """
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    up = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    t2 = up - (up @ n) * n
    t2 /= np.linalg.norm(t2)
    t1 = np.cross(t2, n)
    return np.array([n, t1, t2])


def rotation_error(E: np.ndarray) -> np.ndarray:
    """1/2 vee(E - E^T) of a rotation E (3, 3): sin(angle) times the unit axis, (3,)."""
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


class TaskSpacePose(Output):
    """y = [A (c - o), 1/2 vee(R R_0^T - R_0 R^T)]: a point's coordinates and a link's rotation.

    `model`: the controller's model. `body`: the link [name]; `point`: (3,) the point in the
    link's frame [m]. `axes`: (3, 3) rows of the task frame in world coordinates (orthonormal),
    `origin`: (3,) its origin [m]; the outputs' names are `names` (6). `q0`: (nv,) the initial
    configuration, which fixes R_0. `posture_kp`, `posture_kd`: (nv,) [1/s^2, 1/s] and
    `posture_q`: (nv,) [rad or m] of the posture task in the null space, eq. (ii) of the module.
    `timestep`: None for the continuous normal form (eqs. i, ii), or the plant's h [s] for the
    exact discrete one (eqs. iii-v of the module docstring).
    """

    def __init__(self, model: RobotModel, *, body: str, point: np.ndarray, axes: np.ndarray,
                 origin: np.ndarray, q0: np.ndarray, posture_kp: np.ndarray, posture_kd: np.ndarray,
                 posture_q: np.ndarray, names: list[str], timestep: float | None = None):
        if model.nv < TASK_DIM:
            raise ValueError(f"a task-space output has {TASK_DIM} coordinates and needs at least "
                             f"{TASK_DIM} joints; the robot has {model.nv}")
        self.names = list(names)
        self.robot = model
        self.timestep = None if timestep is None else float(timestep)
        # A copy with a frame at the point: Pinocchio's classical acceleration of that frame is
        # then d/dt (J qd) at qdd = 0 (b_y) directly, and the shared model stays untouched.
        self.pin_model = model.model.copy()
        parent = self.pin_model.getFrameId(body)
        if parent >= self.pin_model.nframes:
            raise ValueError(f"no frame '{body}' in the model")
        link = self.pin_model.frames[parent]
        placement = link.placement * pin.SE3(np.eye(3), np.asarray(point, dtype=float))
        self.frame = self.pin_model.addFrame(
            pin.Frame(_POINT_FRAME, link.parentJoint, parent, placement, pin.FrameType.OP_FRAME)
        )
        self.pin_data = self.pin_model.createData()
        self.axes = np.array(axes, dtype=float)
        self.origin = np.array(origin, dtype=float)
        self.posture_kp = np.array(posture_kp, dtype=float)
        self.posture_kd = np.array(posture_kd, dtype=float)
        self.posture_q = np.array(posture_q, dtype=float)
        self.R0 = self._pose(np.asarray(q0, dtype=float))[1]
        self._cache: dict[tuple, object] = {}
        self._steps: dict[bytes, np.ndarray] = {}
        """q_k -> z_k: the discrete form's predicted next configuration for the last command at
        q_k (one entry per row of the current step)."""
        jac = self.jacobian(np.asarray(q0, dtype=float))
        if np.linalg.matrix_rank(jac, tol=1e-6 * max(1.0, np.abs(jac).max())) < TASK_DIM:
            raise ValueError(f"the task Jacobian at the initial configuration has rank below "
                             f"{TASK_DIM} (a singular pose): choose another robot.initial_q")

    # ---- kinematics of the point frame -----------------------------------------------------

    def _memo(self, kind: str, arrays: tuple[np.ndarray, ...], compute):
        """compute() once per (kind, exact values of arrays): one step asks for the same
        kinematics several times (measure, controller, compensator input)."""
        key = (kind, *(a.tobytes() for a in arrays))
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = compute()
        return self._cache[key]

    def _pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(c, R): the point [m] (3,) and the link's rotation (3, 3), world frame."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, q)
        placement = self.pin_data.oMf[self.frame]
        return placement.translation.copy(), placement.rotation.copy()

    def _frame_jacobian(self, q: np.ndarray) -> np.ndarray:
        """[v_c; w] = J6 qd, LOCAL_WORLD_ALIGNED: (6, nv)."""
        def compute():
            jac = pin.computeFrameJacobian(
                self.pin_model, self.pin_data, q, self.frame, pin.LOCAL_WORLD_ALIGNED
            )
            return np.reshape(jac, (6, self.robot.nv)).copy()
        return self._memo("J6", (q,), compute)

    def _geometry(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, J_y, E) of the pose output at q: (6,), (6, nv), (3, 3)."""
        def compute():
            c, R = self._pose(q)
            E = R @ self.R0.T
            jac6 = self._frame_jacobian(q)
            L = 0.5 * (np.trace(E) * np.eye(3) - E)
            y = np.concatenate([self.axes @ (c - self.origin), rotation_error(E)])
            return y, np.vstack([self.axes @ jac6[:3], L @ jac6[3:]]), E
        return self._memo("geometry", (q,), compute)

    def _bias_pose(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """b_y = Jdot_y qd of the pose output: (6,)."""
        _, _, E = self._geometry(q)
        pin.forwardKinematics(self.pin_model, self.pin_data, q, qd, np.zeros_like(q))
        acc = pin.getFrameClassicalAcceleration(
            self.pin_model, self.pin_data, self.frame, pin.LOCAL_WORLD_ALIGNED
        )
        w = self._frame_jacobian(q)[3:] @ qd
        W = pin.skew(w)
        L = 0.5 * (np.trace(E) * np.eye(3) - E)
        Ldot = 0.5 * (np.trace(W @ E) * np.eye(3) - W @ E)
        return np.concatenate([self.axes @ acc.linear, L @ acc.angular + Ldot @ w])

    # ---- what the loop and the controller ask of an output -----------------------------------
    # Subclasses change single coordinates through `_output_rows`.

    def _output_rows(self, y: np.ndarray, jac: np.ndarray, bias: np.ndarray | None):
        """Hook: turn the pose's (y, J_y, b_y) into this output's, in place on the copies it is
        given (the cached arrays are never passed). The pose output: unchanged."""
        return y, jac, bias

    def value(self, q: np.ndarray) -> np.ndarray:
        """y(q) from the kinematics alone: (6,)."""
        y, jac, _ = self._geometry(q)
        return self._output_rows(y.copy(), jac.copy(), None)[0]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J_y(q): (6, nv)."""
        y, jac, _ = self._geometry(q)
        return self._output_rows(y.copy(), jac.copy(), None)[1]

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """b_y = Jdot_y(q, qd) qd: (6,) [output units / s^2]."""
        y, jac, _ = self._geometry(q)
        return self._output_rows(y.copy(), jac.copy(), self._bias_pose(q, qd))[2]

    def initial(self, q0: np.ndarray) -> np.ndarray:
        """y at q0, where the references start: (6,)."""
        return self.value(q0)

    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        """(y, y'): y' = J_y qd (continuous form), or (y_k - y_k-1) / h (discrete form, eq. iii),
        with q_k-1 = q_k - h qd_k as semi-implicit Euler left it. (6,), (6,)."""
        y = self.value(q)
        if self.timestep is None:
            return y, self.jacobian(q) @ qd
        return y, (y - self.value(q - self.timestep * qd)) / self.timestep

    def _consistent_inverse(self, q: np.ndarray, at: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """(J^#, J_y): J^# = M(q)^-1 J_y^T (J_y M(q)^-1 J_y^T)^-1 (nv, 6) with J_y (6, nv) taken at
        `at` (default q)."""
        at = q if at is None else at

        def compute():
            jac = self.jacobian(at)
            minv_jt = np.linalg.solve(self.robot.inertia(q), jac.T)
            try:
                return minv_jt @ np.linalg.inv(jac @ minv_jt), jac
            except np.linalg.LinAlgError:
                # a singular pose (or a rotation error of 90 degrees, where L(E) is singular): the
                # command is undefined, and NaN lets the loop report the row as diverged
                return np.full_like(minv_jt, np.nan), jac
        return self._memo("inverse", (q, at), compute)

    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """J^# a_y: (nv,), the joint acceleration of a commanded output acceleration (linear part)."""
        return self._consistent_inverse(q)[0] @ a_y

    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd: (nv,). Continuous form: eq. (ii), J^# (a_y - b_y) + N qdd_0. Discrete form:
        that as the first guess of the Newton solve of eq. (iv)."""
        inverse, jac = self._consistent_inverse(q)
        posture = -self.posture_kp * (q - self.posture_q) - self.posture_kd * qd
        qdd = inverse @ (a_y - self.bias(q, qd)) + posture - inverse @ (jac @ posture)
        if self.timestep is None:
            return qdd
        h = self.timestep
        base = q + h * qd
        target = 2.0 * self.value(q) - self.value(q - h * qd) + h * h * a_y
        tolerance = NEWTON_TOLERANCE * max(1.0, float(np.abs(target).max()))
        for _ in range(NEWTON_ITERATIONS):
            z = base + h * h * qdd
            residual = self.value(z) - target
            if np.abs(residual).max() <= tolerance:
                break
            qdd = qdd - self._consistent_inverse(q, z)[0] @ residual / (h * h)
        if len(self._steps) > 64:
            self._steps.clear()
        self._steps[q.tobytes()] = base + h * h * qdd
        return qdd

    def command_accel_rows(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """`command_accel` row by row, remembering each row's predicted z_k for `output_accel`."""
        self._steps.clear()
        return super().command_accel_rows(q, qd, a_y)

    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The compensator's input map (module docstring), (6,). Continuous form: J_y(q) qdd.
        Discrete form, after `command_accel` at this q: the secant of eq. (v),
        (y(z_k) - y(z_k - h^2 qdd)) / h^2; for any other q only J_y(q) qdd can be formed."""
        z = self._steps.get(q.tobytes()) if self.timestep is not None else None
        if z is None:
            return self.jacobian(q) @ qdd
        h2 = self.timestep**2
        return (self.value(z) - self.value(z - h2 * qdd)) / h2

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """No force acts on the pose output's model: 0."""
        return 0.0

    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """1 / (J_y M^-1 J_y^T)_jj at q0: the inertia along output j alone (kg, kg m^2), (6,)."""
        jac = self.jacobian(q0)
        return 1.0 / np.einsum("ij,ji->i", jac, np.linalg.solve(model.inertia(q0), jac.T))


class TaskSpaceWallForce(TaskSpacePose):
    """Section 5.2 in task space: y = [f_e, t1, t2, rx, ry, rz] for a contact sphere on a wall.

    The first coordinate is the wall's normal force f_e = k_e pen with pen = r - n^T (c - p_w)
    the sphere's depth behind the wall (n the wall normal towards the robot, p_w a point of the
    wall, c the sphere's centre, r its radius): J_y's first row is -k_e n^T J_c and b_y's
    -k_e n^T Jdot_c qd. The other five are the pose output's (t1, t2 the tangential coordinates
    of c from `task_axes`, then the rotation error). y[0] is measured from MuJoCo's contact as a
    sampled force sensor would deliver it (the force of the previous step); y'[0] = -k_e n^T J_c qd.

    The wall pushes the robot with f_e n at the contact point, the generalised force J_c^T n f_e
    (the contact point lies on the line through c along n, so c's Jacobian gives the same torque;
    the contact is frictionless, condim 1). The controller cancels it: ff = -J_c^T n f_e with the
    measured f_e, which for the slider (n = -x) is eq. (41)'s +f_e.

    Force-level gains (eq. 42) divide by k_e / (J_y M^-1 J_y^T)_00 = Lambda_n / k_e, the hand's
    effective mass along n over k_e: M / k_e for the slider.
    """

    def __init__(self, model: RobotModel, *, stiffness: float, radius: float, wall_point: np.ndarray,
                 normal: np.ndarray, **kwargs):
        if kwargs.get("timestep") is not None:
            # eq. (iv) would predict the measured, one-step-late contact force with the model's
            # k_e pen: the two differ, and the Newton target would mix them
            raise ValueError("the exact discrete form is for task_pose: the force is measured, not computed")
        self.k_e = float(stiffness)
        self.radius = float(radius)
        axes = task_axes(normal)
        super().__init__(model, axes=axes, origin=np.asarray(wall_point, dtype=float), **kwargs)

    def _output_rows(self, y, jac, bias):
        # the pose's first coordinate is n^T (c - p_w): pen = r - that
        y[0] = self.k_e * (self.radius - y[0])
        jac[0] *= -self.k_e
        if bias is not None:
            bias[0] *= -self.k_e
        return y, jac, bias

    uses_wall_force = True

    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        """As the pose output's, with y[0] the sensed wall force [N]."""
        y, dy = super().measure(q, qd, wall_force)
        y[0] = wall_force
        return y, dy

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """-J_c^T n f_e = J_y[0]^T f_e / k_e with the measured f_e = y[0]: (nv,)."""
        return self.jacobian(q)[0] * (y[0] / self.k_e)

    def inertia(self, model: RobotModel, q0: np.ndarray) -> np.ndarray:
        """As the pose output's, with Lambda_n / k_e for the force (eq. 42), (6,)."""
        inertia = super().inertia(model, q0)
        inertia[0] *= self.k_e
        return inertia

    def initial(self, q0: np.ndarray) -> np.ndarray:
        """y at q0 with the static wall force k_e max(pen, 0): (6,)."""
        y = self.value(q0)
        y[0] = max(y[0], 0.0)
        return y
