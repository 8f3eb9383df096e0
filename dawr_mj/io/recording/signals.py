"""The runs' time series in a recording: every signal of the trace, thinned for the viewer.

A time-series view draws straight lines between samples. Each series is sent with the samples
`dawr_mj.io.thinning.keep_linear` keeps for a tolerance of `SERIES_TOLERANCE` of the series' own
peak-to-peak range: the drawn line is within that of every sample of the trace, the kept samples
are the trace's values unchanged (float64) at its sample times, and the first and last samples,
the largest and the smallest (the peaks the metrics report) and every sample of a chattering
stretch are kept. The exact arrays of every sample
are in the run folder's `traces.parquet`; `tolerance=0` sends every sample that does not lie on
the line through its neighbours exactly.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import rerun as rr

from dawr_mj.control.outputs import WALL_GROUP
from dawr_mj.conventions import TWIN
from dawr_mj.io.figures.palette import LIMIT_ON_DARK, REFERENCE_ON_DARK
from dawr_mj.io.recording.layout import EVENTS, LIMITS, TIMELINE, RecordingLayout
from dawr_mj.io.thinning import extremes, keep_linear, relative_tolerance
from dawr_mj.sim.trace import Trace

SERIES_TOLERANCE = 1e-4
"""The drawn line's largest distance from any sample, as a fraction of the series' range: a tenth
of a pixel on a 1000-pixel-high plot of the whole series."""


def sim_time(t: np.ndarray) -> rr.TimeColumn:
    """The `sim_time` column for sample times t [s], rounded to whole nanoseconds.

    Rerun stores durations in integer nanoseconds and truncates float seconds (1.025 s would
    become 1.024999999 s), so the rounding is done here, once, the same way for every entity.
    """
    return rr.TimeColumn(TIMELINE, duration=np.round(np.asarray(t) * 1e9).astype("timedelta64[ns]"))


@cache
def _style(rgb: tuple[int, int, int], name: str, width: float) -> rr.SeriesLines:
    # zoomed out, rerun would average a chattering u into a line the PNGs never show: keep each
    # pixel column's min and max, as the figures' envelopes do
    return rr.SeriesLines(colors=[rgb], names=[name], widths=[width], aggregation_policy="minmax")


def log_signals(
    rec: rr.RecordingStream, layout: RecordingLayout, run: str, trace: Trace, *, tolerance: float
) -> None:
    """One run's time series (see the package docstring for the paths), thinned together."""
    color = layout.color(run)
    light = tuple(int(c + (255 - c) * 0.55) for c in color)  # u drawn paler than sat(u)
    series: list[tuple[tuple[str, ...], np.ndarray, tuple]] = []  # (path parts, values, style)

    def add(parts: tuple[str, ...], values: np.ndarray, name: str, rgb=color, width: float = 1.5) -> None:
        series.append((parts, values, (rgb, name, width)))

    for j, joint in enumerate(layout.joints):
        add((joint, "q"), trace.q[:, j], run)
        add((joint, "u"), trace.u[:, j], f"{run} u", rgb=light, width=1.0)
        add((joint, "sat_u"), trace.sat_u[:, j], f"{run} sat(u)", width=2.0)
        add((joint, "d"), trace.d[:, j], run)
    for i, group in enumerate(layout.outputs):
        if not layout.outputs_are_joints:
            add((group, layout.y_name), trace.y[:, i], run)
        if run == TWIN:  # one reference for every run (it depends on time alone)
            add((group, layout.yd_name), trace.y_d[:, i], "reference", rgb=REFERENCE_ON_DARK, width=1.0)
        add((group, "e"), trace.e[:, i], run)
        add((group, "x_c"), trace.x_c[:, i], run)
        if run != TWIN:  # the twin runs no compensator: its x_aw is zero
            add((group, "x_aw", "pos"), trace.x_aw[:, 0, i], run)
            add((group, "x_aw", "vel"), trace.x_aw[:, 1, i], run)
    if layout.has_wall:
        add((WALL_GROUP, "f_wall"), trace.f_wall, run)
    if trace.measured is not None:  # imperfect sensing: what the controller read, beside the truth
        q_measured, qd_measured, f_measured = trace.measured
        for j, joint in enumerate(layout.joints):
            add((joint, "q_measured"), q_measured[:, j], f"{run} measured", rgb=light, width=1.0)
            add((joint, "qd_measured"), qd_measured[:, j], f"{run} measured", rgb=light, width=1.0)
        if layout.has_wall:
            add((WALL_GROUP, "f_wall_measured"), f_measured, f"{run} measured", rgb=light, width=1.0)
    if len(trace.t) == 0:
        return
    values = np.vstack([np.asarray(v, dtype=float) for _, v, _ in series])
    keep = keep_linear(trace.t, values, relative_tolerance(values, tolerance), always=extremes(values))
    for (parts, _, style), row, mask in zip(series, values, keep, strict=True):
        entity = layout.path(run, *parts)
        columns = rr.Scalars.columns(scalars=row[mask])
        rec.send_columns(entity, indexes=[sim_time(trace.t[mask])], columns=columns)
        rec.log(entity, _style(*style), static=True)


def log_limits(rec: rr.RecordingStream, layout: RecordingLayout, t_end: float) -> None:
    """Each limited joint's effort limit +-limit as two flat lines over the run, for the u panels."""
    times = [sim_time(np.array([0.0, t_end]))]
    for joint, limit in zip(layout.joints, layout.effort_limit, strict=False):
        if not np.isfinite(limit):
            continue
        for leaf, sign in (("upper", 1.0), ("lower", -1.0)):
            entity = layout.path(LIMITS, joint, leaf)
            rec.send_columns(entity, indexes=times, columns=rr.Scalars.columns(scalars=[sign * limit] * 2))
            rec.log(entity, _style(LIMIT_ON_DARK, "effort limit", 1.0), static=True)


def log_events(rec: rr.RecordingStream, layout: RecordingLayout, traces: dict[str, Trace]) -> None:
    """The timeline's events: where each disturbance window opens and closes, where a run diverged
    or its law failed."""
    events = []
    for window in layout.windows:
        events.append((window.start, f"disturbance on: {window.label}", "INFO"))
        events.append((window.end, f"disturbance off: {window.label}", "INFO"))
    for run in layout.runs:
        trace = traces[run]
        if trace.status != "ok":
            events.append((trace.diverged_at, f"{run} {trace.status}: {trace.reason}", "ERROR"))
    if not events:
        return
    events.sort(key=lambda e: e[0])
    rec.send_columns(
        EVENTS,
        indexes=[sim_time(np.array([e[0] for e in events]))],
        columns=rr.TextLog.columns(text=[e[1] for e in events], level=[e[2] for e in events]),
    )
