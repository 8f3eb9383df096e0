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
from dawr_mj.conventions import TWIN, effort_unit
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
    """overlay.png and one COMP.png per compensator in out_dir (`draw_figures`); returns the files written."""
    out_dir = Path(out_dir)
    written = []
    for name, fig in draw_figures(result, effort_limit=effort_limit).items():
        written.append(out_dir / name)
        _save(fig, written[-1])
    return written


def draw_figures(result: RunResult, *, effort_limit: np.ndarray | None = None) -> dict[str, Figure]:
    """{file name: figure}: `overlay.png` with every compensator, then `COMP.png` for each.

    Every figure of a scenario shares the overlay's y-limits, panel by panel, so that figures put
    side by side compare by eye (none's overshoot is not shrunk by an axis of its own).
    """
    overlay = _draw(result, list(result.traces.values()), _who(result), effort_limit)
    limits = {ax.get_label(): ax.get_ylim() for ax in overlay.axes if ax.get_label().startswith(_PANELS)}
    figures = {"overlay.png": overlay}
    for label, trace in result.traces.items():
        figures[f"{label}.png"] = _draw(result, [trace], label, effort_limit, ylim=limits)
    return figures


def _who(result: RunResult) -> str:
    """The overlay's title part: the laws drawn, or their number when the names would not fit."""
    labels = list(result.traces)
    return ", ".join(labels) if len(labels) <= 3 else f"{len(labels)} compensators"


_PANELS = ("y", "x_c", "u")
"""Each column's panels, top to bottom; axes are labelled `PANEL.J` (J: the output's column)."""
THEOREM1_TOLERANCE = 1e-9
"""|x_c - the twin's x_c| below this fraction of the twin's peak |x_c| counts as equal (Theorem 1:
round-off); the figure then says so, since the two lines are drawn one on the other."""


def _bracket(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def _draw(result: RunResult, traces: list[Trace], title: str, effort_limit: np.ndarray | None,
          *, ylim: dict[str, tuple[float, float]] | None = None) -> Figure:
    """One figure: a column per output, `_PANELS` top to bottom; `ylim`: {panel label: limits}
    (`PANEL.J`, as `write_figures` reads them off the overlay)."""
    twin = result.twin
    outputs = twin.output_names
    m, nv = len(outputs), twin.u.shape[1]
    out_units = twin.output_units if len(twin.output_units) == m else [""] * m
    joint_units = twin.joint_units if len(twin.joint_units) == nv else [""] * nv
    defaults = {k: v for k, v in matplotlib.rcParamsDefault.items() if k not in _IGNORED_RC}
    with matplotlib.rc_context(rc=defaults):
        fig = Figure(figsize=(COLUMN_SIZE[0] * m, COLUMN_SIZE[1]), dpi=DPI, layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(3, m, sharex=True, squeeze=False)
        colors = {label: matplotlib_colour(rgb) for label, rgb in colours(result.traces).items()}
        for j, name in enumerate(outputs):
            y_ax, xc_ax, u_ax = axes[:, j]
            for ax, panel in zip((y_ax, xc_ax, u_ax), _PANELS, strict=True):
                ax.set_label(f"{panel}.{j}")
            _line(y_ax, twin.t, twin.y_d[:, j], label="reference $y_d$", **REFERENCE_STYLE)
            for trace in (*traces, twin):
                style = TWIN_STYLE if trace is twin else {"color": colors[trace.label], "linewidth": 1.3}
                _line(y_ax, trace.t, trace.y[:, j], label=trace.label, **style)
                _line(xc_ax, trace.t, trace.x_c[:, j], label=trace.label, **style)
            if len(traces) == 1:
                _note_theorem1(xc_ax, traces[0], twin, j, out_units[j])
            # an output's own actuator when outputs are joints, otherwise every actuator
            actuators = [j] if nv == m else range(nv)
            for trace in traces:
                for i in actuators:
                    color = colors[trace.label]
                    _line(u_ax, trace.t, trace.u[:, i], color=color, linewidth=1.0, alpha=0.55)
                    _line(u_ax, trace.t, trace.sat_u[:, i], color=color, linewidth=1.4, linestyle="--")
            _u_legend(u_ax, effort_limit is not None)
            if effort_limit is not None:
                for i in actuators:
                    for sign in (1.0, -1.0):
                        u_ax.axhline(sign * effort_limit[i], **_LIMIT_STYLE)
            for ax in (y_ax, xc_ax, u_ax):
                _shade_disturbances(ax, result)
                ax.grid(True, linewidth=0.4, alpha=0.6)
            y_ax.set_title(f"{getattr(result.scenario, 'name', '')}: {name} ({title})", fontsize=10)
            y_ax.set_ylabel(f"output {name}{_bracket(out_units[j])}")
            xc_ax.set_ylabel(f"controller state $x_c${_bracket(out_units[j] + ' s' if out_units[j] else '')}")
            u_unit = effort_unit(joint_units[actuators[0]])
            u_ax.set_ylabel(f"effort{_bracket(u_unit)}")
            u_ax.set_xlabel("t [s]")
            if ylim is not None:  # the overlay's limits, panel by panel
                for ax in (y_ax, xc_ax, u_ax):
                    ax.set_ylim(ylim[ax.get_label()])
        axes[0, 0].legend(loc="best", fontsize=8)
        axes[1, 0].legend(loc="best", fontsize=8)
    return fig


_LIMIT_STYLE = {"color": "0.3", "linewidth": 0.8, "linestyle": "-."}


def _u_legend(ax, limits: bool) -> None:
    """What the effort panel's line styles mean (the laws' colours are in the panels above)."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="0.4", linewidth=1.0, alpha=0.55, label="$u$ commanded"),
               Line2D([], [], color="0.4", linewidth=1.4, linestyle="--", label="sat$(u)$ applied")]
    if limits:
        handles.append(Line2D([], [], label="effort limit", **_LIMIT_STYLE))
    ax.legend(handles=handles, loc="upper right", fontsize=8)


def _note_theorem1(ax, trace: Trace, twin: Trace, j: int, unit: str) -> None:
    """Where the law's x_c equals the twin's (DAW, Theorem 1) the twin's dotted line hides it: say so."""
    n = min(trace.t.size, twin.t.size)
    gap = float(np.max(np.abs(trace.x_c[:n, j] - twin.x_c[:n, j]))) if n else np.inf
    peak = float(np.max(np.abs(twin.x_c[:n, j]))) if n else 0.0
    if trace.status == "ok" and peak > 0 and gap <= THEOREM1_TOLERANCE * peak:
        shown = f"{gap:.1e}" + (f" {unit} s" if unit else "")
        ax.annotate(f"$x_c$ equals the twin's (max |difference| = {shown}): Theorem 1; the lines coincide",
                    xy=(0.01, 0.03), xycoords="axes fraction", fontsize=8, color="0.25")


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
