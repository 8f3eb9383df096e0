"""The batched closed loop: the same steps as `simulate.simulate`, with the per-step work paid once
per batch instead of once per row.

What makes it fast, with the numbers unchanged (a test compares it with the reference loop):
- the recorded arrays are the working buffers: step k reads rows of `q[k]` and MuJoCo's results
  are copied straight into `q[k + 1]`, so recording costs no extra copies;
- the computed torque of every row is one `rneaInParallel` call on a `ModelPool`;
- `M^-1 (u - sat(u))` is solved only for rows whose actuators clamped in this step (zero
  otherwise, exactly);
- the PID and compensator arithmetic runs on (rows, m) arrays.

It covers joint-position outputs, eq. (4) friction (or none) in plant and controller, joint-force
disturbances and end-effector pushes, with the controller acting on every plant step.
`supports(exp)` says whether an experiment qualifies;
`simulate` uses it.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np
import pinocchio as pin

from dawr_mj.build import Experiment
from dawr_mj.compensators import COMPENSATORS, StepSignals
from dawr_mj.compensators.factory import make_compensator
from dawr_mj.disturbance import sample_all
from dawr_mj.friction import CoulombViscous, NoFriction
from dawr_mj.outputs import JointPositions
from dawr_mj.plant import Plant, warning_counts
from dawr_mj.trace import Trace

BATCH_SOLVE_ROWS = 4
HUGE = 1e10  # MuJoCo's mjMAXVAL: it rejects larger controls, positions and velocities
DIVERGED_CONTROL = "non-finite or huge (>= 1e10) control: the closed loop is unstable"


def _warnings(data: mujoco.MjData) -> str:
    return ", ".join(warning_counts(data))


@numba.njit(cache=True)
def _controller_terms(q, qd, ref, x_c, gains, friction, dist, e, de, accel, friction_hat, applied):
    """Per row r and joint j, the arithmetic of step k around the inverse-dynamics call.

    ref: (3, m) y_d, y_d', y_d''; gains: (3, m) kp, kd, ki; friction: (4, nv) the controller's
    f_c, sigma_2 then the plant's (eq. 4). Writes e, e', a_y (eq. 9), F_hat(qd) and the plant's
    applied force -F(qd) - d.
    """
    rows, m = q.shape
    for r in range(rows):
        for j in range(m):
            e[r, j] = q[r, j] - ref[0, j]
            de[r, j] = qd[r, j] - ref[1, j]
            accel[r, j] = ref[2, j] - gains[0, j] * e[r, j] - gains[1, j] * de[r, j] - gains[2, j] * x_c[r, j]
            v = qd[r, j]
            sgn = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            friction_hat[r, j] = friction[0, j] * sgn + friction[1, j] * v
            applied[r, j] = -(friction[2, j] * sgn + friction[3, j] * v) - dist[j]


def _eq4_parameters(law: CoulombViscous | NoFriction) -> tuple[np.ndarray | float, np.ndarray | float]:
    """(f_c, sigma_2) of eq. (4) for the kernel's friction table; zero for no friction."""
    if isinstance(law, NoFriction):
        return 0.0, 0.0
    return law.coulomb, law.viscous


def supports(exp: Experiment) -> bool:
    """Whether the batched loop implements everything this experiment uses."""
    eq4 = (CoulombViscous, NoFriction)
    return (
        isinstance(exp.output, JointPositions)
        and type(exp.plant_friction) in eq4
        and type(exp.controller.friction) in eq4
        and exp.plant.wall is None
        and exp.control_every == 1  # a control period longer than the plant's step: the plain loop
    )


def run_rows(exp: Experiment, compensators: list[str], saturated: list[bool]) -> list[Trace]:
    """Simulate one row per entry in one batch; rows of one compensator must be adjacent.

    compensators: (rows,) compensator names; saturated: (rows,) False for an unsaturated twin
    row (which runs `none`: its x_aw would stay zero anyway). Returns the traces in row order.
    """
    labels = list(compensators)
    rows, h, n, nv = len(labels), exp.timestep, exp.steps, exp.model.nv
    m = nv
    sat_rows = [r for r in range(rows) if saturated[r]]
    twin_rows = [r for r in range(rows) if not saturated[r]]
    order = sat_rows + twin_rows  # the plant puts saturated rows first
    plant = Plant(exp.plant, saturated_rows=len(sat_rows), twin_rows=len(twin_rows))
    plant.reset(exp.q0)
    datas = [None] * rows
    models = [None] * rows
    for slot, r in enumerate(order):
        datas[r], models[r] = plant.datas[slot], plant.models[slot]

    # Rows of one law are contiguous, so each law works on a slice (a view, no copies).
    groups: dict[tuple[str, bool], list[int]] = {}
    for r, label in enumerate(labels):
        groups.setdefault((label if saturated[r] else "none", saturated[r]), []).append(r)
    laws = []
    for (name, is_saturated), idx in groups.items():
        if idx != list(range(idx[0], idx[-1] + 1)):
            raise ValueError("rows of one compensator must be adjacent")
        law = (
            make_compensator(exp, name, len(idx))
            if is_saturated
            else COMPENSATORS["none"](exp.gains, len(idx))
        )
        laws.append((law, slice(idx[0], idx[-1] + 1)))
    needs_excess = any(law.needs_excess_accel for law, _ in laws)

    t = np.arange(n) * h
    reference = np.stack(exp.reference.sample(t), axis=1)  # (n, 3, m)
    dist = sample_all(exp.disturbances, t, nv)
    pushes = list(exp.wrenches)
    d_rows = np.zeros((n, rows, nv)) if pushes else None  # d per row: a push depends on the pose
    # Recorded arrays, time-major so that each step's rows are contiguous.
    q = np.zeros((n + 1, rows, nv))
    qd = np.zeros((n + 1, rows, nv))
    x_c = np.zeros((n, rows, m))
    x_aw = np.zeros((n, rows, 2, m))
    u = np.zeros((n, rows, nv))
    sat_u = np.zeros((n, rows, nv))
    q[0] = exp.q0
    accel = np.zeros((rows, nv))
    e = np.zeros((rows, m))
    de = np.zeros((rows, m))
    applied = np.zeros((rows, nv))
    excess = np.zeros((rows, nv))
    excess_accel = np.zeros((rows, m))

    pool = pin.ModelPool(exp.model.model, 1)
    n_sat = len(sat_rows)
    # From a few rows on, one batched M^-1 solve costs less than a Python loop of them (it needs
    # the saturated rows first, as the plant orders them).
    batch_solve = n_sat >= BATCH_SOLVE_ROWS and sat_rows == list(range(n_sat))
    free_pool = pin.ModelPool(exp.model.free_model, 1) if batch_solve else None
    zero_vs = np.zeros((n_sat, nv))
    free_model, free_data = exp.model.free_model, exp.model.free_data
    zero_v = np.zeros(nv)
    gains = np.stack([exp.gains.kp, exp.gains.kd, exp.gains.ki])
    friction_parameters = np.zeros((4, nv))
    friction_parameters[0:2] = _eq4_parameters(exp.controller.friction)
    friction_parameters[2:4] = _eq4_parameters(exp.plant_friction)
    length = [n] * rows
    failure: list[tuple[float, str] | None] = [None] * rows
    # Per row, the MjData arrays the loop touches: fetching a view from MjData costs more than
    # copying 7 numbers, so fetch them once.
    handles = {
        r: (
            models[r],
            datas[r],
            datas[r].ctrl,
            datas[r].qfrc_applied,
            datas[r].actuator_force,
            datas[r].qpos,
            datas[r].qvel,
        )
        for r in range(rows)
    }
    alive = dict(handles)
    friction_hat = np.zeros((rows, nv))
    # Working buffers of step k; each law reads and writes views of them, made once.
    u_now, sat_now, x_c_now = np.zeros((rows, nv)), np.zeros((rows, nv)), np.zeros((rows, m))
    law_views = [
        (
            law,
            rows_of,
            x_c_now[rows_of],
            StepSignals(
                e=e[rows_of],
                de=de[rows_of],
                x_c=x_c_now[rows_of],
                excess_accel=excess_accel[rows_of],
                u=u_now[rows_of],
                sat_u=sat_now[rows_of],
                h=h,
            ),
        )
        for law, rows_of in laws
    ]

    for k in range(n):
        qk, qdk, uk, satk = q[k], qd[k], u_now, sat_now
        _controller_terms(
            qk,
            qdk,
            reference[k],
            x_c_now,
            gains,
            friction_parameters,
            dist[k],
            e,
            de,
            accel,
            friction_hat,
            applied,
        )
        pin.rneaInParallel(1, pool, qk.T, qdk.T, accel.T, uk.T)
        uk += friction_hat
        if not np.abs(uk).max() < HUGE:  # also catches NaN
            for r in [r for r in alive if not np.all(np.abs(uk[r]) < HUGE)]:
                del alive[r]
                length[r], failure[r] = k, (k * h, DIVERGED_CONTROL)
        expected_time = (k + 1) * h
        q_next, qd_next = q[k + 1], qd[k + 1]
        if pushes:
            d_rows[k] = dist[k]
            for push in pushes:
                if push.active(t[k]):
                    for r, (model, data, *_) in alive.items():
                        wrench = push.generalized_force(model, data)  # J^T f: d = -J^T f (eq. 1)
                        d_rows[k, r] -= wrench
                        applied[r] += wrench
        for r, (model, data, ctrl, qfrc, force, qpos, qvel) in list(alive.items()):
            ctrl[:] = uk[r]
            qfrc[:] = applied[r]
            mujoco.mj_step(model, data)
            satk[r] = force
            q_next[r] = qpos
            qd_next[r] = qvel
            # MuJoCo resets a row whose state went bad, which sets its clock back; only a reset in
            # the very first step leaves the clock where it should be, so look at the counts there.
            if data.time < expected_time - 0.5 * h or (k == 0 and warning_counts(data)):
                del alive[r]
                length[r], failure[r] = k + 1, ((k + 1) * h, "MuJoCo warning: " + _warnings(data))
        np.subtract(uk, satk, out=excess)
        if needs_excess and batch_solve:
            # one call for all saturated rows; rows that did not clamp get M^-1 0 = 0
            pin.abaInParallel(1, free_pool, qk[:n_sat].T, zero_vs.T, excess[:n_sat].T, excess_accel[:n_sat].T)
        elif needs_excess:
            excess_accel[:] = 0.0
            for r in sat_rows:
                if excess[r].any():  # M^-1 0 = 0: skip the solve when nothing clamped
                    excess_accel[r] = pin.aba(free_model, free_data, qk[r], zero_v, excess[r])
        u[k], sat_u[k], x_c[k] = uk, satk, x_c_now
        for law, rows_of, x_c_view, signals in law_views:
            x_aw[k, rows_of] = law.x_aw
            x_c_view[:] = law.advance(signals)

    traces = []
    for r, label in enumerate(labels):
        cut = length[r]
        traces.append(
            Trace(
                label=label,
                saturated=saturated[r],
                t=t[:cut],
                q=q[:cut, r].copy(),
                qd=qd[:cut, r].copy(),
                y=q[:cut, r].copy(),
                dy=qd[:cut, r].copy(),
                y_d=reference[:cut, 0],
                x_c=x_c[:cut, r].copy(),
                x_aw=x_aw[:cut, r].copy(),
                u=u[:cut, r].copy(),
                sat_u=sat_u[:cut, r].copy(),
                f_wall=np.zeros(cut),
                d=dist[:cut] if d_rows is None else d_rows[:cut, r].copy(),
                status="ok" if failure[r] is None else "diverged",
                diverged_at=None if failure[r] is None else failure[r][0],
                reason="" if failure[r] is None else failure[r][1],
                output_names=list(exp.output.names),
                joint_names=list(exp.model.joint_names),
                mujoco_warnings=warning_counts(datas[r]),
            )
        )
    return traces
