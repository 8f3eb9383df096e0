"""Figures of one scenario in the style of the paper's Figs. 2-5, as PNG, PDF or SVG files.

A cell per joint (or output, `dawr_mj.io.figures.layout`), at most three across, each a column of
panels over time with the disturbance windows shaded: the output y against the reference y_d, the
controller state x_c, and the commanded u (a band where it chatters) with the applied sat(u) and
the actuator limits. `overlay.FMT` draws every compensator together (past two, the u panel is one
small panel per compensator, on shared y-limits, rather than five bands on top of each other);
`COMP.FMT` one compensator beside the unsaturated twin (whose x_c DAW reproduces, Theorem 1). One
legend per figure, above the cells.

Rendering uses matplotlib's Agg canvas directly (no pyplot, no global backend) with matplotlib's
default style whatever the user's matplotlibrc says, the preset's fonts and line widths
(`dawr_mj.io.figures.options`), and files without a version or date stamp, so the same traces give
the same bytes in every format. Files are written atomically.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN, effort_unit
from dawr_mj.io.figures.layout import Cell, cells, left_out, rows_of
from dawr_mj.io.figures.options import DEFAULT_FIGURES, FigureOptions, FigurePreset
from dawr_mj.io.figures.palette import (
    DISTURBANCE,
    FIXED,
    REFERENCE_ON_LIGHT,
    colours,
    line_style,
    matplotlib_colour,
)
from dawr_mj.sim.trace import RunResult, Trace

TWIN_STYLE = {"color": matplotlib_colour(FIXED[TWIN]), "linestyle": ":", "linewidth": 1.6}
REFERENCE_STYLE = {"color": matplotlib_colour(REFERENCE_ON_LIGHT), "linestyle": "--", "linewidth": 1.0}
LAW_WIDTH = 1.3
_LIMIT_STYLE = {"color": "0.3", "linewidth": 0.8, "linestyle": "-."}
_COMMAND_STYLE = {"alpha": 0.55, "linewidth": 1.0}
_APPLIED_STYLE = {"linestyle": "--", "linewidth": 1.4}
_IGNORED_RC = {"backend", "backend_fallback", "interactive"}
BUCKETS = 1500
"""Lines longer than 2 BUCKETS samples are drawn as a min/max envelope of BUCKETS buckets."""
SMALL_MULTIPLES_PAST = 2
"""An overlay of more compensators than this draws u one small panel per compensator."""
_METADATA = {"png": {"Software": None}, "pdf": {"CreationDate": None}, "svg": {"Date": None}}
"""No creation date or software stamp: the bytes depend on the traces only."""
_SAVE_RC = {"svg.hashsalt": "dawr_mj", "svg.fonttype": "none", "pdf.fonttype": 42}
"""Fixed SVG ids (else random per run); text kept as text, editable in a paper's figure."""


def write_figures(result: RunResult, out_dir: Path, *, effort_limit: np.ndarray | None = None,
                  options: FigureOptions = DEFAULT_FIGURES) -> list[Path]:
    """overlay.FMT and one COMP.FMT per compensator in out_dir (`draw_figures`); returns the files written."""
    out_dir = Path(out_dir)
    written = []
    for stem, fig in draw_figures(result, effort_limit=effort_limit, options=options).items():
        written.append(out_dir / options.file_name(stem))
        save_as_chosen(fig, written[-1], options)
    return written


def draw_figures(result: RunResult, *, effort_limit: np.ndarray | None = None,
                 options: FigureOptions = DEFAULT_FIGURES) -> dict[str, Figure]:
    """{file stem: figure}: `overlay` with every compensator, then one per compensator.

    Every figure of a scenario shares the overlay's y-limits, panel by panel, so that figures put
    side by side compare by eye (none's overshoot is not shrunk by an axis of its own).
    """
    overlay = _draw(result, list(result.traces.values()), _who(result), effort_limit, options)
    limits = {ax.get_label(): ax.get_ylim() for ax in overlay.axes if ax.get_label().startswith(_PANELS)}
    figures = {"overlay": overlay}
    for label, trace in result.traces.items():
        figures[label] = _draw(result, [trace], label, effort_limit, options, ylim=limits)
    return figures


def _who(result: RunResult) -> str:
    """The overlay's title part: the laws drawn, or their number when the names would not fit."""
    labels = list(result.traces)
    return ", ".join(labels) if len(labels) <= 3 else f"{len(labels)} compensators"


_PANELS = ("y", "x_c", "u")
"""A cell's panels, top to bottom; axes are labelled `y.K`, `x_c.K` (K: the output's index) and
`u.I` (I: the joint's), also each of an overlay's small multiples."""
THEOREM1_TOLERANCE = 1e-9
"""|x_c - the twin's x_c| below this fraction of the twin's peak |x_c| counts as equal (Theorem 1:
round-off); the figure then says so, since the two lines are drawn one on the other."""


def _bracket(unit: str) -> str:
    return f" [{unit}]" if unit else ""


@dataclass
class _Canvas:
    """What every panel of one figure draws from."""

    result: RunResult
    traces: list[Trace]
    colours: dict[str, tuple[float, float, float]]
    style: FigurePreset
    effort_limit: np.ndarray | None
    small_multiples: bool

    def width(self, points: float) -> float:
        return points * self.style.line_scale


def _draw(result: RunResult, traces: list[Trace], title: str, effort_limit: np.ndarray | None,
          options: FigureOptions = DEFAULT_FIGURES, *,
          ylim: dict[str, tuple[float, float]] | None = None) -> Figure:
    """One figure of `traces` (and the twin): its cells in rows, one legend and title above them;
    `ylim`: {panel label: limits} (as `draw_figures` reads them off the overlay)."""
    style = options.style
    canvas = _Canvas(result, traces, {k: matplotlib_colour(v) for k, v in colours(result.traces).items()},
                     style, effort_limit, small_multiples=len(traces) > SMALL_MULTIPLES_PAST)
    rows = rows_of(cells(result.twin, list(result.traces.values()), options.joints), style.max_columns)
    heights = [max(len(_panels(cell, canvas)) for cell in row) for row in rows]
    columns = max(len(row) for row in rows)
    with matplotlib.rc_context(rc=_rc(style)):
        fig = Figure(figsize=style.figure_size(columns, sum(heights)), dpi=style.dpi, layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.add_gridspec(sum(heights), columns)
        first_row = 0
        for row, height in zip(rows, heights, strict=True):
            for column, cell in enumerate(row):
                _draw_cell(fig, [grid[first_row + k, column] for k in range(height)], cell, canvas)
            first_row += height
        if ylim is not None:  # the overlay's limits, panel by panel
            for ax in fig.axes:
                ax.set_ylim(ylim[ax.get_label()])
        handles = _legend_handles(canvas)
        across = style.legend_columns(fig.get_figwidth())
        rows_needed = -(-len(handles) // across)
        # as few rows as fit, evenly filled; the title heads the legend (a suptitle and an outside
        # legend would be drawn one on the other)
        heading = f"{getattr(result.scenario, 'name', '')} ({title})"
        if omitted := left_out(result.twin, list(result.traces.values()), options.joints):
            heading += f"\nnot drawn, never at the effort limit: {_names_list(omitted)}"
        fig.legend(handles=handles, loc="outside upper center", fontsize=style.legend_size,
                   ncols=-(-len(handles) // rows_needed), frameon=False, title=heading,
                   title_fontsize=style.font_size)
    return fig


def _names_list(names: list[str]) -> str:
    """Names sharing a stem written once: "panda_joint1, 3, 5" (a narrow figure's heading)."""
    stem = os.path.commonprefix(names).rstrip("0123456789")
    if len(names) < 2 or not stem:
        return ", ".join(names)
    return ", ".join([names[0], *(name[len(stem):] for name in names[1:])])


def _rc(style: FigurePreset) -> dict:
    defaults = {k: v for k, v in matplotlib.rcParamsDefault.items() if k not in _IGNORED_RC}
    sizes = {"font.size": style.font_size, "axes.titlesize": style.font_size,
             "axes.labelsize": style.font_size, "xtick.labelsize": style.tick_size,
             "ytick.labelsize": style.tick_size, "axes.linewidth": 0.8 * style.line_scale ** 0.5}
    return {**defaults, **sizes, **_SAVE_RC}


def _panels(cell: Cell, canvas: _Canvas) -> list[tuple[str, Trace | None]]:
    """A cell's panels, top to bottom: (kind, the one law an effort small multiple draws, or None)."""
    panels: list[tuple[str, Trace | None]] = []
    if cell.output is not None:
        panels += [("y", None), ("x_c", None)]
    if cell.actuator is not None:
        panels += [("u", trace) for trace in canvas.traces] if canvas.small_multiples else [("u", None)]
    return panels


def _draw_cell(fig: Figure, slots: list, cell: Cell, canvas: _Canvas) -> None:
    """One cell's panels in `slots` (grid slots, top to bottom), sharing its time axis."""
    panels = _panels(cell, canvas)
    axes = []
    for slot, (kind, _) in zip(slots, panels, strict=False):
        ax = fig.add_subplot(slot, sharex=axes[0] if axes else None)
        ax.set_label(f"{kind}.{cell.output if kind != 'u' else cell.actuator}")
        axes.append(ax)
    efforts = [ax for ax, (kind, _) in zip(axes, panels, strict=True) if kind == "u"]
    for ax in efforts[1:]:  # small multiples: one effort scale, so the laws compare by eye
        ax.sharey(efforts[0])
    for ax, (kind, law) in zip(axes, panels, strict=True):
        if kind == "y":
            _draw_output(ax, cell.output, canvas)
        elif kind == "x_c":
            _draw_state(ax, cell.output, canvas)
        else:
            _draw_effort(ax, cell.actuator, [law] if law is not None else canvas.traces, canvas)
        _shade_disturbances(ax, canvas.result)
        ax.grid(True, linewidth=0.4, alpha=0.6)
        ax.tick_params(labelbottom=ax is axes[-1])
    axes[0].set_title(cell.title, fontsize=canvas.style.font_size)
    axes[-1].set_xlabel("t [s]")


def _output_unit(canvas: _Canvas, k: int) -> str:
    twin = canvas.result.twin
    return twin.output_units[k] if len(twin.output_units) == len(twin.output_names) else ""


def _law_style(trace: Trace, canvas: _Canvas) -> dict:
    if trace is canvas.result.twin:
        return {**TWIN_STYLE, "linewidth": canvas.width(TWIN_STYLE["linewidth"])}
    return {"color": canvas.colours[trace.label], "linestyle": line_style(trace.label),
            "linewidth": canvas.width(LAW_WIDTH)}


def _draw_output(ax, k: int, canvas: _Canvas) -> None:
    twin = canvas.result.twin
    _line(ax, twin.t, twin.y_d[:, k], **{**REFERENCE_STYLE, "linewidth": canvas.width(1.0)})
    for trace in (*canvas.traces, twin):  # labelled for whoever reads the figure's lines back
        _line(ax, trace.t, trace.y[:, k], label=trace.label, **_law_style(trace, canvas))
    ax.set_ylabel(f"$y${_bracket(_output_unit(canvas, k))}")  # the cell's title names the output


def _draw_state(ax, k: int, canvas: _Canvas) -> None:
    twin = canvas.result.twin
    for trace in (*canvas.traces, twin):
        _line(ax, trace.t, trace.x_c[:, k], **_law_style(trace, canvas))
    unit = _output_unit(canvas, k)
    ax.set_ylabel(f"$x_c${_bracket(unit + ' s' if unit else '')}")
    if len(canvas.traces) == 1:
        _note_theorem1(ax, canvas.traces[0], twin, k, unit, canvas.style.legend_size)


def _draw_effort(ax, i: int, laws: list[Trace], canvas: _Canvas) -> None:
    for trace in laws:
        colour = canvas.colours[trace.label]
        _band(ax, trace.t, trace.u[:, i], color=colour, alpha=_COMMAND_STYLE["alpha"],
              linewidth=canvas.width(_COMMAND_STYLE["linewidth"]))
        _line(ax, trace.t, trace.sat_u[:, i], color=colour, linestyle=_APPLIED_STYLE["linestyle"],
              linewidth=canvas.width(_APPLIED_STYLE["linewidth"]))
    if canvas.effort_limit is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * canvas.effort_limit[i], **{**_LIMIT_STYLE, "linewidth": canvas.width(0.8)})
    twin = canvas.result.twin
    unit = effort_unit(twin.joint_units[i] if len(twin.joint_units) == twin.u.shape[1] else "")
    if canvas.small_multiples:  # the panel's law, in its colour: the legend alone would not say which
        ax.set_ylabel(f"{laws[0].label}\neffort{_bracket(unit)}", color=canvas.colours[laws[0].label])
    else:
        ax.set_ylabel(f"effort{_bracket(unit)}")


def _legend_handles(canvas: _Canvas) -> list:
    """The figure's one legend: the reference, the laws and the twin, the effort panels' line
    styles (the laws' colours say whose), the limit and the disturbance shade."""
    grey = "0.4"
    reference = {**REFERENCE_STYLE, "linewidth": canvas.width(1.0)}
    handles = [Line2D([], [], label="reference $y_d$", **reference)]
    rows = (*canvas.traces, canvas.result.twin)
    handles += [Line2D([], [], label=trace.label, **_law_style(trace, canvas)) for trace in rows]
    handles += [Patch(facecolor=grey, edgecolor=grey, alpha=_COMMAND_STYLE["alpha"], label="$u$ commanded"),
                Line2D([], [], color=grey, linestyle=_APPLIED_STYLE["linestyle"],
                       linewidth=canvas.width(_APPLIED_STYLE["linewidth"]), label="sat$(u)$ applied")]
    if canvas.effort_limit is not None:
        limit = {**_LIMIT_STYLE, "linewidth": canvas.width(0.8)}
        handles.append(Line2D([], [], label="effort limit", **limit))
    if getattr(canvas.result.scenario, "disturbances", []):
        handles.append(Patch(facecolor=matplotlib_colour(DISTURBANCE), alpha=0.12, label="disturbance"))
    return handles


def _note_theorem1(ax, trace: Trace, twin: Trace, j: int, unit: str, size: float) -> None:
    """Where the law's x_c equals the twin's (DAW, Theorem 1) the twin's dotted line hides it: say so."""
    n = min(trace.t.size, twin.t.size)
    gap = float(np.max(np.abs(trace.x_c[:n, j] - twin.x_c[:n, j]))) if n else np.inf
    peak = float(np.max(np.abs(twin.x_c[:n, j]))) if n else 0.0
    if trace.status == "ok" and peak > 0 and gap <= THEOREM1_TOLERANCE * peak:
        shown = f"{gap:.1e}" + (f" {unit} s" if unit else "")
        # short lines, to fit a paper column's panel; outside the layout, which would shrink the axes
        note = ax.annotate(f"$x_c$ = twin's (Theorem 1)\nmax |diff.| {shown}", xy=(0.01, 0.03),
                           xycoords="axes fraction", fontsize=size, color="0.25",
                           bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 1.0})
        note.set_in_layout(False)


def _buckets(n: int) -> np.ndarray:
    return np.linspace(0, n, BUCKETS + 1).astype(int)


def _envelope(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples a plot can show: per bucket of consecutive samples its minimum and maximum, in
    time order. A chattering signal keeps its band, a spike its peak; a column of pixels cannot
    show more, and drawing 10^5 points per line is what makes figures slow."""
    n = t.size
    if n <= 2 * BUCKETS:
        return t, v
    edges = _buckets(n)
    starts = edges[:-1]
    bucket = np.repeat(np.arange(starts.size), np.diff(edges))  # each sample's bucket
    lo = np.minimum.reduceat(v, starts)
    hi = np.maximum.reduceat(v, starts)
    i = _first_in_bucket(v == lo[bucket], bucket, starts)  # where each bucket's minimum is
    k = _first_in_bucket(v == hi[bucket], bucket, starts)  # and its maximum
    index = np.column_stack([np.minimum(i, k), np.maximum(i, k)]).ravel()  # in time order
    return t[index], v[index]


def _first_in_bucket(hit: np.ndarray, bucket: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Per bucket, the first sample where `hit` holds; its first sample where none does (a bucket
    whose extreme is NaN)."""
    first = starts.copy()
    hits = np.flatnonzero(hit)
    found, at = np.unique(bucket[hits], return_index=True)  # hits are sorted: the first per bucket
    first[found] = hits[at]
    return first


def _line(ax, t: np.ndarray, v: np.ndarray, **style) -> None:
    ax.plot(*_envelope(t, v), **style)


def _band(ax, t: np.ndarray, v: np.ndarray, *, color, alpha: float, linewidth: float) -> None:
    """A long signal as the filled band between its bucket minima and maxima (one polygon, not
    thousands of zigzag segments in a PDF); its edge keeps a smooth stretch visible as a line."""
    n = t.size
    if n <= 2 * BUCKETS:
        ax.plot(t, v, color=color, alpha=alpha, linewidth=linewidth)
        return
    starts = _buckets(n)[:-1]
    lo, hi = np.minimum.reduceat(v, starts), np.maximum.reduceat(v, starts)
    ax.fill_between(t[starts], lo, hi, facecolor=color, edgecolor=color, alpha=alpha, linewidth=linewidth)


def _shade_disturbances(ax, result: RunResult) -> None:
    for d in getattr(result.scenario, "disturbances", []):
        ax.axvspan(d.start, d.end, color=matplotlib_colour(DISTURBANCE), alpha=0.12, linewidth=0)


def save_as_chosen(fig: Figure, path: Path, options: FigureOptions) -> None:
    """`save_figure` in `options`' format at its preset's dpi."""
    save_figure(fig, path, fmt=options.fmt, dpi=options.style.dpi)


def save_figure(fig: Figure, path: Path, *, fmt: str, dpi: float) -> None:
    """Write `fig` to `path` atomically as `fmt` (one of `FORMATS`), the same bytes for the same
    figure (no date, no software stamp, fixed SVG ids)."""
    buffer = io.BytesIO()
    with matplotlib.rc_context(rc=_SAVE_RC):
        fig.savefig(buffer, format=fmt, dpi=dpi, metadata=_METADATA[fmt])
    write_atomic(path, buffer.getvalue())
