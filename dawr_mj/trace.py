"""What one simulated row recorded, step by step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trace:
    """Samples k = 0 .. n-1 of one row (state at t_k and the control computed from it).

    Shapes: t (n,); q, qd, u, sat_u (n, nv); y, dy, y_d, x_c (n, m); x_aw (n, 2, m) with the
    position part [:, 0] and velocity part [:, 1]; f_wall (n,) [N]; d (n, nv): eq. (1)'s d, with
    end-effector pushes included as -J^T f.
    `status` is "ok" or "diverged"; then `diverged_at` [s] and `reason` say when and why, and the
    arrays end at the last finite step.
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
    status: str = "ok"
    diverged_at: float | None = None
    reason: str = ""
    output_names: list[str] = field(default_factory=list)
    joint_names: list[str] = field(default_factory=list)
    mujoco_warnings: dict[str, int] = field(default_factory=dict)
    """Every MuJoCo warning the row's `MjData` raised (name -> count); empty for a clean run."""

    @property
    def e(self) -> np.ndarray:
        """Tracking error y - y_d: (n, m)."""
        return self.y - self.y_d


@dataclass
class RunResult:
    """All rows of one scenario: a saturated trace per compensator and the unsaturated twin."""

    scenario: object
    traces: dict[str, Trace]
    twin: Trace
    release_time: float | None
    timestep: float
