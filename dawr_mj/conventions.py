"""Names and numbers the whole harness agrees on, in one place.

The twin's label, the divergence rule's bound and message, and the rule for time windows are
read by the loop, the metrics, the scenario validation, the recording and the sweeps alike; a
second copy of any of them would let two parts of the harness disagree about the same run.
"""

from __future__ import annotations

import numba
import numpy as np

TWIN = "unsaturated"
"""Label of the unsaturated twin row: the same controller on actuators that do not clamp."""

HUGE = 1e10
"""MuJoCo's mjMAXVAL: it rejects larger controls, positions and velocities. A command at or above
it (or not finite) means the closed loop is unstable."""

DIVERGED_CONTROL = "non-finite or huge (>= 1e10) control: the closed loop is unstable"
"""The reason a row that crossed `HUGE` ends with."""

WINDOW_EPSILON = 1e-12
"""[s] A window [start, end) is tested as start - eps <= t < end - eps: a window edge on a step
instant k h (1.0 s at 1 ms is 1000 * 0.001, which rounds either side of 1.0) then falls on the
step it names, whatever the rounding."""


def effort_unit(joint_unit: str) -> str:
    """The unit of a joint's effort (u, sat(u), d) from its position unit: N m for rad, N for m."""
    return {"rad": "N m", "m": "N"}.get(joint_unit, "")


def in_window(t: np.ndarray | float, start: float, end: float) -> np.ndarray | bool:
    """Whether t [s] lies in [start, end), by the rule of `WINDOW_EPSILON`."""
    return (t >= start - WINDOW_EPSILON) & (t < end - WINDOW_EPSILON)


@numba.njit(cache=True)
def _any_huge(u):
    for x in u.flat:
        if not abs(x) < HUGE:  # `not <` also catches NaN
            return True
    return False


def control_is_huge(u: np.ndarray) -> bool:
    """The divergence rule on commands: any entry non-finite or at least `HUGE` in magnitude."""
    return bool(_any_huge(np.asarray(u, dtype=float)))


METRICS = (
    "overshoot",
    "peak_error_after_release",
    "peak_abs_xc",
    "xc_at_release",
    "error_at_release",
    "iae",
    "settling_time",
    "saturated_fraction",
    "J",
    "tracking_deviation",
    "l2_gain",
    "unwinding_time",
    "peak_torque_rate",
    "time_at_joint_limit",
)
"""Every metric of a row, in the order of metrics.json (definitions: `dawr_mj.analysis.metrics`); the
names `expect:` gates may bound and the sweep table's columns."""
