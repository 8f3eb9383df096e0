"""Metrics of one saturated trace, judged against the reference and the unsaturated twin.

Every metric is per output (an array of length m); `metrics.json` writes a scalar for one output
and an object keyed by output name for several. Definitions (e = y - y_d, the tracking error):

- `overshoot` [output units]: with a release time t_r (the end of the last disturbance, or the
  scenario's `metrics.release_time`) and s = sign(e(t_r)), the side the disturbance pushed the
  output to: max(0, max over t >= t_r of -s e(t)), how far the output swings past the reference
  on the other side (NOTES.md sec. 4). Without a release time: the classical step overshoot,
  max(0, max over t of sign(r) (y - y_d(end))).
- `peak_abs_xc`: max over t of |x_c(t)|, the integrator's largest excursion.
- `xc_at_release`: x_c(t_r) (0 without a release time).
- `iae` [output units x s]: integral of |e| dt over the run.
- `settling_time` [s]: after t_r (or t = 0), the time until |e| stays within the settling band
  for the rest of the run; None if it never does.
- `saturated_fraction`: the fraction of steps in which the output's actuator clamped
  (u != sat(u)); for a force output, any actuator.
- `J`: eq. (12), sum over k of (x_c_twin - x_c)^2 h: zero when Theorem 1 holds.
"""

from __future__ import annotations

import numpy as np

from dawr_mj.conventions import WINDOW_EPSILON
from dawr_mj.trace import Trace

METRICS = ("overshoot", "peak_abs_xc", "xc_at_release", "iae", "settling_time", "saturated_fraction", "J")


def compute_metrics(
    trace: Trace, twin: Trace, *, release_time: float | None, band: np.ndarray, h: float
) -> dict[str, np.ndarray]:
    """All METRICS for one trace: each an array (m,), settling_time may hold NaN for 'never'."""
    e = trace.e
    n, m = e.shape
    if n == 0:
        nan = np.full(m, np.nan)
        return {name: nan.copy() for name in METRICS}
    release_index = None
    if release_time is not None:
        release_index = min(int(np.searchsorted(trace.t, release_time - WINDOW_EPSILON)), n - 1)
    if release_index is not None:
        side = np.sign(e[release_index])
        overshoot = np.maximum(0.0, np.max(-side * e[release_index:], axis=0))
        xc_release = trace.x_c[release_index].copy()
        start = release_index
    else:
        direction = np.sign(trace.y_d[-1] - trace.y_d[0])
        overshoot = np.maximum(0.0, np.max(direction * (trace.y - trace.y_d[-1]), axis=0))
        xc_release = np.zeros(m)
        start = 0
    k = min(n, twin.x_c.shape[0])
    J = np.sum((twin.x_c[:k] - trace.x_c[:k]) ** 2, axis=0) * h
    clamped = np.abs(trace.u - trace.sat_u) > 1e-9 * np.maximum(1.0, np.abs(trace.u))
    if m == clamped.shape[1]:
        saturated = clamped.mean(axis=0)
    else:
        saturated = np.full(m, clamped.any(axis=1).mean())
    return {
        "overshoot": overshoot,
        "peak_abs_xc": np.max(np.abs(trace.x_c), axis=0),
        "xc_at_release": xc_release,
        "iae": np.sum(np.abs(e), axis=0) * h,
        "settling_time": settling_time(trace.t, e, band, start),
        "saturated_fraction": saturated,
        "J": J,
    }


def settling_time(t: np.ndarray, e: np.ndarray, band: np.ndarray, start: int) -> np.ndarray:
    """Per output: time after t[start] until |e| <= band for good; NaN if it never settles."""
    out = np.full(e.shape[1], np.nan)
    for j in range(e.shape[1]):
        outside = np.nonzero(np.abs(e[start:, j]) > band[j])[0]
        if outside.size == 0:
            out[j] = 0.0
        elif outside[-1] < e.shape[0] - start - 1:
            out[j] = t[start + outside[-1] + 1] - t[start]
    return out


def default_band(step: np.ndarray) -> np.ndarray:
    """2 % of the largest step magnitude, for every output."""
    return np.full(np.size(step), 0.02 * float(np.max(np.abs(step))))
