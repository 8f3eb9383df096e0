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
plant advances q by semi-implicit Euler (`dawr_mj.sim.loop`), which is linear in q; the output is a
nonlinear function of q. Over one step, y'_(k+1) - y'_k = h a_y + r_k with r_k = (J_y(q_k+1) -
J_y(q_k)) qd_k+1 - h b_y(q_k, qd_k) = O(h^2), and y_k+1 - y_k - h y'_k+1 = O(h^2) likewise.
These residuals depend on the state, which differs between the saturated run and its twin, so
they do not cancel in psi + x_aw: per step the identity is off by O(h^2) times the difference
of the states, over a run of fixed length by O(h). For y = q (eq. 6) they vanish.

**The exact discrete form** (`timestep` given; the pose output only) makes the output obey
under semi-implicit Euler what y = q obeys, y_k+1 = y_k + h y'_k+1 and y'_k+1 = y'_k + h
(a_y - excess), so that the argument that keeps Theorem 1 exact for y = q (`dawr_mj.sim.loop`'s
order) applies word for word:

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

**Rows at once.** The loop asks for all rows of a batch together (`Output`'s `*_rows` forms). Each
distinct configuration costs one Pinocchio pass for the geometry (`computeFrameJacobian`, whose
joint placements also place the point frame), one for b_y (`forwardKinematics` with qdd = 0) and
one `crba`; the rest is a few numba kernels over the (rows, ...) stacks
(`dawr_mj.control.task_space_kernels`), which call numpy's own BLAS and LAPACK routines with the
arguments numpy's matmul and `np.linalg` pass them and do the elementwise steps in numpy's order of
operations, so every row gets, bit for bit, the numbers of the formulas above evaluated for it
alone with numpy (tests/control/test_task_space.py keeps a plain one-row copy of them as the
reference: the chaotic closed loop would amplify any rounding change). Equal rows (the twin and
the saturated rows before anything saturates) are computed once. One step asks for the
kinematics of each q several times (measure, controller, compensator input): they are remembered
by q's exact values.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from dawr_mj.control import task_space_kernels as kernels
from dawr_mj.control.outputs import Output
from dawr_mj.robot.model import RobotModel

_POINT_FRAME = "dawr_task_point"
TASK_DIM = 6
NEWTON_ITERATIONS = 12
NEWTON_TOLERANCE = 4.0 * np.finfo(float).eps
"""Relative residual of eq. (iv) at which the discrete form's Newton solve stops: round-off."""
KNOWN_CONFIGURATIONS = 64
"""How many configurations' kinematics an output remembers before it forgets them all."""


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


def _row(x) -> np.ndarray:
    """One row as a batch of one: (n,) -> (1, n)."""
    return np.asarray(x, dtype=float)[None]


def _matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """a[r] @ x[r] for every row: a (rows, m, n), x (rows, n) -> (rows, m), numpy's numbers."""
    out = np.empty(a.shape[:2])
    kernels.matvecs(np.ascontiguousarray(a), np.ascontiguousarray(x), out)
    return out


class _Kinematics(NamedTuple):
    """The pose kinematics at configurations q (rows, nv); row r is that of q[r]."""

    keys: list[bytes]
    """q[r].tobytes(): the exact values the rows are remembered by."""
    first: np.ndarray
    """(rows,) the first row with row r's q (r itself if none before it): equal rows are
    computed once."""
    y: np.ndarray
    """(rows, 6) the output (after the output's `_output_geometry`)."""
    jac: np.ndarray
    """(rows, 6, nv) its Jacobian J_y (likewise)."""
    jac6: np.ndarray
    """(rows, 6, nv) the point frame's Jacobian, [v_c; w] = J6 qd, LOCAL_WORLD_ALIGNED."""
    E: np.ndarray
    """(rows, 3, 3) the rotation error E = R R_0^T."""
    L: np.ndarray
    """(rows, 3, 3) L(E) = 1/2 (tr(E) I - E), y_r' = L(E) w."""

    def rows(self, start: int, stop: int) -> _Kinematics:
        """Rows start..stop - 1 (views)."""
        first = self.first[start:stop] - start
        first[first < 0] = np.flatnonzero(first < 0)
        return _Kinematics(self.keys[start:stop], first, *(field[start:stop] for field in self[2:]))


class TaskSpacePose(Output):
    """y = [A (c - o), 1/2 vee(R R_0^T - R_0 R^T)]: a point's coordinates and a link's rotation.

    `model`: the controller's model. `body`: the link [name]; `point`: (3,) the point in the
    link's frame [m]. `axes`: (3, 3) rows of the task frame in world coordinates (orthonormal),
    `origin`: (3,) its origin [m]; the outputs' names are `names` (6). `q0`: (nv,) the initial
    configuration, which fixes R_0. `posture_kp`, `posture_kd`: (nv,) [1/s^2, 1/s] and
    `posture_q`: (nv,) [rad or m] of the posture task in the null space, eq. (ii) of the module.
    `timestep`: None for the continuous normal form (eqs. i, ii), or the plant's h [s] for the
    exact discrete one (eqs. iii-v of the module docstring).

    The batch forms (`measure_rows`, `command_accel_rows`, ...) do the work; the one-row methods
    call them with one row.
    """

    def __init__(self, model: RobotModel, *, body: str, point: np.ndarray, axes: np.ndarray,
                 origin: np.ndarray, q0: np.ndarray, posture_kp: np.ndarray, posture_kd: np.ndarray,
                 posture_q: np.ndarray, names: list[str], timestep: float | None = None):
        if model.nv < TASK_DIM:
            raise ValueError(f"a task-space output has {TASK_DIM} coordinates and needs at least "
                             f"{TASK_DIM} joints; the robot has {model.nv}")
        self.names = list(names)
        self.units = ["m", "m", "m", "rad", "rad", "rad"]  # the rotation error: sin(angle) ~ rad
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
        nv = model.nv
        self._zero = np.zeros(nv)
        self._known: dict[bytes, tuple[_Kinematics, int]] = {}
        """q.tobytes() -> (kinematics, row): the configurations of the last few calls."""
        self._last: tuple[bytes, _Kinematics | None] = (b"", None)
        """The batch computed last, by its q's bytes: the loop asks for it, or its first rows, next."""
        self._step: tuple[np.ndarray, np.ndarray] | None = None
        """(q_k, z_k) of the last command (rows, nv) each: the discrete form's predicted next
        configurations, for `output_accel_rows` at those rows (or their first ones) next."""
        jac = self.jacobian(np.asarray(q0, dtype=float))
        if np.linalg.matrix_rank(jac, tol=1e-6 * max(1.0, np.abs(jac).max())) < TASK_DIM:
            raise ValueError(f"the task Jacobian at the initial configuration has rank below "
                             f"{TASK_DIM} (a singular pose): choose another robot.initial_q")

    # ---- kinematics of the point frame, for rows of configurations ----------------------------

    def _pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(c, R): the point [m] (3,) and the link's rotation (3, 3), world frame."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, q)
        placement = self.pin_data.oMf[self.frame]
        return placement.translation.copy(), placement.rotation.copy()

    def _lookup(self, q: np.ndarray) -> tuple[_Kinematics, slice]:
        """Kinematics holding those at q (rows, nv), and which of its rows they are. They are
        remembered by q's exact values: one step asks for them in `measure`, in the controller
        and for the compensator's input (the saturated rows, the batch's first)."""
        blob, last = q.tobytes(), self._last
        if last[0].startswith(blob) and blob and len(blob) % len(last[1].keys[0]) == 0:
            return last[1], slice(0, len(blob) // len(last[1].keys[0]))
        keys = [row.tobytes() for row in q]
        known = self._known.get(keys[0])
        if known is not None:
            kin, start = known
            stop = start + len(keys)
            if kin.keys[start:stop] == keys:
                return kin, slice(start, stop)
        kin = self._compute_kinematics(q, keys)
        if len(self._known) > KNOWN_CONFIGURATIONS:
            self._known.clear()
        for r in range(len(keys) - 1, -1, -1):  # of equal rows, the first is the one found
            self._known[keys[r]] = (kin, r)
        self._last = (blob, kin)
        return kin, slice(0, len(keys))

    def _kinematics(self, q: np.ndarray) -> _Kinematics:
        """The kinematics at q (rows, nv)."""
        kin, rows = self._lookup(q)
        return kin if rows.start == 0 and rows.stop == len(kin.keys) else kin.rows(rows.start, rows.stop)

    def _values(self, q: np.ndarray) -> np.ndarray:
        """y at q (rows, nv): (rows, 6), not to be written to."""
        kin, rows = self._lookup(q)
        return kin.y[rows]

    def _jacobians(self, q: np.ndarray) -> np.ndarray:
        """J_y at q (rows, nv): (rows, 6, nv), not to be written to."""
        kin, rows = self._lookup(q)
        return kin.jac[rows]

    def _compute_kinematics(self, q: np.ndarray, keys: list[bytes]) -> _Kinematics:
        """y and J_y of the module docstring ('Outputs') at q (rows, nv): y = [A (c - o),
        1/2 vee(E - E^T)], J_y = [A J_c; L(E) J_w]."""
        rows, nv = len(keys), self.robot.nv
        jac6 = np.empty((rows, 6, nv))
        placement = np.empty((rows, 4, 4))
        seen: dict[bytes, int] = {}
        first = [seen.setdefault(key, r) for r, key in enumerate(keys)]
        for r in seen.values():  # equal rows (the twin, before anything saturates): computed once
            # the Jacobian's pass computes the joints' placements: the frame's is one product more
            jac6[r] = pin.computeFrameJacobian(
                self.pin_model, self.pin_data, q[r], self.frame, pin.LOCAL_WORLD_ALIGNED
            )
            placement[r] = pin.updateFramePlacement(self.pin_model, self.pin_data, self.frame).homogeneous
        E, L = np.empty((rows, 3, 3)), np.empty((rows, 3, 3))
        y, jac = np.empty((rows, TASK_DIM)), np.empty((rows, TASK_DIM, nv))
        first = np.array(first, dtype=np.int64)
        kernels.poses(first, jac6, placement, self.R0, self.axes, self.origin, E, L, y, jac)
        self._output_geometry(y, jac)
        return _Kinematics(keys, first, y, jac, jac6, E, L)

    def _bias_rows(self, q: np.ndarray, qd: np.ndarray, kin: _Kinematics,
                   first: np.ndarray | None = None) -> np.ndarray:
        """b_y = Jdot_y qd (rows, 6) at the rows of `kin` (at q): the point's classical
        acceleration at qdd = 0 and L(E) w' + 1/2 (tr(W E) I - W E) w (module docstring).
        `first`: (rows,) each row's first row with equal q and qd, if known."""
        rows = len(kin.keys)
        acc = np.empty((rows, 6))
        qd = np.ascontiguousarray(qd)
        if first is None:
            first = kernels.equal_rows(kin.first, qd.view(np.int64))
        for r, earlier in enumerate(first.tolist()):
            if earlier != r:  # its q and qd are an earlier row's: `biases` copies that row's
                continue
            pin.forwardKinematics(self.pin_model, self.pin_data, q[r], qd[r], self._zero)
            acc[r] = pin.getFrameClassicalAcceleration(
                self.pin_model, self.pin_data, self.frame, pin.LOCAL_WORLD_ALIGNED
            ).vector
        bias = np.empty((rows, TASK_DIM))
        kernels.biases(first, kin.jac6, kin.E, kin.L, acc, qd, self.axes, bias)
        self._output_bias(bias)
        return bias

    def _crba_rows(self, q: np.ndarray, kin: _Kinematics) -> np.ndarray:
        """crba(q) (rows, nv, nv) at the distinct rows of `kin` (at q); the upper triangle holds M."""
        nv = self.robot.nv
        crba = np.empty((len(kin.keys), nv, nv))
        for r, earlier in enumerate(kin.first.tolist()):
            if earlier == r:
                crba[r] = pin.crba(self.robot.model, self.robot.data, q[r])
        return crba

    def _inertia_rows(self, q: np.ndarray, kin: _Kinematics) -> np.ndarray:
        """M(q) (rows, nv, nv) at the rows of `kin` (at q), with `RobotModel.inertia`'s numbers
        (crba, then its upper triangle mirrored)."""
        crba = self._crba_rows(q, kin)
        crba[:] = crba[kin.first]
        M = np.empty_like(crba)
        kernels.mirror_upper(crba, M)
        return M

    @staticmethod
    def _inverse_rows(M: np.ndarray, jac: np.ndarray) -> np.ndarray:
        """J^# = M^-1 J_y^T (J_y M^-1 J_y^T)^-1 (rows, nv, 6) of M (rows, nv, nv), J_y (rows, 6, nv);
        NaN rows where J_y M^-1 J_y^T is singular (`task_space_kernels.dynamic_inverses`)."""
        inverse = np.empty(M.shape[:2] + jac.shape[1:2])
        if kernels.dynamic_inverses(np.ascontiguousarray(M), np.ascontiguousarray(jac), inverse) < 0:
            raise np.linalg.LinAlgError("Singular matrix")
        return inverse

    # ---- what the loop and the controller ask of an output -----------------------------------
    # Subclasses change single coordinates through `_output_geometry` and `_output_bias`.

    def _output_geometry(self, y: np.ndarray, jac: np.ndarray) -> None:
        """Hook: turn the pose's y (rows, 6) and J_y (rows, 6, nv) into this output's, in place.
        The pose output: unchanged."""

    def _output_bias(self, bias: np.ndarray) -> None:
        """Hook: turn the pose's b_y (rows, 6) into this output's, in place. The pose: unchanged."""

    def value(self, q: np.ndarray) -> np.ndarray:
        """y(q) from the kinematics alone: (6,)."""
        return self._values(_row(q))[0].copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J_y(q): (6, nv)."""
        return self._jacobians(_row(q))[0].copy()

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """b_y = Jdot_y(q, qd) qd: (6,) [output units / s^2]."""
        q, qd = _row(q), _row(qd)
        return self._bias_rows(q, qd, self._kinematics(q))[0]

    def initial(self, q0: np.ndarray) -> np.ndarray:
        """y at q0, where the references start: (6,)."""
        return self.value(q0)

    def measure(self, q: np.ndarray, qd: np.ndarray, wall_force: float) -> tuple[np.ndarray, np.ndarray]:
        """(y, y'): y' = J_y qd (continuous form), or (y_k - y_k-1) / h (discrete form, eq. iii),
        with q_k-1 = q_k - h qd_k as semi-implicit Euler left it. (6,), (6,)."""
        y, dy = self.measure_rows(_row(q), _row(qd), _row(wall_force))
        return y[0], dy[0]

    def measure_rows(
        self, q: np.ndarray, qd: np.ndarray, wall_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """`measure` for every row: (rows, 6) twice. The discrete form's y_k-1 are computed with y_k,
        in one batch."""
        if self.timestep is None:
            kin = self._kinematics(q)
            return kin.y.copy(), _matvec(kin.jac, qd)
        rows = len(q)
        y = self._values(np.concatenate([q, q - self.timestep * qd]))
        return y[:rows].copy(), (y[:rows] - y[rows:]) / self.timestep

    def joint_accel(self, q: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """J^# a_y: (nv,), the joint acceleration of a commanded output acceleration (linear part)."""
        q = _row(q)
        kin = self._kinematics(q)
        inverse = self._inverse_rows(self._inertia_rows(q, kin), kin.jac)
        return inverse[0] @ a_y

    def command_accel(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """qdd_cmd: (nv,). Continuous form: eq. (ii), J^# (a_y - b_y) + N qdd_0. Discrete form:
        that as the first guess of the Newton solve of eq. (iv)."""
        return self._command_rows(_row(q), _row(qd), _row(a_y))[0]

    def command_accel_rows(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        """`command_accel` for every row: (rows, nv); the discrete form remembers the rows'
        predicted z_k for `output_accel_rows`."""
        return self._command_rows(q, qd, a_y)

    def _command_rows(self, q: np.ndarray, qd: np.ndarray, a_y: np.ndarray) -> np.ndarray:
        kin = self._kinematics(q)
        rows, nv = q.shape
        q, qd, a_y = np.ascontiguousarray(q), np.ascontiguousarray(qd), np.ascontiguousarray(a_y)
        same_state, same_command = kernels.state_and_command_rows(  # equal q and qd, and a_y too
            kin.first, qd.view(np.int64), a_y.view(np.int64))
        bias = self._bias_rows(q, qd, kin, same_state)
        M, inverse = np.empty((rows, nv, nv)), np.empty((rows, nv, TASK_DIM))
        qdd = np.empty((rows, nv))
        if kernels.commands(kin.first, same_command, self._crba_rows(q, kin), kin.jac, bias, q, qd, a_y,
                            self.posture_kp, self.posture_kd, self.posture_q, M, inverse, qdd) < 0:
            raise np.linalg.LinAlgError("Singular matrix")
        if self.timestep is None:
            return qdd
        h = self.timestep
        base = q + h * qd
        target = 2.0 * kin.y - self._values(q - h * qd) + h * h * a_y
        # np.fmax: Python's max(1.0, nan) is 1.0, and so is this
        tolerance = NEWTON_TOLERANCE * np.fmax(1.0, np.abs(target).max(axis=1))
        active = np.arange(len(q))  # the rows whose residual is not yet round-off
        for _ in range(NEWTON_ITERATIONS):
            step = self._kinematics(base[active] + h * h * qdd[active])
            residual = step.y - target[active]
            going = ~(np.abs(residual).max(axis=1) <= tolerance[active])
            if not going.any():
                break
            active = active[going]
            newton = _matvec(self._inverse_rows(M[active], step.jac[going]), residual[going])
            qdd[active] = qdd[active] - newton / (h * h)
        # by row, not by q: two rows may share q_k with different qd_k, hence different z_k
        self._step = (q.copy(), base + h * h * qdd)
        return qdd

    def output_accel(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The compensator's input map (module docstring), (6,). Continuous form: J_y(q) qdd.
        Discrete form, after `command_accel` at this q: the secant of eq. (v),
        (y(z_k) - y(z_k - h^2 qdd)) / h^2; for any other q only J_y(q) qdd can be formed."""
        return self.output_accel_rows(_row(q), _row(qdd))[0]

    def output_accel_rows(self, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """`output_accel` for every row: (rows, 6). The secant needs the rows of the last
        command (all of them, or its first ones, in order); for other rows only the tangent
        J_y(q) qdd can be formed."""
        step, n = self._step, len(q)
        if (
            self.timestep is None
            or step is None
            or len(step[0]) < n
            or not np.array_equal(step[0][:n], q, equal_nan=True)
        ):
            return _matvec(self._jacobians(q), qdd)
        h2 = self.timestep**2
        z_k = step[1][:n]
        return (self._values(z_k) - self._values(z_k - h2 * qdd)) / h2

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """No force acts on the pose output's model: 0."""
        return 0.0

    def feedforward_rows(self, q: np.ndarray, y: np.ndarray) -> np.ndarray | float:
        """`feedforward` for every row: 0."""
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
        self.units = ["N", *self.units[1:]]  # f_e, then the tangential position and the rotation

    def _output_geometry(self, y: np.ndarray, jac: np.ndarray) -> None:
        # the pose's first coordinate is n^T (c - p_w): pen = r - that
        kernels.wall_force_rows(y, jac, self.k_e, self.radius)

    def _output_bias(self, bias: np.ndarray) -> None:
        bias[:, 0] *= -self.k_e

    def measure_rows(
        self, q: np.ndarray, qd: np.ndarray, wall_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """As the pose output's, with y[:, 0] the sensed wall force [N]."""
        y, dy = super().measure_rows(q, qd, wall_force)
        y[:, 0] = wall_force
        return y, dy

    def feedforward(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """-J_c^T n f_e = J_y[0]^T f_e / k_e with the measured f_e = y[0]: (nv,)."""
        return self.feedforward_rows(_row(q), _row(y))[0]

    def feedforward_rows(self, q: np.ndarray, y: np.ndarray) -> np.ndarray:
        """`feedforward` for every row: (rows, nv)."""
        out = np.empty(q.shape)
        kernels.wall_feedforwards(self._jacobians(q), np.ascontiguousarray(y), self.k_e, out)
        return out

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
