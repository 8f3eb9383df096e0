"""Task-space outputs (dawr_mj.control.task_space): the kinematics against finite differences, the
controller's linearisation, the batched forms against a plain copy of the one-row formulas (bit for
bit), Theorem 1 to O(h) on the pose output, and section 5.2 on a Panda."""

import json

import numpy as np
import pinocchio as pin
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.control import task_space
from dawr_mj.control.task_space import TaskSpacePose, TaskSpaceWallForce, rotation_error, task_axes
from dawr_mj.errors import ScenarioError
from dawr_mj.robot.model import RobotModel
from dawr_mj.robot.registry import known_robots
from dawr_mj.robot.urdf import load_description
from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import FORCE_WALL_RUN, paper_document, shipped_document, shipped_outcome
from tests.control.numbers import same as _same

PANDA = known_robots()["panda"]
Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
RNG = np.random.default_rng(7)
Q = Q0 + RNG.uniform(-0.3, 0.3, 7)
QD = RNG.uniform(-1.0, 1.0, 7)


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_description(PANDA.urdf, locked=PANDA.locked))


def _common():
    return dict(body="panda_hand", point=np.array([0.0, 0.0, 0.1]), q0=Q0, posture_kp=np.full(7, 25.0),
                posture_kd=np.full(7, 10.0), posture_q=Q0, names=list("abcdef"))


def _outputs(model):
    pose = TaskSpacePose(model, axes=task_axes(np.array([-1.0, 0.0, 0.0])), origin=np.zeros(3), **_common())
    force = TaskSpaceWallForce(model, stiffness=5000.0, radius=0.02, wall_point=np.array([0.50371, 0.0, 0.4]),
                               normal=np.array([-1.0, 0.0, 0.0]), **_common())
    return pose, force


def test_task_axes_are_right_handed_with_the_normal_first():
    axes = task_axes(np.array([-2.0, 0.0, 0.0]))
    np.testing.assert_allclose(axes, [[-1, 0, 0], [0, -1, 0], [0, 0, 1]], atol=1e-15)
    level = task_axes(np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(level @ level.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(level[[1, 2, 0]]) == pytest.approx(1.0)  # (t1, t2, n)


def test_rotation_error_is_sin_angle_times_axis_and_its_rate_is_L_w():
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    angle = 0.7
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    E = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    np.testing.assert_allclose(rotation_error(E), np.sin(angle) * axis, atol=1e-15)
    w = np.array([0.3, -0.5, 0.2])
    W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    h = 1e-6
    rate = (rotation_error(E + h * W @ E) - rotation_error(E - h * W @ E)) / (2 * h)  # E' = W E
    np.testing.assert_allclose(rate, 0.5 * (np.trace(E) * np.eye(3) - E) @ w, atol=1e-9)


@pytest.mark.parametrize("which", [0, 1], ids=["pose", "force"])
def test_jacobian_and_bias_match_finite_differences(model, which):
    out = _outputs(model)[which]
    h = 1e-6
    fd = np.array([(out.value(Q + h * e) - out.value(Q - h * e)) / (2 * h) for e in np.eye(7)]).T
    jac = out.jacobian(Q)
    scale = np.abs(jac).max()
    np.testing.assert_allclose(jac, fd, atol=1e-8 * scale)
    # b_y = d/dt (J_y qd) along qd at qdd = 0
    fd_bias = (out.jacobian(Q + h * QD) @ QD - out.jacobian(Q - h * QD) @ QD) / (2 * h)
    np.testing.assert_allclose(out.bias(Q, QD), fd_bias, atol=1e-8 * scale)


def test_the_commanded_joint_acceleration_gives_the_commanded_output_acceleration(model):
    """J_y qdd_cmd + b_y = a_y (module eq. ii): the posture moves no output."""
    for out in _outputs(model):
        a_y = RNG.normal(size=6)
        qdd = out.command_accel(Q, QD, a_y)
        residual = out.jacobian(Q) @ qdd + out.bias(Q, QD) - a_y
        assert np.abs(residual).max() < 1e-10 * max(1.0, np.abs(out.jacobian(Q)).max())
        # and the posture does act, in the null space
        assert np.abs(qdd - out.joint_accel(Q, a_y - out.bias(Q, QD))).max() > 1e-3


def test_the_discrete_form_solves_its_step_equation_to_round_off(model):
    """Eq. (iv): y(q + h qd + h^2 qdd_cmd) = 2 y(q) - y(q - h qd) + h^2 a_y; (iii) and (v)."""
    h = 1e-3
    out = TaskSpacePose(model, axes=np.eye(3), origin=np.zeros(3), timestep=h, **_common())
    a_y = RNG.normal(size=6)
    qdd = out.command_accel(Q, QD, a_y)
    z = Q + h * QD + h * h * qdd
    target = 2 * out.value(Q) - out.value(Q - h * QD) + h * h * a_y
    assert np.abs(out.value(z) - target).max() < 1e-15
    _, dy = out.measure(Q, QD, 0.0)
    np.testing.assert_allclose(dy, (out.value(Q) - out.value(Q - h * QD)) / h, rtol=0, atol=0)
    # the secant of (v) against the tangent J_y qdd: O(h) apart
    excess = RNG.normal(size=7)
    secant = out.output_accel(Q, excess)
    tangent = out.jacobian(Q) @ excess
    assert 0 < np.abs(secant - tangent).max() < 10 * h * np.abs(tangent).max()


def test_force_feedforward_cancels_the_wall_on_the_joints(model):
    """-J_c^T n f_e: the wall pushes with J_c^T n f_e (n towards the robot)."""
    _, force = _outputs(model)
    pose = TaskSpacePose(model, axes=np.eye(3), origin=np.zeros(3), **_common())
    j_c = pose.jacobian(Q)[:3]  # rows x, y, z of the point's velocity
    n = np.array([-1.0, 0.0, 0.0])
    measured = np.array([12.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(force.feedforward(Q, measured), -j_c.T @ n * 12.0, atol=1e-12)


# ---- the batched forms against the plain one-row formulas, bit for bit ----------------------


class PlainTaskOutput:
    """The one-row formulas of `TaskSpacePose` / `TaskSpaceWallForce`, written out plainly as the
    module computed them before its batched forms (one Pinocchio call per quantity, numpy's
    `np.linalg`, `RobotModel.inertia`): the reference the fast path must equal bit for bit, the
    closed loop being chaotic enough to amplify any rounding change. It reads only the output's
    parameters, and has its own Pinocchio data."""

    def __init__(self, out: TaskSpacePose, model: RobotModel, q0: np.ndarray):
        self.out, self.model = out, model
        self.force = isinstance(out, TaskSpaceWallForce)
        self.data = out.pin_model.createData()
        self.R0 = self._pose(q0)[1]
        self.steps: dict[bytes, np.ndarray] = {}

    def _pose(self, q):
        pin.framesForwardKinematics(self.out.pin_model, self.data, q)
        placement = self.data.oMf[self.out.frame]
        return placement.translation.copy(), placement.rotation.copy()

    def _jac6(self, q):
        out = self.out
        jac = pin.computeFrameJacobian(out.pin_model, self.data, q, out.frame, pin.LOCAL_WORLD_ALIGNED)
        return np.reshape(jac, (6, self.model.nv)).copy()

    def _geometry(self, q):
        c, R = self._pose(q)
        E = R @ self.R0.T
        jac6 = self._jac6(q)
        L = 0.5 * (np.trace(E) * np.eye(3) - E)
        y = np.concatenate([self.out.axes @ (c - self.out.origin), rotation_error(E)])
        y, jac = y, np.vstack([self.out.axes @ jac6[:3], L @ jac6[3:]])
        if self.force:
            y[0] = self.out.k_e * (self.out.radius - y[0])
            jac[0] *= -self.out.k_e
        return y, jac, E

    def value(self, q):
        return self._geometry(q)[0]

    def jacobian(self, q):
        return self._geometry(q)[1]

    def bias(self, q, qd):
        _, _, E = self._geometry(q)
        out = self.out
        pin.forwardKinematics(out.pin_model, self.data, q, qd, np.zeros_like(q))
        acc = pin.getFrameClassicalAcceleration(out.pin_model, self.data, out.frame, pin.LOCAL_WORLD_ALIGNED)
        w = self._jac6(q)[3:] @ qd
        W = pin.skew(w)
        L = 0.5 * (np.trace(E) * np.eye(3) - E)
        Ldot = 0.5 * (np.trace(W @ E) * np.eye(3) - W @ E)
        bias = np.concatenate([out.axes @ acc.linear, L @ acc.angular + Ldot @ w])
        if self.force:
            bias[0] *= -out.k_e
        return bias

    def measure(self, q, qd, wall_force):
        y = self.value(q)
        h = self.out.timestep
        dy = self.jacobian(q) @ qd if h is None else (y - self.value(q - h * qd)) / h
        if self.force:
            y[0] = wall_force
        return y, dy

    def inverse(self, q, at=None):
        jac = self.jacobian(q if at is None else at)
        minv_jt = np.linalg.solve(self.model.inertia(q), jac.T)
        try:
            return minv_jt @ np.linalg.inv(jac @ minv_jt), jac
        except np.linalg.LinAlgError:
            return np.full_like(minv_jt, np.nan), jac

    def joint_accel(self, q, a_y):
        return self.inverse(q)[0] @ a_y

    def command_accel(self, q, qd, a_y):
        out = self.out
        inverse, jac = self.inverse(q)
        posture = -out.posture_kp * (q - out.posture_q) - out.posture_kd * qd
        qdd = inverse @ (a_y - self.bias(q, qd)) + posture - inverse @ (jac @ posture)
        if out.timestep is None:
            return qdd
        h = out.timestep
        base = q + h * qd
        target = 2.0 * self.value(q) - self.value(q - h * qd) + h * h * a_y
        tolerance = task_space.NEWTON_TOLERANCE * max(1.0, float(np.abs(target).max()))
        for _ in range(task_space.NEWTON_ITERATIONS):
            z = base + h * h * qdd
            residual = self.value(z) - target
            if np.abs(residual).max() <= tolerance:
                break
            qdd = qdd - self.inverse(q, z)[0] @ residual / (h * h)
        if len(self.steps) > 64:
            self.steps.clear()
        self.steps[q.tobytes()] = base + h * h * qdd
        return qdd

    def command_accel_rows(self, q, qd, a_y):
        self.steps.clear()
        return [self.command_accel(q[r], qd[r], a_y[r]) for r in range(len(q))]

    def output_accel(self, q, qdd):
        z = self.steps.get(q.tobytes()) if self.out.timestep is not None else None
        if z is None:
            return self.jacobian(q) @ qdd
        h2 = self.out.timestep**2
        return (self.value(z) - self.value(z - h2 * qdd)) / h2

    def feedforward(self, q, y):
        return self.jacobian(q)[0] * (y[0] / self.out.k_e) if self.force else 0.0


FORMS = {
    "pose": dict(axes=task_axes(np.array([-1.0, 0.0, 0.0])), origin=np.zeros(3)),
    "pose, exact discrete form": dict(axes=np.eye(3), origin=np.zeros(3), timestep=1e-3),
    "wall force": dict(stiffness=5000.0, radius=0.02, wall_point=np.array([0.50371, 0.0, 0.4]),
                       normal=np.array([-1.0, 0.0, 0.0])),
}


def _make(model, form):
    kind = TaskSpaceWallForce if form == "wall force" else TaskSpacePose
    return kind(model, **FORMS[form], **_common())


def _batch(rows, seed):
    """Random states with the cases a run meets: a row equal to another (the twin before anything
    saturates), a row with another's q but its own qd, and the run's start (q0, qd = 0: E is
    R_0 R_0^T and w = 0, where signed zeros appear)."""
    rng = np.random.default_rng(seed)
    q = Q0 + rng.uniform(-0.4, 0.4, (rows, 7))
    qd = rng.uniform(-1.5, 1.5, (rows, 7))
    q[1], qd[1] = q[0], qd[0]
    q[2] = q[0]
    q[3], qd[3] = Q0, 0.0
    a_y = rng.normal(size=(rows, 6)) * np.array([300.0, 2.0, 2.0, 2.0, 2.0, 2.0])
    return q, qd, a_y, rng.uniform(0.0, 30.0, rows), rng.normal(size=(rows, 7)) * 0.3


@pytest.mark.parametrize("form", list(FORMS))
def test_the_batched_forms_equal_the_plain_one_row_formulas_bit_for_bit(model, form):
    """What the loop calls (`*_rows`, the saturated rows a prefix) and the one-row methods the
    oracle loop calls, against `PlainTaskOutput`, over several steps of a batch."""
    out, fresh = _make(model, form), _make(model, form)
    plain = PlainTaskOutput(out, model, Q0)
    for seed in range(4):
        q, qd, a_y, f, excess = _batch(6, seed)
        y, dy = out.measure_rows(q, qd, f)
        qdd = out.command_accel_rows(q, qd, a_y)
        ff = out.feedforward_rows(q, y)
        ex = out.output_accel_rows(q[:4], excess[:4])
        plain_qdd = plain.command_accel_rows(q, qd, a_y)
        for r in range(len(q)):
            y_r, dy_r = plain.measure(q[r], qd[r], f[r])
            assert _same(y[r], y_r) and _same(dy[r], dy_r), (seed, r)
            assert _same(qdd[r], plain_qdd[r]), (seed, r)
            assert _same(ff, 0.0) if form.startswith("pose") else _same(ff[r], plain.feedforward(q[r], y_r))
            if r < 4:  # each row's own secant: its command, then its input, as the oracle asks
                plain.command_accel(q[r], qd[r], a_y[r])
                assert _same(ex[r], plain.output_accel(q[r], excess[r])), (seed, r)
        for r in range(len(q)):  # one row at a time, on an output that has seen none of them
            assert _same(fresh.value(q[r]), plain.value(q[r]))
            assert _same(fresh.jacobian(q[r]), plain.jacobian(q[r]))
            assert _same(fresh.bias(q[r], qd[r]), plain.bias(q[r], qd[r]))
            assert _same(fresh.joint_accel(q[r], a_y[r]), plain.joint_accel(q[r], a_y[r]))
            assert all(map(_same, fresh.measure(q[r], qd[r], f[r]), plain.measure(q[r], qd[r], f[r])))
            assert _same(fresh.command_accel(q[r], qd[r], a_y[r]), plain.command_accel(q[r], qd[r], a_y[r]))
            assert _same(fresh.output_accel(q[r], excess[r]), plain.output_accel(q[r], excess[r]))
            assert _same(fresh.feedforward(q[r], y[r]), plain.feedforward(q[r], y[r]))


def test_a_large_batch_of_the_discrete_form_keeps_the_one_row_forms_numbers(model):
    """70 rows, more than the 64 predicted z_k kept between one-row calls: every row of a batch
    still gets the secant of eq. (v), as each row alone would (command, then its input)."""
    out = _make(model, "pose, exact discrete form")
    plain = PlainTaskOutput(out, model, Q0)
    q, qd, a_y, f, excess = _batch(70, 11)
    y, dy = out.measure_rows(q, qd, f)
    qdd = out.command_accel_rows(q, qd, a_y)
    ex = out.output_accel_rows(q, excess)
    for r in range(len(q)):
        assert all(map(_same, (y[r], dy[r]), plain.measure(q[r], qd[r], f[r])))
        alone = plain.command_accel(q[r], qd[r], a_y[r])
        secant = plain.output_accel(q[r], excess[r])
        assert _same(qdd[r], alone) and _same(ex[r], secant), r
        assert not _same(secant, plain.jacobian(q[r]) @ excess[r]), r  # the secant, not J_y qdd


def test_the_inertia_rows_are_the_models_inertia_bit_for_bit(model):
    out, _ = _outputs(model)
    q = _batch(6, 3)[0]
    kin = out._kinematics(q)
    for r, M in enumerate(out._inertia_rows(q, kin)):
        assert _same(M, model.inertia(q[r]))


def _pose_doc(h, *, discrete, duration=1.5):
    """A task_pose move of the hand (10 cm along x and down) on a half-strength Panda: d = 0, no
    contact, eq. (4) friction compensated exactly, so only the discretisation separates the runs."""
    return {
        "name": "task_pose_theorem1", "duration": duration,
        "robot": {"name": "panda", "initial_q": Q0.tolist(), "effort_scale": 0.5},
        "plant": {"timestep": h, "integrator": "euler",
                  "friction": {"law": "eq4", "coulomb": 0.5, "viscous": 0.2}},
        "controller": {"output": "task_pose", "gains": {"level": "frequency", "wn": 15.0},
                       "task": {"discrete": discrete}},
        "reference": {"kind": "prefiltered_step", "step": [0.1, 0.0, -0.1, 0.0, 0.0, 0.0]},
        "compensators": ["none", "daw"],
    }


def _theorem1(h, *, discrete):
    outcome = run_scenario(validate_scenario(_pose_doc(h, discrete=discrete)))
    daw, none, twin = outcome.result.traces["daw"], outcome.result.traces["none"], outcome.result.twin
    assert daw.status == none.status == twin.status == "ok"
    return {
        "ratio": outcome.metrics["daw"]["J"].sum() / outcome.metrics["none"]["J"].sum(),
        "saturated": outcome.metrics["daw"]["saturated_fraction"][0],
        "xc_daw": np.abs(daw.x_c - twin.x_c).max(),
        "xc_none": np.abs(none.x_c - twin.x_c).max(),
        "psi": np.abs(daw.e + daw.x_aw[:, 0, :] - twin.e).max(),
        "dpsi": np.abs(daw.dy + daw.x_aw[:, 1, :] - twin.dy).max(),  # the same reference: e' = y' - y_d'
        "posture": np.abs(daw.q - twin.q).max(),
    }


def test_theorem1_holds_to_round_off_on_the_task_space_pose_in_the_exact_discrete_form():
    """Measured at 1 ms: J(daw) / J(none) = 8e-25, max |x_c - x_c twin| = 3e-14 (the
    uncompensated run's is 0.07), while the saturated arm's joints wander from the twin's in the
    null space, which the identity does not see."""
    run = _theorem1(1e-3, discrete=True)
    assert run["saturated"] > 0.2  # the actuators did clamp, for a third of the run
    assert run["ratio"] < 1e-12
    assert run["xc_daw"] < 1e-12 and run["xc_none"] > 0.01
    assert run["psi"] < 1e-11 and run["dpsi"] < 1e-9  # psi + x_aw replays the twin's error
    assert run["posture"] > 1e-3


def test_theorem1_holds_to_first_order_in_h_in_the_continuous_form():
    """Not round-off (module docstring: the output is nonlinear in q, the plant's step is linear
    in q): measured at 1 ms, J(daw) / J(none) = 4.6e-5 and max |x_c - x_c twin| = 4.1e-4, 0.6 %
    of the uncompensated run's; both residuals halve with h, J with h^2."""
    coarse, fine = _theorem1(1e-3, discrete=False), _theorem1(5e-4, discrete=False)
    assert coarse["saturated"] > 0.2
    assert coarse["ratio"] < 1e-4
    assert coarse["xc_daw"] < 0.01 * coarse["xc_none"]
    for key in ("xc_daw", "psi"):
        assert 1.7 < coarse[key] / fine[key] < 2.3  # first order: the discretisation, not the model
    assert 3.0 < coarse["ratio"] / fine["ratio"] < 5.0
    assert fine["xc_none"] == pytest.approx(coarse["xc_none"], rel=0.1)  # the windup itself does not shrink


# The uncompensated arm's crash is chaotic (`dawr_mj.analysis.sensitivity`): its f_e overshoot is 435 N,
# 344 N from an initial state 1e-9 of each joint's range away, 642 N under older MuJoCo releases;
# its peak |x_c| of f_e 9.8 and 11.4 N s. Bounds on it are physical floors below every one of
# these, never ratios; the compensated rows and the twin move by less than 1e-6.
NONE_OVERSHOOT_FLOOR = 100.0  # [N]
NONE_PEAK_XC_FLOOR = 5.0  # [N s]


@pytest.mark.slow
def test_force_overshoot_after_release_daw_near_the_twin_far_below_the_crash():
    """Measured: daw 4.60 N, the unsaturated twin 4.25 N; none hundreds of newtons (chaotic: see
    above; the scenario file lists the neighbouring pulls)."""
    outcome = shipped_outcome("panda_force_wall")
    f = outcome.output_names.index("f_e")
    over = {name: outcome.metrics[name]["overshoot"][f] for name in outcome.result.traces}
    twin_over = outcome.metrics["unsaturated"]["overshoot"][f]
    assert over["none"] > NONE_OVERSHOOT_FLOOR  # the uncompensated arm does wind up
    assert over["daw"] <= 1.25 * twin_over  # DAW recovers the unsaturated response (1.08 x)
    assert over["daw"] < 0.1 * NONE_OVERSHOOT_FLOOR
    window = slice(1600, 4500)  # 0.1 s into the pull until its end
    twin = outcome.result.twin
    assert twin.y[window, 0].min() > 10.0  # the unsaturated arm holds the wall through the pull
    for name, trace in outcome.result.traces.items():
        clamped = np.abs(trace.u - trace.sat_u)[window, 5] > 1e-6
        assert clamped.mean() > 0.8, name  # joint 6 saturates in every compensated run
    peak = {name: outcome.metrics[name]["peak_abs_xc"][f] for name in ("none", "daw")}
    assert peak["none"] > NONE_PEAK_XC_FLOOR  # its integrator winds up
    assert peak["daw"] < 0.2 * NONE_PEAK_XC_FLOOR  # 0.31 N s (the twin's 0.16)


@pytest.mark.slow
def test_baselines_work_through_the_task_space_excess():
    """Conditional integration and back-calculation read J_y M^-1 (u - sat u) as DAW does: their
    overshoots (7.71 N, 0.15 N) and integrators (peak |x_c| 0.57, 0.46 N s; DAW's 0.31) stay far
    below the uncompensated arm's floors (see above)."""
    outcome = shipped_outcome("panda_force_wall")
    f = outcome.output_names.index("f_e")
    for name in ("conditional", "backcalc"):
        assert outcome.result.traces[name].status == "ok"
        assert outcome.metrics[name]["overshoot"][f] <= 0.2 * NONE_OVERSHOOT_FLOOR
        assert outcome.metrics[name]["peak_abs_xc"][f] < 0.2 * NONE_PEAK_XC_FLOOR


@pytest.mark.slow
def test_the_contact_force_output_keeps_theorem1_only_approximately():
    """Measured: J of f_e with DAW 5.7e-3 N^2 s^3, not round-off (Remark 1: d with varying M; the
    hand leaves the wall; the force is measured one step late; O(h) of the continuous form), yet
    far below the uncompensated arm's (94 and 112 N^2 s^3 in two runs 1e-9 of the range apart)."""
    outcome = shipped_outcome("panda_force_wall")
    j_daw = outcome.metrics["daw"]["J"][0]
    assert 1e-4 < j_daw < 0.02


@pytest.mark.slow
def test_run_writes_metrics_figures_and_a_recording_for_the_task_output(cli_run):
    out, result = cli_run(*FORCE_WALL_RUN)  # shared: tests/sim/test_tables.py reads its tables
    assert result.returncode == 0, result.stderr
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["outputs"] == ["f_e", "t1", "t2", "rx", "ry", "rz"]
    assert list(doc["compensators"]) == ["none", "daw"]
    for name in ("metrics.json", "overlay.png", "daw.png", "recording.rrd"):
        assert (out / name).stat().st_size > 0


@pytest.mark.slow
def test_recording_holds_the_force_its_reference_and_the_saturation(tmp_path):
    import rerun.blueprint as rrb

    from dawr_mj.io.recording import RecordingLayout, build_blueprint, write_recording
    from tests.io.recording.test_recording import assert_follows, read_entities

    doc = shipped_document("panda_force_wall")  # 2.5 s of it: the recording of 7 s takes 15 s
    doc.update(duration=2.5, compensators=["none", "daw"], expect={})
    doc["disturbances"][0]["end"] = 2.0
    outcome = run_scenario(validate_scenario(doc))
    path = write_recording(outcome, tmp_path / "recording.rrd")
    entities = read_entities(path)
    daw, twin = outcome.result.traces["daw"], outcome.result.twin
    for entity, values in (("daw/f_e/y", daw.y[:, 0]), ("unsaturated/f_e/y_d", twin.y_d[:, 0]),
                           ("none/ry/y", outcome.result.traces["none"].y[:, 4]),
                           ("daw/panda_joint6/u", daw.u[:, 5]), ("daw/panda_joint6/sat_u", daw.sat_u[:, 5]),
                           ("daw/wall/f_wall", daw.f_wall)):
        assert_follows(entities, entity, daw.t, values)
    assert np.abs(daw.u[:, 5] - daw.sat_u[:, 5]).max() > 0.1  # the recording shows a clamp
    # every panel of the blueprint names entities that were logged; the joints get one tab
    blueprint = build_blueprint(RecordingLayout.of(outcome))
    views, pending = [], list(blueprint.root_container.contents)
    while pending:
        item = pending.pop()
        views.append(item) if isinstance(item, rrb.View) else pending.extend(item.contents)
    plots = [v for v in views if v.class_identifier == "TimeSeries"]
    names = {v.name for v in plots}
    assert "f_e: y vs y_d [N]" in names and "panda_joint6: u (pale) vs sat(u), limits +-u_max [N m]" in names
    assert sum(" vs sat(u)" in v.name for v in plots) == 7
    for view in plots:
        for expression in view.contents:
            assert expression in entities, f"{view.name}: {expression}"


def test_bad_task_inputs_are_scenario_errors_naming_the_field(write_scenario):
    doc = shipped_document("panda_force_wall")
    doc["controller"]["task"]["body"] = "panda_link3"
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'controller.task'" in str(err.value) and "contact sphere" in str(err.value)

    doc = shipped_document("panda_force_wall")
    doc["controller"]["task"]["posture"]["kp"] = [1.0, 2.0]
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'controller.task.posture.kp'" in str(err.value) and "list of 7" in str(err.value)

    doc = shipped_document("panda_force_wall")
    del doc["plant"]["wall"]
    doc.pop("expect")
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'plant.wall'" in str(err.value) and "task_force" in str(err.value)

    doc = shipped_document("panda_push")
    doc["controller"]["task"] = {"posture": {"kp": 4.0}}
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'controller.task'" in str(err.value) and "controller.output is 'position'" in str(err.value)

    doc = shipped_document("panda_force_wall")
    doc["controller"]["task"]["discrete"] = True
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'controller.task.discrete'" in str(err.value) and "task_pose" in str(err.value)

    doc = shipped_document("panda_force_wall")
    doc["controller"]["output"] = "task_twist"
    with pytest.raises(ScenarioError) as err:
        validate_scenario(doc, file="f.yaml")
    assert "field 'controller.output'" in str(err.value) and "task_force" in str(err.value)


def test_a_task_output_needs_six_joints():
    doc = paper_document("paper_force")
    doc["controller"]["output"] = "task_force"
    doc["controller"]["gains"] = {"level": "frequency", "wn": 15.0}
    doc["reference"]["step"] = 50.0
    doc.pop("expect")
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    assert "field 'controller.output'" in str(err.value) and "at least 6 joints" in str(err.value)


def test_force_level_gains_divide_by_the_inertia_along_each_output():
    """Eq. (42) on the arm: kp_f = K_P k_e / Lambda_n, Lambda_n = 1 / (n^T J_c M^-1 J_c^T n)."""
    doc = shipped_document("panda_force_wall")
    doc["controller"]["gains"] = {"level": "force", "kp": 10.0, "kd": 5.0, "ki": 10.0}
    doc.pop("expect")
    exp = build(validate_scenario(doc, file="f.yaml"))
    pose = TaskSpacePose(exp.model, axes=np.eye(3), origin=np.zeros(3), **_common())
    j_n = -pose.jacobian(Q0)[0]  # n = -x
    lambda_n = 1.0 / (j_n @ np.linalg.solve(exp.model.inertia(Q0), j_n))
    assert exp.gains.kp[0] == pytest.approx(10.0 * 5000.0 / lambda_n, rel=1e-12)
    assert exp.gains.kd[0] / exp.gains.kp[0] == pytest.approx(0.5, rel=1e-12)


def test_assumptions_are_checked_per_task_output():
    doc = shipped_document("panda_force_wall")
    doc["controller"]["gains"] = {"level": "acceleration", "kp": [3e4, 675, 675, 675, 1.0, 675],
                                  "kd": [300, 45, 45, 45, 1.0, 45], "ki": [1e6, 3375, 3375, 3375, 9.0, 3375]}
    doc.pop("expect")
    with pytest.raises(ScenarioError) as err:
        build(validate_scenario(doc, file="f.yaml"))
    message = str(err.value)
    assert "field 'controller.gains'" in message and "output 'ry' breaks Assumption 2" in message
    assert "'rx'" not in message


def test_a_rotation_error_of_90_degrees_makes_the_loop_report_divergence(model):
    """L(E) is singular there: the command is NaN or huge (the loop marks the row diverged, as
    `simulate` tests |u| < 1e10), not an exception out of the middle of a run."""
    from dawr_mj.conventions import HUGE

    pose, _ = _outputs(model)
    turned = Q0 + np.array([0, 0, 0, 0, 0, 0, np.pi / 2])  # the hand about its own axis
    assert np.linalg.norm(pose.value(turned)[3:]) == pytest.approx(1.0)
    qdd = pose.command_accel(turned, np.zeros(7), np.zeros(6))
    assert not np.all(np.abs(model.inverse_dynamics(turned, np.zeros(7), qdd)) < HUGE)
