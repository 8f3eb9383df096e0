"""Metrics of one saturated trace, judged against the reference and the unsaturated twin.

Every metric is per output (an array of length m); `metrics.json` writes a scalar for one output
and an object keyed by output name for several. Every row of a scenario is judged the same way
(`Judging`: one release time, one overshoot side and one settling band per output), so that the
compensators and the twin are compared on the same terms. Every metric's definition and unit
is data, `DEFINITIONS` (e = y - y_d; `dawr-mj metrics` prints them, README's Metrics table is
made from them): the one place to read or change what a metric means.

The metrics that compare a row with the twin (`NEEDS_TWIN`) are undefined (NaN, `null` in
metrics.json, with the reason under the row's `undefined`) when the twin or the row diverged (or
its law failed): a comparison over the samples before the divergence is not the metric, and
looked perfect (J of 1e-37 against a twin that blew up at 29 ms); a row without a sample (it ended
at the first step) has every metric undefined. `undefined_metrics` says which and why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dawr_mj.control.saturation import SaturationPolicy, saturate
from dawr_mj.conventions import METRICS, WINDOW_EPSILON, in_window
from dawr_mj.sim.trace import Trace

DEFAULT_BAND_FRACTION = 0.02
"""The default settling band: 2 % of the output's step."""
ABSOLUTE_BANDS = {"m": 1e-3, "rad": 1e-3, "N": 0.5}
"""The default settling band of an output whose step is zero (holding a pose, a force), by unit:
1 mm, 1 mrad, 0.5 N."""

@dataclass(frozen=True)
class Definition:
    """A metric's unit, {y} standing for the output's unit, {f} for that of the actuator forces it
    reads (N or N m) and {d} for that of the disturbance over every joint; and what it measures."""

    unit: str
    text: str


DEFINITIONS = {
    "overshoot": Definition("{y}", (
        "with the release time t_r (the scenario's `metrics.release_time`, else the end of the last "
        "disturbance, else the end of the last reference move) and s the side the output was pushed "
        "to (`overshoot_sides`): max(0, max over t >= t_r of -s e(t)), how far the output swings past "
        "the reference on the other side (the overshoot the paper's figures judge). Without a release "
        "time, the classical step overshoot: s = -sign(y_d(end) - y_d(0)), the same formula on "
        "y - y_d(end) over the whole run (0 for a zero step: see `peak_error_after_release`)")),
    "peak_error_after_release": Definition("{y}", (
        "max over t >= t_r (or t >= 0) of |e(t)|: two-sided, so an output that keeps running away on "
        "the side it was pushed to is not scored zero")),
    "peak_abs_xc": Definition("{y} s", "max over t of |x_c(t)|, the integrator's largest excursion"),
    "xc_at_release": Definition("{y} s", "x_c(t_r) (0 without a release time)"),
    "error_at_release": Definition("{y}", (
        "e(t_r) = y - y_d at the release sample, how far from the reference the output was when the "
        "disturbance let go (what the recovery starts from); 0 without a release time (as "
        "`xc_at_release`), NaN for a row that diverged before t_r")),
    "iae": Definition("{y} s", "integral of |e| dt over the run"),
    "settling_time": Definition("s", (
        "after t_r (or t = 0), the time until |e| stays within the settling band for the rest of the "
        "run; NaN (`null` in metrics.json, `never` in tables) if it never does")),
    "saturated_fraction": Definition("", (
        "the fraction of steps in which the saturation changed the output's actuator command, "
        "u != sat(u) beyond round-off (`clamped_steps`), with sat the experiment's policy (`clip` cuts "
        "only the joints beyond their limits, `scale` cuts every joint of a vector that has one beyond "
        "its limit, so a joint scaled down within its own limit counts as saturated too); for outputs "
        "that are not joints, any actuator; 0 for the twin, whose actuators have no limit. sat(u) is "
        "computed from u and the experiment's limits, not read from the applied force: with drive "
        "dynamics (`actuation:`) the applied force lags u, and comparing it with u would count every "
        "step")),
    "J": Definition("{y}^2 s^3", "eq. (12), sum over k of (x_c_twin - x_c)^2 h: zero when Theorem 1 holds"),
    "tracking_deviation": Definition("{y} s^0.5", (
        "||y - y_twin||_2 = sqrt(sum over k of (y - y_twin)^2 h), the distance from the unsaturated "
        "response over the run (the \"performance recovery\" of the anti-windup literature)")),
    "l2_gain": Definition("{y}/{d}", (
        "tracking_deviation / ||d||_2, with ||d||_2 = sqrt(sum over k of |d_k|^2 h) over every "
        "joint's d (eq. 1, pushes as J^T f): an empirical L2 gain from the disturbance to the "
        "deviation; NaN without a disturbance")),
    "unwinding_time": Definition("s", (
        "after t_r (or t = 0), the time until |x_c - x_c_twin| stays within the settling band (read "
        "in the output's unit x s) for the rest of the run; NaN if it never does")),
    "peak_torque_rate": Definition("{f}/s", (
        "max over k of |sat(u)_k+1 - sat(u)_k| / h of the applied actuator forces (what a real drive "
        "limits): the output's actuator, or any for outputs that are not joints")),
    "time_at_joint_limit": Definition("s", (
        "h x the number of samples in which the joint's q lies outside its URDF range, q < lower or "
        "q > upper (a continuous or unlimited joint never is): the output's joint, or the largest over "
        "all joints for outputs that are not joints; tables call it `outside range`. With "
        "`plant.joint_limits` on, these are exactly the steps in which MuJoCo's limit constraint acts "
        "(its margin is 0, and its soft constraint lets a joint held against its stop sit slightly "
        "past it); with the limits off it says how long the simulated arm was where the real arm's "
        "stops would not have let it go")),
}
"""Every metric of `METRICS`, in its order: its unit and what it measures (e = y - y_d)."""
METRIC_UNITS = {metric: definition.unit for metric, definition in DEFINITIONS.items()}
"""Each metric's unit (`DEFINITIONS`): {y} the output's unit, {f} the unit of the actuator forces
the metric reads (N or N m), {d} that of the disturbance over every joint."""


NEEDS_TWIN = ("J", "tracking_deviation", "l2_gain", "unwinding_time")
"""The metrics measured against the unsaturated twin."""


def undefined_metrics(trace: Trace, twin: Trace) -> dict[str, str]:
    """{metric: why it is undefined} for `trace`'s metrics that cannot be had: every metric of a
    row that ended before its first sample; else those of `NEEDS_TWIN` when the twin ended early
    (diverged, or its law failed), or the row itself did (the twin first: it undoes every row's)."""
    if trace.t.size == 0:
        return dict.fromkeys(METRICS, f"'{trace.label}' {trace.status} at t = {trace.diverged_at:.6g} s, "
                                      "before its first sample")
    if twin.status != "ok":
        reason = f"the unsaturated twin {twin.status} at t = {twin.diverged_at:.6g} s"
    elif trace.status != "ok":
        reason = f"'{trace.label}' {trace.status} at t = {trace.diverged_at:.6g} s"
    else:
        return {}
    return dict.fromkeys(NEEDS_TWIN, reason)


def metric_unit(metric: str, output: str, *, force: str, disturbance: str) -> str:
    """`METRIC_UNITS[metric]` for an output in `output` ("m", "rad", "N"), its actuators' forces in
    `force` and the joints' disturbances in `disturbance` ("N", "N m" or "N or N m"):
    "rad/(N m)", "N/s or N m/s"."""
    template = METRIC_UNITS[metric]
    denominator = f"({disturbance})" if " " in disturbance else disturbance
    forces = force.split(" or ") if "{f}" in template else [force]
    return " or ".join(template.format(y=output, f=f, d=denominator) for f in forces)


@dataclass(frozen=True)
class Judging:
    """How every row of one scenario is judged. Shapes (m,) unless said.

    release_index: the first sample at or after t_r, or None without a release. side: +1 or -1,
    the side each output was pushed to (0: no side, the overshoot is 0); band: the settling band
    [output unit]; h: the step [s] of the samples. joint_range: (nv, 2), each joint's position
    range (lower, upper) [m or rad] from the URDF (`RobotDescription.joint_range`), -inf / inf
    where it has none; stored as a read-only copy.
    """

    release_index: int | None
    side: np.ndarray
    band: np.ndarray
    h: float
    joint_range: np.ndarray = field(kw_only=True)
    effort_limit: np.ndarray | None = None
    """(nv,) the saturated rows' actuator limits [N or N m]; None: judge a clamp by the trace's
    u != sat_u."""
    saturation: SaturationPolicy = "clip"
    """The saturated rows' sat (`plant.saturation.policy`): the one a clamp is judged by."""

    def __post_init__(self) -> None:
        joint_range = np.array(self.joint_range, dtype=float)
        if joint_range.ndim != 2 or joint_range.shape[1] != 2:
            raise ValueError(
                f"joint_range must be (nv, 2): (lower, upper) per joint, got shape {joint_range.shape}"
            )
        if not np.all(joint_range[:, 0] < joint_range[:, 1]):
            raise ValueError(
                f"joint_range needs lower < upper for every joint (no NaN), got {joint_range.tolist()}"
            )
        joint_range.flags.writeable = False
        object.__setattr__(self, "joint_range", joint_range)


def outputs_are_joints(trace: Trace) -> bool:
    """Whether the outputs are the joints themselves (y = q), so that output j has actuator j; a
    task-space output of a 6-joint arm has 6 outputs too, and is not."""
    return list(trace.output_names) == list(trace.joint_names)


def clamped_steps(trace: Trace, effort_limit: np.ndarray | None = None,
                  saturation: SaturationPolicy = "clip") -> np.ndarray:
    """(n, m) bool: whether the saturation changed the output's actuator command at each step
    (any actuator for outputs that are not joints): |u - sat(u)| > 1e-9 max(1, |u|), round-off,
    with sat the `saturation` policy's at `effort_limit` (nv,), never on the twin; without a
    limit, the trace's own sat_u. Under `clip`, |u - clip(u)| and |u| - limit are the same
    floating-point number: a step counts exactly when |u| exceeds the limit."""
    clamped = clamped_actuators(trace, effort_limit, saturation)
    if outputs_are_joints(trace):
        return clamped
    return np.repeat(clamped.any(axis=1, keepdims=True), trace.e.shape[1], axis=1)


def clamped_actuators(trace: Trace, effort_limit: np.ndarray | None = None,
                      saturation: SaturationPolicy = "clip") -> np.ndarray:
    """(n, nv) bool: `clamped_steps` per actuator, whatever the outputs are."""
    tolerance = 1e-9 * np.maximum(1.0, np.abs(trace.u))
    if effort_limit is None:
        return np.abs(trace.u - trace.sat_u) > tolerance
    if trace.saturated:
        return np.abs(trace.u - saturate(saturation, trace.u, effort_limit)) > tolerance
    return np.zeros(trace.u.shape, dtype=bool)


def outside_range(q: np.ndarray, joint_range: np.ndarray) -> np.ndarray:
    """(n, nv) bool: whether q (n, nv) lies outside each joint's range (nv, 2) [lower, upper],
    strictly: MuJoCo's limit constraint acts from a distance below its margin, 0, on."""
    return (q < joint_range[:, 0]) | (q > joint_range[:, 1])


def _per_output(trace: Trace, per_joint: np.ndarray) -> np.ndarray:
    """A per-joint metric (nv,) as a per-output one (m,): itself when the outputs are the joints,
    else its largest value for every output."""
    if outputs_are_joints(trace):
        return per_joint
    return np.full(trace.e.shape[1], per_joint.max())


def overshoot_sides(
    reference: Trace,
    release_index: int | None,
    windows: list[tuple[float, float]],
    effort_limit: np.ndarray | None = None,
    saturation: SaturationPolicy = "clip",
) -> np.ndarray:
    """The side (+1 or -1 per output) each output was pushed to, once for the whole scenario.

    `reference` is the saturated uncompensated row (or the first saturated row). With a release:
    the sign of its mean error over the disturbance windows; without windows, over the steps
    before t_r in which its actuator clamped (`clamped_steps` with `effort_limit`, `saturation`); without
    either, over all steps before t_r. A mean of exactly zero counts as +1. Without a release,
    -sign(y_d(end) - y_d(0)) (the classical step's side, 0 for a zero step). A reference without
    a sample (every row ended at the first step) has no side: 0.
    """
    e = reference.e
    if e.shape[0] == 0:
        return np.zeros(e.shape[1])
    if release_index is None:
        return -np.sign(reference.y_d[-1] - reference.y_d[0])
    before = np.arange(e.shape[0]) < release_index
    during = np.zeros(e.shape[0], dtype=bool)
    for start, end in windows:
        during |= in_window(reference.t, start, end)
    if during.any():
        masks = np.repeat((during & before)[:, None], e.shape[1], axis=1)
    else:
        masks = clamped_steps(reference, effort_limit, saturation) & before[:, None]
    side = np.ones(e.shape[1])
    for j in range(e.shape[1]):
        mask = masks[:, j] if masks[:, j].any() else before
        if mask.any() and np.mean(e[mask, j]) < 0.0:
            side[j] = -1.0
    return side


def release_index_of(trace: Trace, release_time: float | None) -> int | None:
    """The first sample at or after `release_time` (within `WINDOW_EPSILON`), or None."""
    if release_time is None or trace.t.size == 0:
        return None
    return min(int(np.searchsorted(trace.t, release_time - WINDOW_EPSILON)), trace.t.size - 1)


def compute_metrics(trace: Trace, twin: Trace, judging: Judging) -> dict[str, np.ndarray]:
    """All METRICS for one trace: each an array (m,); the time metrics hold NaN for 'never', and
    those of `undefined_metrics(trace, twin)` NaN (the twin or the row diverged)."""
    if judging.joint_range.shape[0] != trace.q.shape[1]:
        raise ValueError(
            f"judging.joint_range has {judging.joint_range.shape[0]} joints, the trace {trace.q.shape[1]}"
        )
    e = trace.e
    n, m = e.shape
    if n == 0:
        return {name: np.full(m, np.nan) for name in METRICS}
    h, side, band = judging.h, judging.side, judging.band
    if judging.release_index is not None:
        start = min(judging.release_index, n - 1)
        overshoot = np.maximum(0.0, np.max(-side * e[start:], axis=0))
        xc_release = trace.x_c[start].copy()
        # a row that ended before t_r has no error at the release
        e_release = e[judging.release_index].copy() if judging.release_index < n else np.full(m, np.nan)
    else:
        start = 0
        overshoot = np.maximum(0.0, np.max(-side * (trace.y - trace.y_d[-1]), axis=0))
        xc_release = np.zeros(m)
        e_release = np.zeros(m)
    rates = np.abs(np.diff(trace.sat_u, axis=0)) / h if n > 1 else np.zeros((1, trace.sat_u.shape[1]))
    rate = rates.max(axis=0)  # (nv,)
    at_limit = outside_range(trace.q, judging.joint_range).sum(axis=0) * h  # (nv,)
    against_twin = _against_twin(trace, twin, judging, start)
    for metric in undefined_metrics(trace, twin):
        against_twin[metric] = np.full(m, np.nan)
    return {
        "overshoot": overshoot,
        "peak_error_after_release": np.max(np.abs(e[start:]), axis=0),
        "peak_abs_xc": np.max(np.abs(trace.x_c), axis=0),
        "xc_at_release": xc_release,
        "error_at_release": e_release,
        "iae": np.sum(np.abs(e), axis=0) * h,
        "settling_time": settling_time(trace.t, e, band, start),
        "saturated_fraction": clamped_steps(trace, judging.effort_limit, judging.saturation).mean(axis=0),
        **against_twin,
        "peak_torque_rate": _per_output(trace, rate),
        "time_at_joint_limit": _per_output(trace, at_limit),
    }


def _against_twin(trace: Trace, twin: Trace, judging: Judging, start: int) -> dict[str, np.ndarray]:
    """The metrics that compare a row with the twin, over the samples both have (one with no
    sample leaves them NaN, not a perfect 0); `compute_metrics` drops them for a diverged run."""
    m, h = trace.e.shape[1], judging.h
    k = min(trace.t.size, twin.t.size)
    if k == 0:
        nothing = np.full(m, np.nan)
        return {"J": nothing, "tracking_deviation": nothing.copy(), "l2_gain": nothing.copy(),
                "unwinding_time": nothing.copy()}
    deviation = np.sqrt(np.sum((trace.y[:k] - twin.y[:k]) ** 2, axis=0) * h)
    d_norm = float(np.sqrt(np.sum(trace.d**2) * h))
    return {
        "J": np.sum((twin.x_c[:k] - trace.x_c[:k]) ** 2, axis=0) * h,  # eq. (12)
        "tracking_deviation": deviation,
        "l2_gain": deviation / d_norm if d_norm > 0.0 else np.full(m, np.nan),
        "unwinding_time": settling_time(
            trace.t[:k], trace.x_c[:k] - twin.x_c[:k], judging.band, min(start, k - 1)
        ),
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


def default_band(step: np.ndarray, units: list[str]) -> np.ndarray:
    """Per output: 2 % of its step, or for a zero step the absolute default of its unit
    (`ABSOLUTE_BANDS`)."""
    step = np.abs(np.broadcast_to(np.asarray(step, dtype=float), (len(units),)))
    absolute = np.array([ABSOLUTE_BANDS[unit] for unit in units])
    return np.where(step > 0.0, DEFAULT_BAND_FRACTION * step, absolute)
