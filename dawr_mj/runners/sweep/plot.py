"""The summary figure of a sweep, and of a study (several one-axis sweeps side by side).

What a sweep's axes allow decides the figure (`summary_figure`):

- one axis: each metric against it, a line per compensator;
- two grid axes: a heatmap per metric and compensator, the plot's `x` across and the other axis
  up, each cell one point; one colour scale per metric (a row), so compensators compare by eye;
- anything else (random samples, three or more axes): each metric against `x`, a point per row,
  and a note naming the axes that vary too but are not drawn.

Colours are the palette's (`dawr_mj.io.figures.palette`); legends list the compensators in one fixed order
(`legend_order`) and sit below the panels, the title above them. Axes are labelled in words with
units (`METRIC_WORDS`: "peak error after release, panda_joint6 [rad]", not the table's column).

A row that diverged has no value, and is never drawn as one: on a line plot it is a cross in the
law's colour on the panel's top edge, named in the legend ("diverged"); on a heatmap a hatched
cell. A row counts as diverged when its simulation gave up (status "diverged") or when its error
after the release exceeded the joint's whole range of motion (`output_ranges`): the arm ran off
(the plant does not stop it at the URDF's limits), and its overshoot, measured on the other side,
would read 0 (none at 5 Hz in `robustness_panda_bandwidth`: 14.6 rad of error, 0 overshoot).
A failed row (the law raised) is not drawn; the x label counts both.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pyarrow as pa

from dawr_mj.analysis.metrics import METRICS, NEEDS_TWIN, metric_unit
from dawr_mj.conventions import TWIN, effort_unit
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.io.figures.palette import FIXED, TWIN_LINE_STYLE, colours, line_style, marker, matplotlib_colour
from dawr_mj.runners.sweep.spec import PlotSpec, SweepSpec

MAX_ANNOTATED_CELLS = 12
"""A heatmap writes each cell's value when it has at most this many cells each way."""
LOG_SPAN = 1e9
"""A logarithmic scale ends this far below the largest value: where Theorem 1 holds J is
round-off (~1e-32), which would flatten every other value."""
NO_VALUE = {"facecolor": "0.85", "hatch": "///", "edgecolor": "0.45"}
"""How a heatmap cell without a value (the run diverged or failed) is drawn."""
NO_VALUE_LABEL = "hatched grey: no value (the run diverged or failed)"
DIVERGED_STYLE = {"marker": "x", "linestyle": "none", "markersize": 6, "markeredgewidth": 1.4}
"""How a diverged row is drawn on a line plot: a cross on the panel's top edge, in the law's colour."""
DIVERGED_LABEL = "diverged (top edge)"
PEAK_ERROR = "peak_error_after_release"
METRIC_WORDS = {
    "overshoot": "overshoot",
    PEAK_ERROR: "peak error after release",
    "peak_abs_xc": "peak |x_c|",
    "xc_at_release": "x_c at release",
    "error_at_release": "error at release",
    "iae": "integral of |error|",
    "settling_time": "settling time",
    "saturated_fraction": "fraction of time saturated",
    "J": "J, eq. (12)",
    "tracking_deviation": "deviation from the twin",
    "l2_gain": "L2 gain",
    "unwinding_time": "unwinding time",
    "peak_torque_rate": "peak effort rate",
    "time_at_joint_limit": "time at a joint stop",
}
"""Each metric in words, for axis labels (the table's column names stay as they are)."""


def legend_order(labels: Iterable[str]) -> list[str]:
    """The compensators in the order every legend lists them: the built-in laws as the palette
    lists them (their rank order: none, daw, conditional, ...), then other laws as they come, the
    twin last."""
    labels = list(dict.fromkeys(labels))
    fixed = [label for label in FIXED if label in labels and label != TWIN]
    others = [label for label in labels if label not in FIXED]
    return fixed + others + ([TWIN] if TWIN in labels else [])


def summary_plot_spec(spec: SweepSpec, table) -> PlotSpec | None:
    """The spec's `plot:` block, or a default one for a single numeric axis; None: no figure."""
    if spec.plot is not None:
        return spec.plot
    axes = spec.axis_keys
    if len(axes) == 1 and pa.types.is_floating(table.schema.field(axes[0]).type):
        return PlotSpec(x=axes[0])
    return None


def metric_series(table, name: str) -> list[str]:
    """The table columns a metric name stands for: itself, or one per output (`name.OUTPUT`)."""
    if name in table.schema.names:
        return [name]
    return [c for c in table.schema.names if c.startswith(f"{name}.")]


def column_units(experiment) -> dict[str, str]:
    """Each metric column's unit for the sweep's base experiment: {"overshoot": "m", "J": "m^2 s",
    ...}, or per output {"overshoot.panda_joint6": "rad", ...} (the table's column names)."""
    output = experiment.output
    forces = [effort_unit(unit) for unit in experiment.model.joint_units]
    any_force = " or ".join(sorted(set(forces)))
    units = {}
    for j, name in enumerate(output.names):
        force = forces[j] if output.is_joint_position else any_force
        for metric in METRICS:
            column = metric if len(output.names) == 1 else f"{metric}.{name}"
            units[column] = metric_unit(metric, output.units[j], force=force, disturbance=any_force)
    return units


def output_ranges(experiment) -> dict[str, float]:
    """{peak error column: the width of its joint's range of motion} for the base experiment's
    joint position outputs whose URDF range is finite: past it, a row ran off (module docstring)."""
    output = experiment.output
    if not output.is_joint_position:
        return {}
    ranges = experiment.plant.robot_description().joint_range
    widths = {}
    for j, name in enumerate(output.names):
        lower, upper = ranges[j] if j < len(ranges) else (-math.inf, math.inf)
        if math.isfinite(upper - lower) and upper > lower:
            widths[PEAK_ERROR if len(output.names) == 1 else f"{PEAK_ERROR}.{name}"] = float(upper - lower)
    return widths


def _words(column: str) -> str:
    """A metric column in words: "peak error after release, panda_joint6"."""
    metric, _, output = column.partition(".")
    words = METRIC_WORDS.get(metric, metric.replace("_", " "))
    return f"{words}, {output}" if output else words


def _with_unit(column: str, units: Mapping[str, str]) -> str:
    unit = units.get(column, "")
    return f"{_words(column)} [{unit}]" if unit else _words(column)


def _is_log(column: str, plot: PlotSpec) -> bool:
    return column.split(".", 1)[0] == "J" or plot.y_scale == "log"


def _measured_against_twin(column: str) -> bool:
    return column.split(".", 1)[0] in NEEDS_TWIN  # identically zero for the twin itself


def _x_of(plot: PlotSpec, x: float) -> float:
    return 100.0 * (x / plot.relative_to - 1.0) if plot.relative_to else x


def _x_name(plot: PlotSpec) -> str:
    key = plot.x.replace("_", " ")  # a key without the spec's x_label: its words at least
    return plot.x_label or (f"mismatch of {key} [%]" if plot.relative_to else key)


def _x_label(rows: list[dict], plot: PlotSpec, columns: list[str] = (),
             ranges: Mapping[str, float] | None = None) -> str:
    diverged = sum(1 for r in rows if any(_diverged(r, c, ranges) for c in columns)) if columns else sum(
        1 for r in rows if r["status"] == "diverged")
    failed = sum(1 for r in rows if r["status"] not in ("ok", "diverged"))
    notes = ([f"{diverged} rows diverged: x on the top edge"] if diverged else []) + (
        [f"{failed} failed: not drawn"] if failed else [])
    return _x_name(plot) + (f"\n({'; '.join(notes)})" if notes else "")


def _diverged(row: dict, column: str, ranges: Mapping[str, float] | None = None) -> bool:
    """Whether the row diverged, as far as `column` is concerned: its simulation gave up, or its
    output's error after the release exceeded the joint's range (`output_ranges`)."""
    if row["status"] == "diverged":
        return True
    _, dot, output = column.partition(".")
    peak = PEAK_ERROR + dot + output
    width = (ranges or {}).get(peak)
    value = row.get(peak)
    return row["status"] == "ok" and width is not None and value is not None and float(value) > width


def _value(row: dict, column: str, ranges: Mapping[str, float] | None = None) -> float:
    """The row's metric, NaN where there is none: a diverged or failed run, an undefined metric."""
    value = row[column]
    if row["status"] != "ok" or value is None or _diverged(row, column, ranges):
        return math.nan
    return float(value)


# --------------------------------------------------------------------------------------------
# Lines and points: one axis, or more axes than a heatmap shows


def _log_axis(panel, values: list[float]) -> None:
    """A logarithmic y axis over `values` ending `LOG_SPAN` below the largest, saying so."""
    positive = [v for v in values if v > 0]
    if not positive:
        return
    if len(positive) == len(values):
        panel.set_yscale("log")
    else:  # exact zeros: linear around 0, logarithmic beyond
        panel.set_yscale("symlog", linthresh=min(positive))
    floor = max(positive) / LOG_SPAN
    if min(positive) < floor:
        panel.set_ylim(bottom=floor)
        panel.annotate(
            f"below the axis: < {1 / LOG_SPAN:.0e} of the largest (round-off)",
            xy=(0.01, 0.02),
            xycoords="axes fraction",
            fontsize=7,
            color="0.35",
        )


def _draw_panel(panel, rows: list[dict], column: str, plot: PlotSpec, *, single_axis: bool,
                ranges: Mapping[str, float] | None = None) -> None:
    """One metric column against the plot's x, one line per compensator (points only when other
    axes vary too), its diverged rows crosses on the top edge; J on a logarithmic axis."""
    comps = legend_order(r["compensator"] for r in rows)
    palette = colours(r["compensator"] for r in rows)  # table order: a run's order, as its figures
    values, crosses = [], []
    for comp in comps:
        if comp == TWIN and _measured_against_twin(column):
            continue
        mine = [r for r in rows if r["compensator"] == comp]
        ok = sorted((_x_of(plot, r[plot.x]), v) for r in mine
                    if not math.isnan(v := _value(r, column, ranges)))
        colour = matplotlib_colour(palette[comp])
        crosses += [(_x_of(plot, r[plot.x]), colour) for r in mine if _diverged(r, column, ranges)]
        if not ok:
            continue
        twin = comp == TWIN  # the twin: its dash-dot line, no markers
        style = {"color": colour, "marker": "" if twin else marker(comp),
                 "linestyle": TWIN_LINE_STYLE if twin else line_style(comp)}
        if not single_axis:
            style["linestyle"] = "none"  # other axes vary too: points, not a curve
            style["marker"] = style["marker"] or "x"
        panel.plot([p[0] for p in ok], [p[1] for p in ok], label=comp, markersize=4, **style)
        values += [p[1] for p in ok]
    if _is_log(column, plot):
        _log_axis(panel, values)
    panel.set_xscale(plot.x_scale)
    panel.grid(True, alpha=0.3)
    for x, colour in crosses:  # on the top edge whatever the scale: a diverged row has no value
        panel.plot([x], [1.0], transform=panel.get_xaxis_transform(), clip_on=False, color=colour,
                   label=DIVERGED_LABEL, **DIVERGED_STYLE)


def _legend_below(fig, panels) -> None:
    """One legend for the figure, in `legend_order`, below the panels (the title is above them)."""
    handles = {}
    for panel in panels:
        for handle, label in zip(*panel.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    diverged = handles.pop(DIVERGED_LABEL, None)
    order = legend_order(handles)
    entries = [handles[label] for label in order]
    if diverged is not None:  # the cross in black: each drawn cross has its law's colour
        from matplotlib.lines import Line2D

        entries.append(Line2D([], [], color="black", **DIVERGED_STYLE))
        order.append(DIVERGED_LABEL)
    if order:
        fig.legend(entries, order, loc="outside lower center", ncol=len(order), fontsize=8, frameon=False)


def _lines_figure(plt, table, plot: PlotSpec, columns: list[str], units: Mapping[str, str], *,
                  axes: list[str], title: str, ranges: Mapping[str, float] | None = None):
    rows = table.to_pylist()
    fig, panels = plt.subplots(len(columns), 1, figsize=(7.0, 2.3 * len(columns) + 1.0), sharex=True,
                               squeeze=False, layout="constrained")
    for panel, column in zip(panels[:, 0], columns, strict=True):
        _draw_panel(panel, rows, column, plot, single_axis=len(axes) == 1, ranges=ranges)
        panel.set_ylabel(_with_unit(column, units), fontsize=8)
    label = _x_label(rows, plot, columns, ranges)
    others = [a for a in axes if a != plot.x]
    if others:
        verb = "varies" if len(others) == 1 else "vary"
        label += f"\n{', '.join(others)} {verb} too: a point per row, not drawn"
    panels[-1, 0].set_xlabel(label)
    if title:
        fig.suptitle(title, fontsize=10)
    _legend_below(fig, panels[:, 0])
    return fig


# --------------------------------------------------------------------------------------------
# Heatmaps: two grid axes


def _levels(rows: list[dict], key: str) -> list:
    """The axis's distinct values in table order (ascending for numbers: the table is sorted)."""
    return list({json.dumps(r[key]): r[key] for r in rows}.values())


def _tick(value, plot: PlotSpec, key: str) -> str:
    if isinstance(value, float) and key == plot.x and plot.relative_to:
        return f"{_x_of(plot, value):+.0f}"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _cells(rows: list[dict], comp: str, column: str, xs: list, ys: list, x: str, y: str,
           ranges: Mapping[str, float] | None = None) -> np.ndarray:
    """(len(ys), len(xs)) values of one compensator's column; NaN where there is none."""
    where = {(json.dumps(r[x]), json.dumps(r[y])): r for r in rows if r["compensator"] == comp}
    grid = np.full((len(ys), len(xs)), math.nan)
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            row = where.get((json.dumps(xv), json.dumps(yv)))
            if row is not None:
                grid[i, j] = _value(row, column, ranges)
    return grid


def _norm(values: np.ndarray, log: bool):
    """One colour scale for a metric's row of heatmaps; logarithmic ends `LOG_SPAN` below the top."""
    from matplotlib.colors import LogNorm, Normalize

    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return Normalize(0.0, 1.0)
    positive = finite[finite > 0]
    if log and positive.size:
        top = float(positive.max())
        return LogNorm(max(float(positive.min()), top / LOG_SPAN), top, clip=True)
    return Normalize(float(finite.min()), float(finite.max()))


def _annotate(panel, grid: np.ndarray, image) -> None:
    """Each cell's value, dark on light cells and light on dark ones."""
    for (i, j), value in np.ndenumerate(grid):
        if math.isnan(value):
            continue
        r, g, b, _ = image.cmap(image.norm(value))
        ink = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"
        panel.text(j, i, f"{value:.2g}", ha="center", va="center", fontsize=6.5, color=ink)


def _heatmap_figure(plt, table, plot: PlotSpec, columns: list[str], units: Mapping[str, str], *,
                    y: str, title: str, ranges: Mapping[str, float] | None = None):
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Patch, Rectangle

    rows = table.to_pylist()
    xs, ys = _levels(rows, plot.x), _levels(rows, y)
    comps = legend_order(r["compensator"] for r in rows)
    if all(_measured_against_twin(c) for c in columns):
        comps = [c for c in comps if c != TWIN]
    palette = colours(r["compensator"] for r in rows)
    width = max(2.3, 0.5 * len(xs) + 1.1)
    height = max(1.7, 0.32 * len(ys) + 1.0)
    fig, panels = plt.subplots(len(columns), len(comps), squeeze=False, layout="constrained",
                               figsize=(width * len(comps) + 1.2, height * len(columns) + 0.9))
    annotate = len(xs) <= MAX_ANNOTATED_CELLS and len(ys) <= MAX_ANNOTATED_CELLS
    any_missing = False
    for r, column in enumerate(columns):
        shown = [c for c in comps if not (c == TWIN and _measured_against_twin(column))]
        grids = {c: _cells(rows, c, column, xs, ys, plot.x, y, ranges) for c in shown}
        cells = np.concatenate([g.ravel() for g in grids.values()])
        norm = _norm(cells, _is_log(column, plot))
        image = None
        for k, comp in enumerate(comps):
            panel = panels[r, k]
            if comp not in grids:
                panel.axis("off")
                panel.text(0.5, 0.5, f"{column.split('.', 1)[0]}: measured\nagainst the twin",
                           ha="center", va="center", fontsize=7, color="0.4", transform=panel.transAxes)
                continue
            grid = grids[comp]
            cmap = plt.get_cmap("viridis").with_extremes(bad=NO_VALUE["facecolor"])
            image = panel.imshow(np.ma.masked_invalid(grid), cmap=cmap, norm=norm, origin="lower",
                                 aspect="auto", interpolation="nearest")
            for i, j in zip(*np.nonzero(np.isnan(grid)), strict=True):
                any_missing = True
                panel.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, linewidth=0,
                                          hatch=NO_VALUE["hatch"], edgecolor=NO_VALUE["edgecolor"]))
            if annotate:
                _annotate(panel, grid, image)
            panel.set_xticks(range(len(xs)), [_tick(v, plot, plot.x) for v in xs], fontsize=7,
                             rotation=45 if len(xs) > 6 else 0)
            panel.set_yticks(range(len(ys)), [_tick(v, plot, y) for v in ys], fontsize=7)
            panel.set_title(comp if r == 0 else "", fontsize=9, color=matplotlib_colour(palette[comp]),
                            fontweight="bold")
            if r == len(columns) - 1:
                panel.set_xlabel(_x_name(plot), fontsize=8)
            if k == 0:
                panel.set_ylabel(y.replace("_", " "), fontsize=8)
        if image is not None:
            bar = fig.colorbar(image, ax=list(panels[r, :]), shrink=0.95, pad=0.01)
            label = _with_unit(column, units)
            if isinstance(norm, LogNorm) and np.nanmin(cells) < norm.vmin:
                label += f"\n(darkest: below {1 / LOG_SPAN:.0e} of the largest)"
            bar.set_label(label, fontsize=7)
            bar.ax.tick_params(labelsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    if any_missing:
        fig.legend(handles=[Patch(**NO_VALUE, label=NO_VALUE_LABEL)], loc="outside lower center",
                   fontsize=8, frameon=False)
    return fig


# --------------------------------------------------------------------------------------------
# The figures


def _save(fig, path: Path, fmt: str = "png") -> None:
    from dawr_mj.io.figures.overlay import save_figure

    save_figure(fig, Path(path), fmt=fmt, dpi=120)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def summary_figure(table, plot: PlotSpec, *, axes: list[str], grid_axes: list[str] | None = None,
                   units: Mapping[str, str] | None = None, title: str = "",
                   ranges: Mapping[str, float] | None = None):
    """The sweep's summary as a matplotlib Figure (the caller closes it): heatmaps when `axes` are
    exactly two grid axes (`grid_axes`: those of `axes` under the spec's `grid`), else one panel
    per metric column against the plot's x. `units`: each metric column's unit (`column_units`);
    `ranges`: the outputs' ranges a row's error must stay within (`output_ranges`)."""
    plt = _pyplot()
    units = units or {}
    columns = [c for name in plot.metrics for c in metric_series(table, name)]
    grid_axes = list(axes) if grid_axes is None else grid_axes
    if len(axes) == 2 and set(axes) == set(grid_axes):
        other = next(a for a in axes if a != plot.x)
        return _heatmap_figure(plt, table, plot, columns, units, y=other, title=title, ranges=ranges)
    return _lines_figure(plt, table, plot, columns, units, axes=axes, title=title, ranges=ranges)


def plot_summary(table, plot: PlotSpec, path: Path, *, axes: list[str], grid_axes: list[str] | None = None,
                 units: Mapping[str, str] | None = None, title: str = "",
                 ranges: Mapping[str, float] | None = None) -> None:
    """Write `summary_figure` as a PNG at `path` (atomically)."""
    fig = summary_figure(table, plot, axes=axes, grid_axes=grid_axes, units=units, title=title, ranges=ranges)
    _save(fig, path)
    _pyplot().close(fig)


def plot_study(sweeps: list[tuple[object, PlotSpec]], path: Path, *, title: str = "",
               units: Mapping[str, str] | None = None, ranges: Mapping[str, float] | None = None) -> None:
    """Write a figure of several one-axis sweeps side by side, in the format `path`'s suffix
    names (`study_figure_format`): one column per (table, plot) pair, one row per metric (the
    i-th metric of every plot: they must have as many), one line per compensator, the legend once."""
    plt = _pyplot()
    units = units or {}
    counts = {len(plot.metrics) for _, plot in sweeps}
    if len(counts) != 1:
        raise ValueError("the sweeps of one study figure must plot as many metrics each")
    n_metrics = counts.pop()
    fig, panels = plt.subplots(n_metrics, len(sweeps), figsize=(3.6 * len(sweeps), 2.5 * n_metrics + 1.0),
                               squeeze=False, layout="constrained")
    for col, (table, plot) in enumerate(sweeps):
        rows = table.to_pylist()
        for i, name in enumerate(plot.metrics):
            columns = metric_series(table, name)
            if len(columns) != 1:
                raise ValueError(f"'{name}' names {len(columns)} columns; a study panel shows one "
                                 "(METRIC.OUTPUT)")
            _draw_panel(panels[i, col], rows, columns[0], plot, single_axis=True, ranges=ranges)
            if col == 0:
                panels[i, col].set_ylabel(_with_unit(name, units), fontsize=8)
        shown = [c for name in plot.metrics for c in metric_series(table, name)]
        panels[-1, col].set_xlabel(_x_label(rows, plot, shown, ranges), fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    _legend_below(fig, panels.ravel())
    _save(fig, path, study_figure_format(Path(path)))
    plt.close(fig)


def study_figure_format(path: Path) -> str:
    """The format a study figure is written in: its suffix's, one of `FORMATS` (png, pdf, svg); a
    `ScenarioError` naming --figure for any other."""
    from dawr_mj.io.figures.options import FORMATS

    fmt = Path(path).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        endings = ", ".join(f".{name}" for name in FORMATS)
        # the path as the file: a long path shown as the value would be cut before its suffix
        raise ScenarioError([Problem(str(path), "--figure", Path(path).suffix,
                                     f"a file name ending in {endings}: the format it is written in")])
    return fmt
