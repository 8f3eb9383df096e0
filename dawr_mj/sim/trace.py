"""What one simulated row recorded, step by step."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from dawr_mj.errors import Problem, ScenarioError

TRACE_AXES: dict[str, tuple[str, ...]] = {
    "t": ("time",),
    "q": ("time", "joint"),
    "qd": ("time", "joint"),
    "y": ("time", "output"),
    "dy": ("time", "output"),
    "y_d": ("time", "output"),
    "e": ("time", "output"),
    "x_c": ("time", "output"),
    "x_aw": ("time", "part", "output"),
    "u": ("time", "joint"),
    "sat_u": ("time", "joint"),
    "f_wall": ("time",),
    "d": ("time", "joint"),
}
"""Each array of a `Trace` (its fields and the property `e`) -> the names of its axes, in order.
`Trace.axis_labels(field)` gives the labels along them: "time" the sample times [s], "joint" the
joint names, "output" the output names, "part" x_aw's ("pos", "vel")."""

X_AW_PARTS = ("pos", "vel")
"""The labels of x_aw's axis "part": the position part x_aw[:, 0] and the velocity part x_aw[:, 1]."""


@dataclass
class Trace:
    """Samples k = 0 .. n-1 of one row (state at t_k and the control computed from it).

    Shapes: t (n,); q, qd, u, sat_u (n, nv); y, dy, y_d, x_c (n, m); x_aw (n, 2, m) with the
    position part [:, 0] and velocity part [:, 1]; f_wall (n,) [N]; d (n, nv): eq. (1)'s d, with
    end-effector pushes included as -J^T f. `measured`: with imperfect sensing (dawr_mj.control.sensing),
    what the controller held at each sample: q, qd (n, nv) and the wall force (n,); else None
    (it measured q, qd and f_wall themselves).
    Units: t [s]; q [rad or m] and qd [rad/s or m/s] per joint (`joint_units`); u, sat_u, d
    [N m or N]; y, y_d, e and x_aw's position part in the output's unit (`output_units`), dy and
    x_aw's velocity part in that unit per s, x_c in that unit times s; f_wall [N].
    `TRACE_AXES` names every array's axes and `axis_labels` gives their labels.
    `status` is "ok", "diverged" (the closed loop or the plant gave up) or "failed" (the row's law
    raised or gave back what is not x_c, `dawr_mj.sim.law_calls`); then `diverged_at` [s], the
    time the row ended, and `reason` say when and why, and the arrays end at the last good step.
    """

    label: str
    saturated: bool
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    y_d: np.ndarray
    x_c: np.ndarray
    x_aw: np.ndarray
    u: np.ndarray
    sat_u: np.ndarray
    f_wall: np.ndarray
    d: np.ndarray
    measured: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    status: str = "ok"
    diverged_at: float | None = None
    reason: str = ""
    output_names: list[str] = field(default_factory=list)
    joint_names: list[str] = field(default_factory=list)
    mujoco_warnings: dict[str, int] = field(default_factory=dict)
    """Every MuJoCo warning the row's `MjData` raised (name -> count); empty for a clean run."""
    output_units: list[str] = field(default_factory=list)
    """Per output, its unit ("m", "rad" or "N": `Output.units`); empty when not known."""
    joint_units: list[str] = field(default_factory=list)
    """Per joint, "rad" (revolute) or "m" (prismatic); empty when not known."""

    @property
    def ended(self) -> str:
        """Why the row ended early, on one line: "diverged at t = T s: REASON", "failed: REASON"
        (a failed law's reason says when); "" for a row that ran to the end."""
        if self.status == "ok":
            return ""
        if self.status == "failed":
            return f"failed: {self.reason}"
        return f"{self.status} at t = {self.diverged_at:.6g} s: {self.reason}"

    def ending_fields(self) -> dict:
        """How files record a row that ended early: {"diverged_at" or "failed_at": T [s], "reason":
        REASON}; {} for a row that ran to the end."""
        return {} if self.status == "ok" else {f"{self.status}_at": self.diverged_at, "reason": self.reason}

    @property
    def e(self) -> np.ndarray:
        """Tracking error y - y_d: (n, m)."""
        return self.y - self.y_d

    def axis_labels(self, field: str) -> tuple[list, ...]:
        """The labels along each axis of the array `field` (`TRACE_AXES[field]`), one list per axis:
        the sample times [s] (floats) for "time", `joint_names` for "joint", `output_names` for
        "output", ["pos", "vel"] for "part". E.g. `axis_labels("x_aw")` is (times, ["pos", "vel"],
        output names), matching `x_aw`'s shape (n, 2, m)."""
        axes = TRACE_AXES.get(field)
        if axes is None:
            raise KeyError(f"Trace has no array {field!r}; arrays: {', '.join(TRACE_AXES)}")
        along = {
            "time": lambda: self.t.tolist(),
            "joint": lambda: list(self.joint_names),
            "output": lambda: list(self.output_names),
            "part": lambda: list(X_AW_PARTS),
        }
        return tuple(along[axis]() for axis in axes)


@dataclass
class RunResult:
    """All rows of one scenario: a saturated trace per compensator and the unsaturated twin.

    traces: label -> `Trace` of that compensator's saturated row, in run order; twin: the row
    without saturation (label "unsaturated"); release_time [s]: t_r, from which overshoot and
    settling are judged (`Scenario.release_time`; None: no release); timestep [s]: the plant's
    step, the spacing of every trace's samples.
    """

    scenario: object
    traces: dict[str, Trace]
    twin: Trace
    release_time: float | None
    timestep: float


GIB = 1024**3
MEMORY_BUDGET_CAP = 8 * GIB
MEMORY_BUDGET_FRACTION = 0.6


def samples_at_limit(traces, joints: int) -> np.ndarray:
    """Per joint, the samples the rows of `traces` spend at the actuator's limit (u != sat(u)),
    summed over rows: which joint a figure or a recording shows first."""
    held = np.zeros(joints, dtype=np.int64)
    for trace in traces:
        held += np.count_nonzero(trace.u[:, :joints] != trace.sat_u[:, :joints], axis=0)
    return held


def trace_bytes(steps: float, rows: int, nv: int, m: int, *, measured: bool = False) -> float:
    """Estimated peak memory [bytes] of the recorded arrays of one batch, before any is allocated.

    Per row and step, float64: the `Trace` fields q, qd, u, sat_u, d (nv each), y, dy, y_d, x_c
    (m each), x_aw (2 m), t and f_wall, and with `measured` the sensed q, qd and wall force;
    counted twice, because the loop (`dawr_mj.sim.loop`) fills working buffers of the same sizes and
    then copies each row out into its Trace.
    """
    per_row_step = 2 * (5 * nv + 6 * m + 2 + (2 * nv + 1 if measured else 0)) * 8
    return float(steps) * rows * per_row_step


def memory_budget() -> int:
    """The most [bytes] a run's traces may take: min(8 GiB, 60 % of physical memory).

    The rest is left to metrics, figures and the recording (which copy parts of the traces) and to
    whatever else the machine runs.
    """
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not POSIX: keep the fixed cap
        return MEMORY_BUDGET_CAP
    return int(min(MEMORY_BUDGET_CAP, MEMORY_BUDGET_FRACTION * physical))


def budget_text(budget: int) -> str:
    """The memory budget as a refusal names it."""
    return f"the memory budget of {budget / GIB:.3g} GiB (min(8 GiB, 60 % of physical memory))"


def require_memory(scenario, steps: float, *, rows: int, nv: int, m: int) -> None:
    """Refuse a run whose traces (`trace.trace_bytes`) would exceed `trace.memory_budget()`,
    before anything is allocated: a ScenarioError naming `duration`, the estimate and the remedies."""
    measured = not scenario.sensing.is_exact
    need, budget = trace_bytes(steps, rows, nv, m, measured=measured), memory_budget()
    if need <= budget:
        return
    timestep = scenario.plant.timestep
    longest = budget / trace_bytes(1, rows, nv, m, measured=measured) * timestep
    raise ScenarioError(
        [
            Problem(
                scenario.source,
                "duration",
                scenario.duration,
                f"the traces would need about {need / GIB:.3g} GiB "
                f"({steps:.3g} steps x {rows} rows x {nv} joints), "
                f"above {budget_text(budget)}; "
                f"shorten the duration (at most {longest:.4g} s at plant.timestep {timestep:g} s), "
                "lengthen plant.timestep, run fewer compensators, or give run and compare "
                "--no-sensitivity (the sensitivity measure runs every row twice)",
            )
        ]
    )
