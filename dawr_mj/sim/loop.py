"""The closed loop, written once: every compensator's saturated run and the unsaturated twin are
rows of one batch, stepped together, and in a sweep those of several points (`RowBatch`:
`dawr_mj.sim.row_batch` says which law and which point each row runs, and what differs per row).

Saturated rows run their compensator on the saturating actuators; twin rows run the same
controller on actuators that do not clamp (their x_aw stays zero since u = sat(u)). Every
per-step array has a leading row axis. Per step k, for all rows at once, in this order (with the plant's
semi-implicit Euler step, it keeps Theorem 1 exact in discrete time):

1. sense (every `control_every` plant steps, held in between): the controller's measurements
   of q_k, qd_k and the wall force (`dawr_mj.control.sensing`);
2. control (at the same steps; u is held in between, a zero-order hold):
   y_k, y'_k from the output (`dawr_mj.control.outputs.Output`), e_k, e'_k against the shared reference
   samples, a_y (with the correction of a law that changes the plant input,
   `Compensator.correct_accel`) and u_k of eq. (9), with each row's gains, one inverse-dynamics
   call for the rows of each distinct controller model;
3. actuate: the held u_k through the drives to MuJoCo's ctrl, every plant step
   (`dawr_mj.control.actuation`: unchanged, or lagged and rate-limited; with the `scale` saturation
   policy the saturated rows' u_k is scaled into the limits first, `dawr_mj.control.saturation`);
4. plant forces: -F(qd_k) of the friction law and -d(t_k) of eq. (1), each row's parameters
   (`dawr_mj.plant.forces`);
5. MuJoCo steps each row (semi-implicit Euler) and applies sat(ctrl) (sat(u_k) without drive
   dynamics; its clamp finds nothing to clamp in a scaled ctrl);
6. compensate: at the end of a hold, each law advances x_c and its own state with the values of
   the control step (u_k - sat(u_k) through J_y M^-1, eq. 18's input, with the sat(u_k) that
   `Actuation.latch` states).

A row whose command is huge or not finite, or whose MuJoCo state went bad, stops there; it keeps
what it recorded up to then and the trace says when and why (status `diverged`). A law that
raises or gives back what is not x_c ends its own rows the same way, with status `failed`
(`dawr_mj.sim.law_calls`, which makes every call into a law); the other rows run on unchanged.

The recorded arrays are the working buffers (time-major, so that each step's rows are
contiguous): step k reads row views of `q[k]`, and MuJoCo's results are copied straight into
`q[k + 1]`. A plain one-row-at-a-time loop in the tests (`tests/oracle_loop.py`) is the
reference this one is compared against.
"""

from __future__ import annotations

import numba
import numpy as np

from dawr_mj.compensators import StepSignals
from dawr_mj.conventions import DIVERGED_CONTROL, control_is_huge
from dawr_mj.plant.forces import PlantForces
from dawr_mj.plant.mujoco_plant import Plant
from dawr_mj.sim.law_calls import LawCalls
from dawr_mj.sim.progress import Progress
from dawr_mj.sim.row_batch import RowBatch
from dawr_mj.sim.trace import Trace

PROGRESS_UPDATES = 200
"""How many times per run `run_rows` tells a `progress` the simulated time (the display throttles)."""


@numba.njit(cache=True)
def _pid(y, dy, ref, x_c, gains, e, de, a_y):
    """e = y - y_d, e' = y' - y_d' and a_y = y_d'' - kp e - kd e' - ki x_c (eq. 9), per row r and
    output j. ref: (3, m) y_d, y_d', y_d''; gains: (rows, 3, m) each row's kp, kd, ki; the rest
    (rows, m)."""
    rows, m = y.shape
    for r in range(rows):
        g = gains[r]
        for j in range(m):
            e[r, j] = y[r, j] - ref[0, j]
            de[r, j] = dy[r, j] - ref[1, j]
            a_y[r, j] = ref[2, j] - g[0, j] * e[r, j] - g[1, j] * de[r, j] - g[2, j] * x_c[r, j]


class Record:
    """The recorded arrays of one batch, time-major so that each step's rows are contiguous; they
    are also the loop's working buffers (no copies per step). Shapes below: n steps, rows, nv
    joints, m outputs.

    q0: (rows, nv) or (nv,), each row's initial q (sample 0). q, qd: (n + 1, rows, nv): MuJoCo
    writes step k's result into sample k + 1, which step k + 1 reads. y, dy: (n, rows, m), or
    None for a joint-position output (y = q). x_c (n, rows, m), x_aw (n, rows, 2, m), u and sat_u
    (n, rows, nv), d (n, rows, nv) (filled by the plant forces), f_wall (n, rows) or None without
    a wall. With `measured`, the controller's held measurements too: q_measured, qd_measured
    (n, rows, nv) and f_wall_measured (n, rows).
    """

    def __init__(self, *, n: int, rows: int, nv: int, m: int, q0: np.ndarray, joint_output: bool,
                 wall: bool, d: np.ndarray, measured: bool = False):
        self.q = np.zeros((n + 1, rows, nv))
        self.qd = np.zeros((n + 1, rows, nv))
        self.q[0] = q0
        self.y = None if joint_output else np.zeros((n, rows, m))
        self.dy = None if joint_output else np.zeros((n, rows, m))
        self.x_c = np.zeros((n, rows, m))
        self.x_aw = np.zeros((n, rows, 2, m))
        self.u = np.zeros((n, rows, nv))
        self.sat_u = np.zeros((n, rows, nv))
        self.d = d
        self.f_wall = np.zeros((n, rows)) if wall else None
        self.measured = (
            (np.zeros((n, rows, nv)), np.zeros((n, rows, nv)), np.zeros((n, rows))) if measured else None
        )
        self.length = [n] * rows
        """Steps each row ran: n, or the step at which it ended."""
        self.failure: list[tuple[float, str, str] | None] = [None] * rows
        """(time [s], reason, status) for a row that ended early."""
        self.live = np.ones(rows, dtype=bool)
        """Whether each row still runs."""

    def end(self, row: int, steps: int, h: float, reason: str, status: str = "diverged") -> None:
        """Row `row` ended after `steps` recorded steps of h [s], for `reason`: `diverged` (the
        closed loop or the plant) or `failed` (its law)."""
        self.length[row], self.failure[row] = steps, (steps * h, reason, status)
        self.live[row] = False

    def _measured_row(self, r: int, cut: int) -> tuple[np.ndarray, ...] | None:
        return None if self.measured is None else tuple(a[:cut, r].copy() for a in self.measured)

    def traces(self, *, labels, saturated, t, y_d, output_names, joint_names, plant: Plant,
               output_units=(), joint_units=()) -> list[Trace]:
        """One `Trace` per row (copies, cut at each row's length), in row order."""
        traces = []
        for r, label in enumerate(labels):
            cut, failure = self.length[r], self.failure[r]
            traces.append(
                Trace(
                    label=label,
                    saturated=saturated[r],
                    t=t[:cut],
                    q=self.q[:cut, r].copy(),
                    qd=self.qd[:cut, r].copy(),
                    y=(self.q if self.y is None else self.y)[:cut, r].copy(),
                    dy=(self.qd if self.dy is None else self.dy)[:cut, r].copy(),
                    y_d=y_d[:cut],
                    x_c=self.x_c[:cut, r].copy(),
                    x_aw=self.x_aw[:cut, r].copy(),
                    u=self.u[:cut, r].copy(),
                    sat_u=self.sat_u[:cut, r].copy(),
                    f_wall=np.zeros(cut) if self.f_wall is None else self.f_wall[:cut, r].copy(),
                    d=self.d[:cut, r].copy(),
                    measured=self._measured_row(r, cut),
                    status="ok" if failure is None else failure[2],
                    diverged_at=None if failure is None else failure[0],
                    reason="" if failure is None else failure[1],
                    output_names=list(output_names),
                    joint_names=list(joint_names),
                    mujoco_warnings=plant.warnings(r),
                    output_units=list(output_units),
                    joint_units=list(joint_units),
                )
            )
        return traces


def run_rows(batch: RowBatch, *, progress: Progress | None = None) -> list[Trace]:
    """Simulate the rows of `batch` (`builders.rows.rows_of` for one experiment's, `row_batch.stack_points`
    for several points'); see the module docstring.

    progress: told the simulated time t [s] (`Progress.simulated`) every 1 / `PROGRESS_UPDATES`
    of the run and once at its end; without one the loop pays one integer comparison per step.
    Returns the traces in row order.
    """
    exp, labels, saturated = batch.base, batch.labels, batch.saturated
    rows, h, n, nv = batch.rows, exp.timestep, exp.steps, exp.model.nv
    output, controller, model = exp.output, batch.controller, batch.model
    m = len(output.names)
    n_sat = sum(saturated)
    # end-effector pushes are applied through each row's own MjData (mj_applyFT)
    plant = Plant(
        exp.plant,
        saturated_rows=n_sat,
        twin_rows=rows - n_sat,
        compiled=exp.compiled_plant,
        stepping="rows" if exp.wrenches else "auto",
        row_models=batch.plant_models,
    )
    plant.reset(batch.q0)
    laws = batch.laws
    needs_excess = any(law.needs_excess_accel for law, _ in laws)
    sensing, actuation = exp.sensing, exp.actuation
    sensing.reset(rows, nv)
    actuation.reset(rows, nv, n_sat)
    t = np.arange(n) * h
    forces = PlantForces(batch.plant_friction, batch.row_disturbances, batch.row_wrenches, t, nv)
    forces.reset(rows, nv)
    reference = np.stack(exp.reference.sample(t), axis=1)  # (n, 3, m)
    gains = batch.gains
    every, period = exp.control_every, exp.control_period

    joint_output = output.is_joint_position
    wall = exp.plant.wall is not None
    rec = Record(n=n, rows=rows, nv=nv, m=m, q0=batch.q0, joint_output=joint_output, wall=wall, d=forces.d,
                 measured=sensing.records)
    q, qd, measured = rec.q, rec.qd, rec.measured

    # Working buffers of a control step; each law reads and writes views of them, made once.
    e, de, a_y = np.zeros((rows, m)), np.zeros((rows, m)), np.zeros((rows, m))
    x_c = np.zeros((rows, m))
    u = np.zeros((rows, nv))
    sat_tick = np.zeros((rows, nv))  # sat(u) of the control step, latched for the laws
    excess = np.zeros((rows, nv))
    excess_accel = np.zeros((rows, m))
    # y = q: J_y = I, so M^-1 (u - sat(u)) is solved straight into excess_accel
    minv_excess = excess_accel if joint_output else np.zeros((rows, nv))
    applied = np.zeros((rows, nv))
    f_now = np.zeros(rows)  # the wall force MuJoCo applied in the last step (its sensor's reading)
    wall_now = f_now if wall else None  # the steps' readings go straight into f_now
    if wall:
        plant.wall_forces(range(rows), f_now)
    # the saturated rows' views, made once (twin rows withhold nothing: u = sat(u))
    excess_sat = excess[:n_sat]
    minv_excess_sat, excess_accel_sat = minv_excess[:n_sat], excess_accel[:n_sat]
    signals = StepSignals(e=e, de=de, x_c=x_c, excess_accel=excess_accel, u=u, sat_u=sat_tick, h=period)
    names = [labels[r.start] if saturated[r.start] else law.name for law, r in laws]  # a twin row runs none
    calls = LawCalls(laws, signals, names, a_y, h)
    alive = list(range(rows))

    def fail(failures: list[tuple[slice, int, str]]) -> None:
        """End the live rows of each failed law where it failed."""
        for law_rows, step, reason in failures:
            for r in range(rows)[law_rows]:
                if rec.live[r]:
                    alive.remove(r)
                    rec.end(r, step, h, reason, status="failed")

    report_every = max(1, n // PROGRESS_UPDATES)
    next_report = report_every if progress is not None else n  # n: never, k < n

    # Rows that ended keep being computed (on zero states, unused) until the batch ends; numpy's
    # overflow warnings from them would be noise: the divergence rule judges the live rows.
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(n):
            if k == next_report:
                progress.simulated(k * h)
                next_report += report_every
            tick, hold_ends = k % every == 0, k % every == every - 1
            qk, qdk = q[k], qd[k]
            # 1. sense (held until the next control step)
            if tick:
                q_s, qd_s, f_s = sensing.measure(k // every, qk, qdk, f_now)
            if measured is not None:
                measured[0][k], measured[1][k], measured[2][k] = q_s, qd_s, f_s
            # 2. control
            if tick:
                y, dy = output.measure_rows(q_s, qd_s, f_s)
                _pid(y, dy, reference[k], x_c, gains, e, de, a_y)
                if calls.commanding and (failures := calls.correct_accel(k)):  # its plant-input correction
                    fail(failures)
                controller.force_rows(q_s, qd_s, y, a_y, u)
                if control_is_huge(u):  # rows that ended still compute: their q stays at zero
                    huge = [r for r in alive if control_is_huge(u[r])]
                    if failures := calls.blame(huge, k):  # a NaN a law left in x_c or a_y: its failure
                        fail(failures)
                    for r in huge:
                        if rec.live[r]:
                            alive.remove(r)
                            rec.end(r, k, h, DIVERGED_CONTROL)
            if not joint_output:  # the true output is recorded, at every step
                rec.y[k], rec.dy[k] = (
                    (y, dy) if tick and not sensing.records else output.measure_rows(qk, qdk, f_now)
                )
            # 3. actuate, 4. plant forces, 5. MuJoCo
            ctrl = actuation.command(k, u)
            forces.apply(k, qdk, plant, alive, h, applied)
            stepped = plant.step_rows(alive, ctrl, applied, q[k + 1], qd[k + 1], rec.sat_u[k], k, h, wall_now)
            for r, reason in stepped:
                alive.remove(r)
                rec.end(r, k + 1, h, reason)
            if wall:
                rec.f_wall[k] = f_now
            # 6. compensate
            if tick:  # sat(u) as the laws see it: the drives' model of it for the saturated rows
                actuation.latch(u, rec.sat_u[k], n_sat, sat_tick, excess_sat if needs_excess else None)
                if needs_excess:  # J_y M^-1 (u - sat(u)) of the saturated rows (eq. 18's input)
                    q_sat = q_s[:n_sat]
                    model.inverse_inertia_times_rows(q_sat, excess_sat, minv_excess_sat)
                    if not joint_output:
                        excess_accel_sat[:] = output.output_accel_rows(q_sat, minv_excess_sat)
            rec.u[k], rec.x_c[k] = u, x_c
            if calls.recording and (failures := calls.record_x_aw(rec.x_aw[k], k)):  # others' stays zero
                fail(failures)
            if hold_ends and (failures := calls.advance(k)):  # x_c of step k + 1 over each law's rows
                fail(failures)
            if not alive:
                break
        else:  # a NaN the run's last advance left in x_c meets no control step: look for it here
            if n >= every and (failures := calls.blame(list(alive), n - n % every)):
                fail(failures)
    if progress is not None and n:
        progress.simulated((k + 1) * h)  # where the batch ended: n h, or when its last row did

    return rec.traces(
        labels=labels,
        saturated=saturated,
        t=t,
        y_d=reference[:, 0],
        output_names=output.names,
        joint_names=model.joint_names,
        plant=plant,
        output_units=output.units,
        joint_units=model.joint_units,
    )
