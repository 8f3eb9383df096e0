"""Figures of one scenario in the style of the paper's Figs. 2-5, as PNG files.

Per output (one column each), three panels over time with the disturbance windows shaded:
the output y against the reference y_d, the controller state x_c, and the commanded u with the
applied sat(u) and the actuator limits. `overlay.png` draws every compensator together; `COMP.png`
one compensator beside the unsaturated twin (whose x_c DAW reproduces, Theorem 1).

Rendering uses matplotlib's Agg canvas directly (no pyplot, no global backend) with matplotlib's
default style whatever the user's matplotlibrc says, and PNGs without the version stamp, so the
same traces give the same bytes. Files are written atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN
from dawr_mj.palette import DISTURBANCE, FIXED, REFERENCE_ON_LIGHT, colours, matplotlib_colour
from dawr_mj.trace import RunResult, Trace

DPI = 100
COLUMN_SIZE = (8.0, 9.0)
"""Inches per output column: a figure of m outputs is (800 m) x 900 pixels at DPI."""
TWIN_STYLE = {"color": matplotlib_colour(FIXED[TWIN]), "linestyle": ":", "linewidth": 1.6}
REFERENCE_STYLE = {"color": matplotlib_colour(REFERENCE_ON_LIGHT), "linestyle": "--", "linewidth": 1.0}
_IGNORED_RC = {"backend", "backend_fallback", "interactive"}
BUCKETS = 1500
"""Lines longer than 2 BUCKETS samples are drawn as a min/max envelope of BUCKETS buckets."""


def pixel_size(outputs: int) -> tuple[int, int]:
    """(width, height) in pixels of a figure with `outputs` columns."""
    return int(round(COLUMN_SIZE[0] * outputs * DPI)), int(round(COLUMN_SIZE[1] * DPI))


def write_figures(result: RunResult, out_dir: Path, *, effort_limit: np.ndarray | None = None) -> list[Path]:
    """overlay.png and one COMP.png per compensator in out_dir; returns the files written."""
    out_dir = Path(out_dir)
    written = [out_dir / "overlay.png"]
    _save(_draw(result, list(result.traces.values()), "all compensators", effort_limit), written[0])
    for label, trace in result.traces.items():
        path = out_dir / f"{label}.png"
        _save(_draw(result, [trace], label, effort_limit), path)
        written.append(path)
    return written


def _draw(result: RunResult, traces: list[Trace], title: str, effort_limit: np.ndarray | None) -> Figure:
    twin = result.twin
    outputs = twin.output_names
    m, nv = len(outputs), twin.u.shape[1]
    defaults = {k: v for k, v in matplotlib.rcParamsDefault.items() if k not in _IGNORED_RC}
    with matplotlib.rc_context(rc=defaults):
        fig = Figure(figsize=(COLUMN_SIZE[0] * m, COLUMN_SIZE[1]), dpi=DPI, layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(3, m, sharex=True, squeeze=False)
        colors = {label: matplotlib_colour(rgb) for label, rgb in colours(result.traces).items()}
        for j, name in enumerate(outputs):
            y_ax, xc_ax, u_ax = axes[:, j]
            _line(y_ax, twin.t, twin.y_d[:, j], label="reference $y_d$", **REFERENCE_STYLE)
            for trace in (*traces, twin):
                style = TWIN_STYLE if trace is twin else {"color": colors[trace.label], "linewidth": 1.3}
                _line(y_ax, trace.t, trace.y[:, j], label=trace.label, **style)
                _line(xc_ax, trace.t, trace.x_c[:, j], label=trace.label, **style)
            # an output's own actuator when outputs are joints, otherwise every actuator
            actuators = [j] if nv == m else range(nv)
            for trace in traces:
                for i in actuators:
                    color = colors[trace.label]
                    _line(u_ax, trace.t, trace.u[:, i], color=color, linewidth=1.0, alpha=0.55)
                    _line(u_ax, trace.t, trace.sat_u[:, i], color=color, linewidth=1.4, linestyle="--")
            if effort_limit is not None:
                for i in actuators:
                    for sign in (1.0, -1.0):
                        u_ax.axhline(sign * effort_limit[i], color="0.3", linewidth=0.8, linestyle="-.")
            for ax in (y_ax, xc_ax, u_ax):
                _shade_disturbances(ax, result)
                ax.grid(True, linewidth=0.4, alpha=0.6)
            y_ax.set_title(f"{getattr(result.scenario, 'name', '')}: {name} ({title})", fontsize=10)
            y_ax.set_ylabel(f"output {name}")
            xc_ax.set_ylabel("controller state $x_c$")
            u_ax.set_ylabel("$u$ (thin), sat$(u)$ (dashed)")
            u_ax.set_xlabel("t [s]")
        axes[0, 0].legend(loc="best", fontsize=8)
        axes[1, 0].legend(loc="best", fontsize=8)
    return fig


def _envelope(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples a plot can show: per bucket of consecutive samples its minimum and maximum, in
    time order. A chattering signal keeps its band, a spike its peak; a column of pixels cannot
    show more, and drawing 10^5 points per line is what makes figures slow."""
    n = t.size
    if n <= 2 * BUCKETS:
        return t, v
    edges = np.linspace(0, n, BUCKETS + 1).astype(int)
    lo = np.minimum.reduceat(v, edges[:-1])
    hi = np.maximum.reduceat(v, edges[:-1])
    picks = []
    for start, stop, a, b in zip(edges[:-1], edges[1:], lo, hi, strict=True):
        chunk = v[start:stop]
        i, k = start + int(np.argmax(chunk == a)), start + int(np.argmax(chunk == b))
        picks += sorted((i, k))
    index = np.array(picks)
    return t[index], v[index]


def _line(ax, t: np.ndarray, v: np.ndarray, **style) -> None:
    ax.plot(*_envelope(t, v), **style)


def _shade_disturbances(ax, result: RunResult) -> None:
    for i, d in enumerate(getattr(result.scenario, "disturbances", [])):
        ax.axvspan(d.start, d.end, color=matplotlib_colour(DISTURBANCE), alpha=0.12, linewidth=0,
                   label="disturbance" if i == 0 else None)


def _save(fig: Figure, path: Path) -> None:
    buffer = io.BytesIO()
    # no "Software" stamp: the bytes depend on the traces only
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    write_atomic(path, buffer.getvalue())
