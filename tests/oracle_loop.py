"""The test oracle: a deliberately plain closed loop, one row at a time, every step spelled out.

It is not a production path. The batched loop (`dawr_mj.sim.loop`) is compared against it on every
kind of scenario, the way MuJoCo tests `rollout` against a Python loop. Rows: row i < n runs
compensator i with the saturating actuators; the last row is the twin. Per step k, for every row
(the order that keeps Theorem 1 exact, as `dawr_mj/sim/loop.py`'s):

1. sense q_k, qd_k and the wall force with the row's own copy of the sensors (a fresh copy per
   row, so the rows see the same realisation of the noise because they share the seed); measure
   y_k, y'_k from them; error e_k, e'_k against the shared reference samples;
2. u_k from eq. (9), its a_y first corrected by a law that changes the plant input; plant forces
   -F(qd_k) (friction law, advancing its own state if it has one) and -d(t_k) (eq. 1): joint
   forces, and end-effector pushes J(q_k)^T f from the row's own q_k;
3. on a saturated row with the `scale` saturation policy, u_k is scaled into the limits
   (`_scaled`, one joint at a time); the row's drives, if the scenario has drive dynamics, turn
   that (or u_k clamped, on a saturated row with `clip`) into the ctrl, one joint at a time
   (`_drive_step`); MuJoCo steps the row (semi-implicit Euler) and applies sat(ctrl);
4. the compensator advances x_c and its own state with the step-k values.

It shares with the batched loop only the per-row objects (plant, output, controller, laws, friction
law) and the drives' parameters, and differs from it in everything a batch changes: no batched
Pinocchio calls, no working buffers, MuJoCo's warnings read directly instead of the batched
loop's clock rule.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from dawr_mj.builders.laws import make_compensator
from dawr_mj.compensators import COMPENSATORS, Compensator, StepSignals
from dawr_mj.control.actuation import ActuatorDynamics
from dawr_mj.conventions import DIVERGED_CONTROL, HUGE, TWIN
from dawr_mj.plant.disturbances import sample_all
from dawr_mj.plant.mujoco_plant import Plant, warning_counts
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.trace import RunResult, Trace

_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


def _contact_force(plant: Plant, row: int) -> float:
    """The normal force of the row's contacts [N], summed from MuJoCo's contact list (the loop
    reads the plant's contact sensor instead)."""
    data, force, total = plant.datas[row], np.zeros(6), 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(plant.models[row], data, i, force)
        total += force[0]
    return total


def _scaled(u: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """The `scale` saturation of one row, spelled out: r, the largest |u_j| / limit_j (at least 1);
    the joint that sets r (if r > 1) exactly at its limit, every other one divided by r (and kept
    within its limit against the division's rounding)."""
    r = 1.0
    for j in range(u.size):
        r = max(r, abs(u[j]) / limit[j])
    out = np.zeros(u.size)
    for j in range(u.size):
        if r > 1.0 and abs(u[j]) / limit[j] == r:
            out[j] = limit[j] if u[j] > 0 else -limit[j]
        else:
            out[j] = min(max(u[j] / r, -limit[j]), limit[j])
    return out


def _drive_step(drive: ActuatorDynamics, tau: np.ndarray, u: np.ndarray, *, saturated: bool, first: bool):
    """One plant step of one row's drives, in place on tau (nv,), joint by joint: the reference
    clamped on a saturated row (already scaled with the `scale` policy, so the clamp keeps it),
    tau_-1 = the first reference, then the lag and the rate limit."""
    for j in range(u.size):
        limit = drive.effort_limit[j]
        target = min(max(u[j], -limit), limit) if saturated else u[j]
        if first:
            tau[j] = target
        new = target if drive.alpha is None else tau[j] + drive.alpha[j] * (target - tau[j])
        if drive.max_step is not None:
            new = min(max(new, tau[j] - drive.max_step[j]), tau[j] + drive.max_step[j])
        tau[j] = new


def simulate_oracle(exp: Experiment, compensators: list[str] | None = None) -> RunResult:
    """The plain loop, called as `dawr_mj.sim.loop.simulate`: one row at a time, every step as the
    module docstring lists it; with a control period longer than the plant's step
    (`Experiment.control_every` > 1) steps 1, 2 and 4 run every `control_every` plant steps and u
    is held in between."""
    names = list(compensators or exp.scenario.compensator_names)
    rows = len(names) + 1
    plant = Plant(exp.plant, saturated_rows=len(names), twin_rows=1, stepping="rows")
    plant.reset(exp.q0)
    laws: list[Compensator] = [make_compensator(exp, n, 1) for n in names]
    laws.append(COMPENSATORS["none"](exp.gains, 1))

    h, n, nv = exp.timestep, exp.steps, exp.model.nv
    m = len(exp.output.names)
    t = np.arange(n) * h
    y_d, dy_d, ddy_d = exp.reference.sample(t)
    dist = sample_all(exp.disturbances, t, nv)
    friction = exp.plant_friction
    z = [friction.initial_state(nv) for _ in range(rows)]
    sensors = [copy.deepcopy(exp.sensing) for _ in range(rows)]
    for sensor in sensors:
        sensor.reset(1, nv)
    sensed = [None] * rows  # the held measurement (q, qd, f) of each row

    rec = {
        "q": np.zeros((rows, n, nv)),
        "qd": np.zeros((rows, n, nv)),
        "y": np.zeros((rows, n, m)),
        "dy": np.zeros((rows, n, m)),
        "x_c": np.zeros((rows, n, m)),
        "x_aw": np.zeros((rows, n, 2, m)),
        "u": np.zeros((rows, n, nv)),
        "sat_u": np.zeros((rows, n, nv)),
        "f_wall": np.zeros((rows, n)),
        "d": np.zeros((rows, n, nv)),
    }
    x_c = np.zeros((rows, m))
    alive = [True] * rows
    length = [n] * rows
    failure: list[tuple[float, str] | None] = [None] * rows
    controller, output, model = exp.controller, exp.output, exp.model
    # Multi-rate: the controller acts on step k when k is a multiple of `every`, and u is held
    # (zero-order hold) for `every` plant steps; the compensator is advanced once per control
    # step, by the control period, with the values latched then, at the end of the hold, so that
    # x_c[k] is always the state behind u[k]. With every == 1 this is the order listed above.
    every, period = exp.control_every, exp.control_period
    held_u = [np.zeros(nv) for _ in range(rows)]
    drive = exp.actuation if isinstance(exp.actuation, ActuatorDynamics) else None
    tau = [np.zeros(nv) for _ in range(rows)]  # each row's drive forces
    latched: list[StepSignals | None] = [None] * rows
    scale, limit = exp.scenario.plant.saturation.policy == "scale", exp.plant.effort_limit

    for k in range(n):
        tick, hold_ends = k % every == 0, k % every == every - 1
        for r in range(rows):
            if not alive[r]:
                continue
            d = plant.datas[r]
            q, qd = d.qpos.copy(), d.qvel.copy()
            wall_force = _contact_force(plant, r) if exp.plant.wall is not None else 0.0
            y, dy = output.measure(q, qd, wall_force)  # the true output, recorded
            if tick:
                q_s, qd_s, f_s = sensors[r].measure(k // every, q[None], qd[None], np.array([wall_force]))
                sensed[r] = (q_s[0].copy(), qd_s[0].copy(), float(f_s[0]))
                q_s, qd_s, f_s = sensed[r]
                y_s, dy_s = output.measure(q_s, qd_s, f_s)
                e, de = y_s - y_d[k], dy_s - dy_d[k]
                a_y = controller.output_accel_command(e, de, ddy_d[k], x_c[r])
                if laws[r].corrects_command:
                    laws[r].correct_accel(a_y[None])  # a view: corrected in place
                held_u[r] = controller.force(q_s, qd_s, y_s, a_y)
            u = held_u[r]
            if not (np.all(np.abs(u) < HUGE) and np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                alive[r], length[r], failure[r] = False, k, (k * h, DIVERGED_CONTROL)
                continue
            disturbance = dist[k].copy()  # d of eq. (1) at step k, for this row
            for push in exp.wrenches:
                if push.active(t[k]):
                    disturbance -= push.generalized_force(plant.models[r], d)
            friction_force, z[r] = friction.plant_force(qd, z[r], h)
            command = _scaled(u, limit) if scale and r < len(names) else u
            if drive is None:
                d.ctrl[:] = command
            else:
                _drive_step(drive, tau[r], command, saturated=r < len(names), first=k == 0)
                d.ctrl[:] = tau[r]
            d.qfrc_applied[:] = -friction_force - disturbance
            mujoco.mj_step(plant.models[r], d)
            bad = [w for w in _WARNINGS if d.warning[w].number > 0]
            sat_u = d.actuator_force.copy()
            law = laws[r]
            if tick:
                excess = u - sat_u
                q_s = sensed[r][0]
                if drive is not None and drive.compensator_input == "clamp":
                    excess = u - (_scaled(u, limit) if scale else np.clip(u, -limit, limit))
                excess_accel = (
                    output.output_accel(q_s, model.inverse_inertia_times(q_s, excess))
                    if law.needs_excess_accel
                    else np.zeros(m)
                )
                latched[r] = StepSignals(
                    e=e[None],
                    de=de[None],
                    x_c=x_c[r][None],
                    excess_accel=np.atleast_1d(excess_accel)[None],
                    u=u[None],
                    sat_u=sat_u[None],
                    h=period,
                )
            rec["q"][r, k], rec["qd"][r, k], rec["y"][r, k], rec["dy"][r, k] = q, qd, y, dy
            rec["x_c"][r, k], rec["x_aw"][r, k] = x_c[r], law.x_aw[0]
            rec["u"][r, k], rec["sat_u"][r, k], rec["d"][r, k] = u, sat_u, disturbance
            rec["f_wall"][r, k] = _contact_force(plant, r) if exp.plant.wall is not None else 0.0
            if hold_ends:
                x_c[r] = law.advance(latched[r])[0]
            if bad:
                reason = "MuJoCo warning: " + ", ".join(mujoco.mjtWarning(w).name for w in bad)
                alive[r], length[r], failure[r] = False, k + 1, ((k + 1) * h, reason)

    labels = names + [TWIN]
    traces = {}
    for r, label in enumerate(labels):
        cut = length[r]
        traces[label] = Trace(
            label=label,
            saturated=r < len(names),
            t=t[:cut],
            q=rec["q"][r, :cut],
            qd=rec["qd"][r, :cut],
            y=rec["y"][r, :cut],
            dy=rec["dy"][r, :cut],
            y_d=y_d[:cut],
            x_c=rec["x_c"][r, :cut],
            x_aw=rec["x_aw"][r, :cut],
            u=rec["u"][r, :cut],
            sat_u=rec["sat_u"][r, :cut],
            f_wall=rec["f_wall"][r, :cut],
            d=rec["d"][r, :cut],
            status="ok" if failure[r] is None else "diverged",
            diverged_at=None if failure[r] is None else failure[r][0],
            reason="" if failure[r] is None else failure[r][1],
            output_names=list(exp.output.names),
            joint_names=list(exp.model.joint_names),
            mujoco_warnings=warning_counts(plant.datas[r]),
        )
    twin = traces.pop(TWIN)
    return RunResult(
        scenario=exp.scenario, traces=traces, twin=twin, release_time=exp.release_time, timestep=h
    )
