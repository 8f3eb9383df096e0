"""Figures of one scenario in the style of the paper's Figs. 2-5, as PNG, PDF or SVG files.

A cell per joint (or output, `dawr_mj.io.figures.layout`), at most three across, each a column of
panels over time with the disturbance windows shaded: the output y against the reference y_d, the
controller state x_c, and the commanded u (a band where it chatters) with the applied sat(u) and
the actuator limits. `overlay.FMT` draws every compensator together (past two, the u panel is one
small panel per compensator, on shared y-limits, rather than five bands on top of each other);
`COMP.FMT` one compensator beside the unsaturated twin (whose x_c DAW reproduces, Theorem 1). One
legend per figure, above the cells; its swatches are drawn as the panels' artists are (a band of
the law's colour for u commanded, the law's own line for sat(u)).

Line styles follow the paper: the reference is the dotted black line, the unsaturated twin a thin
grey dash-dot ("unsaturated twin"), each law its colour, line style and a sparse marker
(`dawr_mj.io.figures.palette`), so that laws stay apart in greyscale.

The effort axis spans +-`EFFORT_SPAN` u_max, whatever u does: what windup is about (sat(u) at the
limit, the limits, when u leaves them) stays readable, where an axis fitted to u (-40,000 N m
against 12 N m in panda_push_scale, 2000 N against 100 N in the paper's 5.2) flattened it all to
one line. u beyond the edge is clipped there, and its peak is marked at the edge (a triangle at
its time) and written inside the panel ("none: u peak -4.1e4 N m, 4.57 s"). A symmetric-log
or broken axis was not chosen: it would bend sat(u)'s flat stretch and the distance between u and
the limit that the eye reads, unlike the paper's linear axes; the peak's value is a number anyway.

Rendering uses matplotlib's Agg canvas directly (no pyplot, no global backend) with matplotlib's
default style whatever the user's matplotlibrc says, the preset's fonts and line widths
(`dawr_mj.io.figures.options`), and files without a version or date stamp, so the same traces give
the same bytes in every format. Files are written atomically.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN, effort_unit
from dawr_mj.io.figures.layout import SMALL_MULTIPLES_PAST, Cell, cells, fit_page, left_out
from dawr_mj.io.figures.options import DEFAULT_FIGURES, FigureOptions, FigurePreset
from dawr_mj.io.figures.palette import (
    DISTURBANCE_SHADE,
    FIXED,
    REFERENCE_LINE_STYLE,
    REFERENCE_ON_LIGHT,
    TWIN_LINE_STYLE,
    colours,
    line_style,
    marker,
    matplotlib_colour,
)
from dawr_mj.sim.trace import RunResult, Trace

TWIN_STYLE = {"color": matplotlib_colour(FIXED[TWIN]), "linestyle": TWIN_LINE_STYLE, "linewidth": 1.0}
TWIN_NAME = "unsaturated twin"
"""The twin's legend entry (its lines keep the row's label, `TWIN`)."""
REFERENCE_STYLE = {"color": matplotlib_colour(REFERENCE_ON_LIGHT), "linestyle": REFERENCE_LINE_STYLE,
                   "linewidth": 1.2}
LAW_WIDTH = 1.3
MARKER_SPACING = 0.1
"""A law's markers every this fraction of its samples (of the run's time): sparse, ten per line."""
MARKER_SIZE = 3.5
LIMIT_LABEL = "_effort limit"
"""The limit lines' label (a leading _: matplotlib's legends leave it out; the figure's has its own entry)."""
_LIMIT_STYLE = {"color": "0.15", "linewidth": 0.8, "linestyle": (0, (6, 3))}
_COMMAND_STYLE = {"alpha": 0.35, "linewidth": 0.6}
_APPLIED_WIDTH = 1.2
EFFORT_SPAN = 1.3
"""The effort axis runs over +-EFFORT_SPAN times the joint's limit (see the module docstring)."""
_EDGE_INSET = 0.01
DISTURBANCE_ALPHA = 0.15
_IGNORED_RC = {"backend", "backend_fallback", "interactive"}
BUCKETS = 1500
"""Lines longer than 2 BUCKETS samples are drawn as a min/max envelope of BUCKETS buckets."""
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

    Every figure of a scenario draws the overlay's cells and shares its y-limits, panel by panel,
    so that figures put side by side compare by eye (none's overshoot is not shrunk by an axis of
    its own).
    """
    page = _page(result, options)
    overlay = _draw(result, list(result.traces.values()), _who(result), effort_limit, options, page=page)
    limits = {ax.get_label(): ax.get_ylim() for ax in overlay.axes if ax.get_label().startswith(_PANELS)}
    figures = {"overlay": overlay}
    for label, trace in result.traces.items():
        figures[label] = _draw(result, [trace], label, effort_limit, options, ylim=limits, page=page)
    return figures


@dataclass(frozen=True)
class _Page:
    """The cells of a scenario's figures, in rows, and the heading's lines on the joints not drawn."""

    rows: list[list[Cell]]
    notes: list[str]


def _page(result: RunResult, options: FigureOptions) -> _Page:
    saturated = list(result.traces.values())
    rows, dropped = fit_page(cells(result.twin, saturated, options.joints), options.style, len(saturated))
    notes = []
    if omitted := left_out(result.twin, saturated, options.joints):
        notes.append(f"not drawn, never at the effort limit: {_names_list(omitted)}")
    if dropped:
        names = _names_list([cell.title.removesuffix(" effort") for cell in dropped])
        notes.append(f"not drawn, no room on a {options.preset} page: {names}")
    return _Page(rows, notes)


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
          ylim: dict[str, tuple[float, float]] | None = None, page: _Page | None = None) -> Figure:
    """One figure of `traces` (and the twin): its cells in rows (`page`, else those of `_page`),
    one legend and title above them; `ylim`: {panel label: limits} (as `draw_figures` reads them
    off the overlay)."""
    style = options.style
    canvas = _Canvas(result, traces, {k: matplotlib_colour(v) for k, v in colours(result.traces).items()},
                     style, effort_limit, small_multiples=len(traces) > SMALL_MULTIPLES_PAST)
    page = page or _page(result, options)
    heights = [max(len(_panels(cell, canvas)) for cell in row) for row in page.rows]
    columns = max(len(row) for row in page.rows)
    across = math.lcm(*(len(row) for row in page.rows))  # grid columns: every row's cells span alike
    with matplotlib.rc_context(rc=_rc(style)):
        fig = Figure(figsize=style.figure_size(columns, sum(heights)), dpi=style.dpi, layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.add_gridspec(sum(heights), across)
        first_row = 0
        for row, height in zip(page.rows, heights, strict=True):
            span = across // len(row)  # a shorter row's cells are wider: no empty cell
            for column, cell in enumerate(row):
                slots = [grid[first_row + k, column * span:(column + 1) * span] for k in range(height)]
                _draw_cell(fig, slots, cell, canvas)
            first_row += height
        if ylim is not None:  # the overlay's limits, panel by panel
            for ax in fig.axes:
                ax.set_ylim(ylim[ax.get_label()])
        handles = _legend_handles(canvas)
        across_legend = style.legend_columns(fig.get_figwidth())
        rows_needed = -(-len(handles) // across_legend)
        # as few rows as fit, evenly filled; the title heads the legend (a suptitle and an outside
        # legend would be drawn one on the other)
        heading = "\n".join([f"{getattr(result.scenario, 'name', '')} ({title})", *page.notes])
        fig.legend(handles, [handle.get_label() for handle in handles], loc="outside upper center",
                   fontsize=style.legend_size, ncols=-(-len(handles) // rows_needed), frameon=False,
                   title=heading, title_fontsize=style.font_size, handlelength=2.6,
                   handler_map={_Swatches: HandlerTuple(ndivide=None, pad=0.1)})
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
    axes[-1].set_xlabel("time $t$ [s]")


OUTPUT_WORDS = {"m": "position", "rad": "angle", "N": "force"}
"""What an output y is, by its unit (the y panel's label)."""


def _output_unit(canvas: _Canvas, k: int) -> str:
    twin = canvas.result.twin
    return twin.output_units[k] if len(twin.output_units) == len(twin.output_names) else ""


def _law_style(trace: Trace, canvas: _Canvas, width: float = LAW_WIDTH) -> dict:
    """A law's line: its colour, line style and marker, the markers sparse and staggered law by law
    (so that seven laws' markers do not sit on one another); the twin's thin grey dash-dot."""
    if trace is canvas.result.twin:
        return {**TWIN_STYLE, "linewidth": canvas.width(TWIN_STYLE["linewidth"])}
    rank = list(canvas.result.traces).index(trace.label)
    start = MARKER_SPACING * rank / max(len(canvas.result.traces), 1)
    return {"color": canvas.colours[trace.label], "linestyle": line_style(trace.label),
            "linewidth": canvas.width(width), "marker": marker(trace.label),
            "markersize": canvas.width(MARKER_SIZE), "markevery": (start, MARKER_SPACING)}


def _draw_output(ax, k: int, canvas: _Canvas) -> None:
    twin = canvas.result.twin
    reference = {**REFERENCE_STYLE, "linewidth": canvas.width(REFERENCE_STYLE["linewidth"])}
    _line(ax, twin.t, twin.y_d[:, k], **reference)
    for trace in (*canvas.traces, twin):  # labelled for whoever reads the figure's lines back
        _line(ax, trace.t, trace.y[:, k], label=trace.label, **_law_style(trace, canvas))
    unit = _output_unit(canvas, k)  # the cell's title names the output
    ax.set_ylabel(f"{OUTPUT_WORDS.get(unit, 'output')}\n$y${_bracket(unit)}")


def _draw_state(ax, k: int, canvas: _Canvas) -> None:
    twin = canvas.result.twin
    for trace in (*canvas.traces, twin):
        _line(ax, trace.t, trace.x_c[:, k], **_law_style(trace, canvas))
    unit = _output_unit(canvas, k)
    ax.set_ylabel(f"integrator\n$x_c${_bracket(unit + ' s' if unit else '')}")
    if len(canvas.traces) == 1:
        _note_theorem1(ax, canvas.traces[0], twin, k, unit, canvas.style.legend_size)


def _effort_limit(canvas: _Canvas, i: int) -> float | None:
    limit = None if canvas.effort_limit is None else float(canvas.effort_limit[i])
    return limit if limit is not None and math.isfinite(limit) and limit > 0 else None


def _draw_effort(ax, i: int, laws: list[Trace], canvas: _Canvas) -> None:
    """u commanded (a band of the law's colour where it chatters) and sat(u) applied (the law's
    line), the limits, on +-EFFORT_SPAN u_max with u's peak marked where it leaves the axis."""
    limit = _effort_limit(canvas, i)
    # u beyond the axis is drawn at its edge (just inside, not under the frame), its peak noted
    inside = EFFORT_SPAN * limit * (1 - _EDGE_INSET) if limit is not None else np.inf
    for trace in laws:
        _band(ax, trace.t, np.clip(trace.u[:, i], -inside, inside), color=canvas.colours[trace.label],
              alpha=_COMMAND_STYLE["alpha"], linewidth=canvas.width(_COMMAND_STYLE["linewidth"]))
        _line(ax, trace.t, trace.sat_u[:, i], **_law_style(trace, canvas, _APPLIED_WIDTH))
    twin = canvas.result.twin
    unit = effort_unit(twin.joint_units[i] if len(twin.joint_units) == twin.u.shape[1] else "")
    if limit is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * limit, label=LIMIT_LABEL,
                       **{**_LIMIT_STYLE, "linewidth": canvas.width(_LIMIT_STYLE["linewidth"])})
        ax.set_ylim(-EFFORT_SPAN * limit, EFFORT_SPAN * limit)
        _note_peaks(ax, i, laws, EFFORT_SPAN * limit, unit, canvas)
    if canvas.small_multiples:  # the panel's law, in its colour: the legend alone would not say which
        ax.set_ylabel(f"{laws[0].label}\neffort $u${_bracket(unit)}", color=canvas.colours[laws[0].label])
    else:
        ax.set_ylabel(f"effort\n$u${_bracket(unit)}")


def _short(value: float) -> str:
    """A peak effort in few characters: -4.0e4, 1100, 12.3."""
    if not math.isfinite(value) or abs(value) < 1e4:
        return f"{value:.0f}" if math.isfinite(value) and abs(value) >= 100 else f"{value:.3g}"
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _note_peaks(ax, i: int, laws: list[Trace], edge: float, unit: str, canvas: _Canvas) -> None:
    """Each law whose u leaves +-edge: a triangle on the edge at its peak's time, and the peak's
    value and time written inside the panel at that edge (a law a line, in its colour)."""
    t_mid = 0.5 * sum(ax.get_xlim())
    placed = {1.0: 0, -1.0: 0}
    for trace in laws:
        u = np.nan_to_num(trace.u[:, i], nan=0.0)
        if not u.size:
            continue
        k = int(np.argmax(np.abs(u)))
        peak, when = float(u[k]), float(trace.t[k])
        if abs(peak) <= edge:
            continue
        side = 1.0 if peak > 0 else -1.0
        colour = canvas.colours[trace.label]
        ax.plot([when], [side * edge], linestyle="none", marker="^" if side > 0 else "v", color=colour,
                markersize=canvas.width(6.0), clip_on=False, zorder=5)
        who = f"{trace.label}: " if len(laws) > 1 else ""
        text = f"{who}$u$ peak {_short(peak)}{' ' + unit if unit else ''}, {when:.3g} s"  # fits a column
        left = when > t_mid  # the note on the side away from the triangle
        note = ax.annotate(text, xy=(0.01 if left else 0.99, 0.5 + 0.5 * side), xycoords="axes fraction",
                           xytext=(0, -side * (2 + 1.2 * canvas.style.legend_size * placed[side])),
                           textcoords="offset points", ha="left" if left else "right",
                           va="top" if side > 0 else "bottom", fontsize=canvas.style.legend_size,
                           color=colour, bbox={"facecolor": "white", "alpha": 0.6, "edgecolor": "none",
                                               "pad": 0.4})
        note.set_in_layout(False)
        placed[side] += 1


def _legend_handles(canvas: _Canvas) -> list:
    """The figure's one legend: the reference, the laws and the twin, the effort panels' artists
    (proxies drawn as the panels draw them: u commanded a band and sat(u) applied a line, in each
    law's colour), the limit and the disturbance shade."""
    reference = {**REFERENCE_STYLE, "linewidth": canvas.width(REFERENCE_STYLE["linewidth"])}
    handles = [Line2D([], [], label="reference $y_d$", **reference)]
    handles += [Line2D([], [], label=trace.label, **_law_style(trace, canvas)) for trace in canvas.traces]
    handles.append(Line2D([], [], label=TWIN_NAME, **_law_style(canvas.result.twin, canvas)))
    bands = tuple(Patch(facecolor=canvas.colours[t.label], edgecolor=canvas.colours[t.label],
                        alpha=_COMMAND_STYLE["alpha"], linewidth=canvas.width(_COMMAND_STYLE["linewidth"]))
                  for t in canvas.traces)
    applied = tuple(Line2D([], [], **_law_style(t, canvas, _APPLIED_WIDTH)) for t in canvas.traces)
    if canvas.traces:
        handles += [_labelled(bands, "$u$ commanded"), _labelled(applied, "sat$(u)$ applied")]
    if canvas.effort_limit is not None:
        limit = {**_LIMIT_STYLE, "linewidth": canvas.width(_LIMIT_STYLE["linewidth"])}
        handles.append(Line2D([], [], label="effort limit", **limit))
    if getattr(canvas.result.scenario, "disturbances", []):
        shade = matplotlib_colour(DISTURBANCE_SHADE)
        handles.append(Patch(facecolor=shade, alpha=DISTURBANCE_ALPHA, label="disturbance"))
    return handles


class _Swatches(tuple):
    """A legend entry of several artists side by side (one per law), with its label."""

    def get_label(self) -> str:
        return self.label


def _labelled(artists: tuple, label: str) -> _Swatches:
    entry = _Swatches(artists)
    entry.label = label
    return entry


def _note_theorem1(ax, trace: Trace, twin: Trace, j: int, unit: str, size: float) -> None:
    """Where the law's x_c equals the twin's (DAW, Theorem 1) the twin's line lies on it: say so."""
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
    t, v = _envelope(t, v)
    if "markevery" in style:  # (start, spacing) as fractions of the samples: even in time, where
        start, spacing = style["markevery"]  # a spacing along the path would bunch up where u chatters
        step = max(1, int(t.size * spacing))
        style = {**style, "markevery": (int(start * t.size) % step, step)}
    ax.plot(t, v, **style)


def _band(ax, t: np.ndarray, v: np.ndarray, *, color, alpha: float, linewidth: float) -> None:
    """A long signal as the filled band between its bucket minima and maxima (one polygon, not
    thousands of zigzag segments in a PDF); its edge keeps a smooth stretch visible as a line. A
    short one is the band of zero width around itself: drawn as the legend's swatch says."""
    starts = _buckets(t.size)[:-1] if t.size > 2 * BUCKETS else np.arange(t.size)
    lo, hi = (np.minimum.reduceat(v, starts), np.maximum.reduceat(v, starts)) if t.size else (v, v)
    ax.fill_between(t[starts], lo, hi, facecolor=color, edgecolor=color, alpha=alpha, linewidth=linewidth)


def _shade_disturbances(ax, result: RunResult) -> None:
    for d in getattr(result.scenario, "disturbances", []):
        shade = matplotlib_colour(DISTURBANCE_SHADE)
        ax.axvspan(d.start, d.end, color=shade, alpha=DISTURBANCE_ALPHA, linewidth=0)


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
