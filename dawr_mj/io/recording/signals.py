"""The runs' time series in a recording: every signal of the trace, thinned for the viewer.

A time-series view selects entities, not series, so each entity holds what one panel overlays:
every run's series of one signal (the reference with the outputs, the effort limits with u and
sat(u)), one scalar per series and sample, named and coloured by a static `SeriesLines`. Each
entity goes in one `send_columns`: the rerun calls are per entity, and they, not the samples,
were most of what writing a recording cost.

A time-series view draws straight lines between samples. The series of an entity share their
sample times: `dawr_mj.io.thinning.keep_linear` (its `groups`) keeps the samples where every one
of them needs one, for a tolerance of `SERIES_TOLERANCE` of each series' own peak-to-peak range:
each drawn line is within that of every sample of its trace, the kept samples are the trace's
values unchanged (float64) at its sample times, and the first and last samples, the largest and
the smallest (the peaks the metrics report) and every sample of a chattering stretch are kept.
A run that diverged ends early: its series is the entity's last, so the rows after its end just
hold one scalar fewer. The exact arrays of every sample are in the run folder's
`traces.parquet`; `tolerance=0` sends every sample that does not lie on the line through its
neighbours exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr

from dawr_mj.control.outputs import WALL_GROUP
from dawr_mj.conventions import TWIN
from dawr_mj.io.figures.palette import DISTURBANCE, LIMIT_IN_VIEWER, REFERENCE_IN_VIEWER
from dawr_mj.io.recording.layout import EVENTS, TIMELINE, RecordingLayout, rgba32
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


@dataclass(frozen=True)
class Series:
    """One line of a panel: a run's signal (or the reference, a limit) and how it is drawn."""

    values: np.ndarray
    """Samples at the first len(values) sample times of the recording."""
    name: str
    rgb: tuple[int, int, int]
    width: float = 1.5


def plotted_series(layout: RecordingLayout, traces: dict[str, Trace]) -> dict[str, list[Series]]:
    """Every time-series entity of the recording (see the package docstring for the paths) and its
    series, in legend order."""
    entities: dict[str, list[Series]] = {}

    def add(parts: tuple[str, ...], values: np.ndarray, name: str, rgb: tuple[int, int, int],
            width: float = 1.5) -> None:
        line = Series(np.asarray(values, dtype=float), name, rgb, width)
        entities.setdefault(layout.path(*parts), []).append(line)

    for run in layout.runs:
        trace, color = traces[run], layout.color(run)
        light = tuple(int(c + (255 - c) * 0.55) for c in color)  # u drawn paler than sat(u)
        error = trace.e  # computed on each access
        for j, joint in enumerate(layout.joints):
            add((joint, "q"), trace.q[:, j], run, color)
            add((joint, "effort"), trace.u[:, j], f"{run} u", light, 1.0)
            add((joint, "effort"), trace.sat_u[:, j], f"{run} sat(u)", color, 2.0)
            add((joint, "d"), trace.d[:, j], run, color)
        for i, group in enumerate(layout.outputs):
            if not layout.outputs_are_joints:
                add((group, layout.y_name), trace.y[:, i], run, color)
            add((group, "e"), error[:, i], run, color)
            add((group, "x_c"), trace.x_c[:, i], run, color)
            if run != TWIN:  # the twin runs no compensator: its x_aw is zero
                add((group, "x_aw", "pos"), trace.x_aw[:, 0, i], run, color)
                add((group, "x_aw", "vel"), trace.x_aw[:, 1, i], run, color)
        if layout.has_wall:
            add((WALL_GROUP, "f_wall"), trace.f_wall, run, color)
        if trace.measured is not None:  # imperfect sensing: what the controller read, beside the truth
            q_measured, qd_measured, f_measured = trace.measured
            for j, joint in enumerate(layout.joints):
                add((joint, "q_measured"), q_measured[:, j], f"{run} measured", light, 1.0)
                add((joint, "qd_measured"), qd_measured[:, j], f"{run} measured", light, 1.0)
            if layout.has_wall:
                add((WALL_GROUP, "f_wall_measured"), f_measured, f"{run} measured", light, 1.0)
    twin = traces[TWIN]
    for i, group in enumerate(layout.outputs):  # one reference for every run (it depends on time alone)
        add((group, layout.y_name), twin.y_d[:, i], "reference", REFERENCE_IN_VIEWER, 1.5)
    for joint, limit in zip(layout.joints, layout.effort_limit, strict=False):
        if np.isfinite(limit):  # flat over the whole recording
            flat = np.ones(len(twin.t))
            add((joint, "effort"), limit * flat, "effort limit", LIMIT_IN_VIEWER, 1.0)
            add((joint, "effort"), -limit * flat, "effort limit", LIMIT_IN_VIEWER, 1.0)
    return {path: [s for s in series if len(s.values)] for path, series in entities.items()}


def log_signals(
    rec: rr.RecordingStream, layout: RecordingLayout, traces: dict[str, Trace], *, tolerance: float
) -> None:
    """Every run's time series, one entity per panel, thinned together (see the module docstring)."""
    t = max((trace.t for trace in traces.values()), key=len)
    for trace in traces.values():  # runs share one clock; a diverged one stops early on it
        if not np.array_equal(trace.t, t[: len(trace.t)]):
            raise ValueError("the runs' sample times differ: their series cannot share entities")
    entities = {path: sorted(series, key=lambda s: -len(s.values))
                for path, series in plotted_series(layout, traces).items() if series}
    if not len(t) or not entities:
        return
    rows = [s for series in entities.values() for s in series]
    lengths = np.array([len(s.values) for s in rows])
    # a series that ends early holds its last value on (it adds no split) and keeps its last sample
    values = np.empty((len(rows), len(t)))
    for row, s in zip(values, rows, strict=True):
        row[: len(s.values)] = s.values
        row[len(s.values) :] = s.values[-1]
    always = extremes(values)
    always[np.arange(len(rows)), lengths - 1] = True
    groups = np.repeat(np.arange(len(entities)), [len(series) for series in entities.values()])
    keep = keep_linear(t, values, relative_tolerance(values, tolerance), always=always, groups=groups)
    first = 0
    for (path, series), mask in zip(entities.items(), keep, strict=True):
        sent = np.flatnonzero(mask)
        block = values[first : first + len(series)][:, sent].T  # (samples, series)
        present = sent[:, None] < lengths[first : first + len(series)][None, :]  # a prefix of each row
        first += len(series)
        columns = rr.Scalars.columns(scalars=block[present]).partition(present.sum(axis=1))
        rec.send_columns(path, indexes=[sim_time(t[sent])], columns=columns)
        # zoomed out, rerun would average a chattering u into a line the PNGs never show: keep each
        # pixel column's min and max, as the figures' envelopes do
        style = rr.SeriesLines(
            colors=rgba32([s.rgb for s in series]),
            names=np.array([s.name for s in series]),
            widths=np.array([s.width for s in series], dtype=np.float32),
            aggregation_policy=rr.components.AggregationPolicy.MinMax,
        )
        rec.log(path, style, static=True)
    log_windows(rec, layout, entities)


WINDOW_BAR = "disturbance"
"""The leaf, under each time-series entity, of the bar that marks the disturbance windows."""
WINDOW_BAR_MARGIN = 0.04
"""How far below a panel's lowest value its window bar is drawn, as a fraction of its range."""


def window_bar(path: str) -> str:
    """The entity of the bar that marks the disturbance windows in the panel of entity `path`."""
    return f"{path}/{WINDOW_BAR}"


def log_windows(rec: rr.RecordingStream, layout: RecordingLayout, entities: dict[str, list[Series]]) -> None:
    """Under each time-series entity, a thick amber bar along the bottom of its panel over each
    disturbance window (a time-series view cannot shade a band): two samples per window, a NaN
    between windows so that the line breaks there. An effort panel's bar sits at -1.25 u_max,
    inside the axis the blueprint fixes at +-1.3 u_max."""
    if not layout.windows:
        return
    windows = sorted(layout.windows, key=lambda w: w.start)
    times = np.array([t for w in windows for t in (w.start, w.end, w.end)])[:-1]
    gaps = np.zeros(len(times), dtype=bool)
    gaps[2::3] = True
    name = "disturbance on" if len(windows) > 1 else f"disturbance on: {windows[0].label}"
    limits = {layout.path(j, "effort"): 1.25 * layout.limit(j) for j in layout.limited_joints}
    for path, series in entities.items():
        drawn = np.concatenate([s.values for s in series])
        drawn = drawn[np.isfinite(drawn)]
        if path in limits:
            level = -limits[path]
        elif len(drawn):
            low, high = float(drawn.min()), float(drawn.max())
            level = low - WINDOW_BAR_MARGIN * ((high - low) or max(abs(low), 1e-3))
        else:
            continue
        values = np.where(gaps, np.nan, level)
        bar = window_bar(path)
        rec.send_columns(bar, indexes=[sim_time(times)], columns=rr.Scalars.columns(scalars=values))
        rec.log(bar, rr.SeriesLines(colors=rgba32([DISTURBANCE]), names=[name], widths=[5.0]), static=True)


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
