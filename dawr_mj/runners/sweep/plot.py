"""The summary figure of a sweep, and of a study (several one-axis sweeps side by side).

What a sweep's axes allow decides the figure (`summary_figure`):

- one axis: each metric against it, a line per compensator;
- two grid axes: a heatmap per metric and compensator, the plot's `x` across and the other axis
  up, each cell one point; one colour scale per metric (a row), so compensators compare by eye;
- anything else (random samples, three or more axes): each metric against `x`, a point per row,
  and a note naming the axes that vary too but are not drawn.

Colours are the palette's (`dawr_mj.io.figures.palette`); legends list the compensators in one fixed order
(`legend_order`) and sit below the panels, the title above them.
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
from dawr_mj.io.figures.palette import FIXED, colours, line_style, marker, matplotlib_colour
from dawr_mj.runners.sweep.spec import PlotSpec, SweepSpec

MAX_ANNOTATED_CELLS = 12
"""A heatmap writes each cell's value when it has at most this many cells each way."""
LOG_SPAN = 1e9
"""A logarithmic scale ends this far below the largest value: where Theorem 1 holds J is
round-off (~1e-32), which would flatten every other value."""
NO_VALUE = {"facecolor": "0.85", "hatch": "///", "edgecolor": "0.45"}
"""How a heatmap cell without a value (the run diverged or failed) is drawn."""
NO_VALUE_LABEL = "hatched grey: no value (the run diverged or failed)"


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


def _with_unit(column: str, units: Mapping[str, str]) -> str:
    unit = units.get(column, "")
    return f"{column} [{unit}]" if unit else column


def _is_log(column: str, plot: PlotSpec) -> bool:
    return column.split(".", 1)[0] == "J" or plot.y_scale == "log"


def _measured_against_twin(column: str) -> bool:
    return column.split(".", 1)[0] in NEEDS_TWIN  # identically zero for the twin itself


def _x_of(plot: PlotSpec, x: float) -> float:
    return 100.0 * (x / plot.relative_to - 1.0) if plot.relative_to else x


def _x_name(plot: PlotSpec) -> str:
    return plot.x_label or (f"mismatch of {plot.x} [%]" if plot.relative_to else plot.x)


def _x_label(rows: list[dict], plot: PlotSpec) -> str:
    failed = sum(1 for r in rows if r["status"] != "ok")
    return _x_name(plot) + (f"\n({failed} rows diverged or failed: not drawn)" if failed else "")


def _value(row: dict, column: str) -> float:
    """The row's metric, NaN where there is none: a diverged or failed run, an undefined metric."""
    value = row[column]
    return float(value) if row["status"] == "ok" and value is not None else math.nan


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


def _draw_panel(panel, rows: list[dict], column: str, plot: PlotSpec, *, single_axis: bool) -> None:
    """One metric column against the plot's x, one line per compensator (points only when other
    axes vary too); J on a logarithmic axis."""
    comps = legend_order(r["compensator"] for r in rows)
    palette = colours(r["compensator"] for r in rows)  # table order: a run's order, as its figures
    values = []
    for comp in comps:
        if comp == TWIN and _measured_against_twin(column):
            continue
        ok = sorted((_x_of(plot, r[plot.x]), v) for r in rows
                    if r["compensator"] == comp and not math.isnan(v := _value(r, column)))
        if not ok:
            continue
        twin = comp == TWIN  # the twin: a dashed line, no markers
        style = {"color": matplotlib_colour(palette[comp]), "marker": "" if twin else marker(comp),
                 "linestyle": "--" if twin else line_style(comp)}
        if not single_axis:
            style["linestyle"] = "none"  # other axes vary too: points, not a curve
            style["marker"] = style["marker"] or "x"
        panel.plot([p[0] for p in ok], [p[1] for p in ok], label=comp, markersize=4, **style)
        values += [p[1] for p in ok]
    if _is_log(column, plot):
        _log_axis(panel, values)
    panel.set_xscale(plot.x_scale)
    panel.grid(True, alpha=0.3)


def _legend_below(fig, panels) -> None:
    """One legend for the figure, in `legend_order`, below the panels (the title is above them)."""
    handles = {}
    for panel in panels:
        for handle, label in zip(*panel.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    order = legend_order(handles)
    if order:
        fig.legend([handles[label] for label in order], order, loc="outside lower center",
                   ncol=len(order), fontsize=8, frameon=False)


def _lines_figure(plt, table, plot: PlotSpec, columns: list[str], units: Mapping[str, str], *,
                  axes: list[str], title: str):
    rows = table.to_pylist()
    fig, panels = plt.subplots(len(columns), 1, figsize=(7.0, 2.3 * len(columns) + 1.0), sharex=True,
                               squeeze=False, layout="constrained")
    for panel, column in zip(panels[:, 0], columns, strict=True):
        _draw_panel(panel, rows, column, plot, single_axis=len(axes) == 1)
        panel.set_ylabel(_with_unit(column, units), fontsize=8)
    label = _x_label(rows, plot)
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


def _cells(rows: list[dict], comp: str, column: str, xs: list, ys: list, x: str, y: str) -> np.ndarray:
    """(len(ys), len(xs)) values of one compensator's column; NaN where there is none."""
    where = {(json.dumps(r[x]), json.dumps(r[y])): r for r in rows if r["compensator"] == comp}
    grid = np.full((len(ys), len(xs)), math.nan)
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            row = where.get((json.dumps(xv), json.dumps(yv)))
            if row is not None:
                grid[i, j] = _value(row, column)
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
                    y: str, title: str):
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
        grids = {c: _cells(rows, c, column, xs, ys, plot.x, y) for c in shown}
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
                panel.set_ylabel(y, fontsize=8)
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
                   units: Mapping[str, str] | None = None, title: str = ""):
    """The sweep's summary as a matplotlib Figure (the caller closes it): heatmaps when `axes` are
    exactly two grid axes (`grid_axes`: those of `axes` under the spec's `grid`), else one panel
    per metric column against the plot's x. `units`: each metric column's unit (`column_units`)."""
    plt = _pyplot()
    units = units or {}
    columns = [c for name in plot.metrics for c in metric_series(table, name)]
    grid_axes = list(axes) if grid_axes is None else grid_axes
    if len(axes) == 2 and set(axes) == set(grid_axes):
        other = next(a for a in axes if a != plot.x)
        return _heatmap_figure(plt, table, plot, columns, units, y=other, title=title)
    return _lines_figure(plt, table, plot, columns, units, axes=axes, title=title)


def plot_summary(table, plot: PlotSpec, path: Path, *, axes: list[str], grid_axes: list[str] | None = None,
                 units: Mapping[str, str] | None = None, title: str = "") -> None:
    """Write `summary_figure` as a PNG at `path` (atomically)."""
    fig = summary_figure(table, plot, axes=axes, grid_axes=grid_axes, units=units, title=title)
    _save(fig, path)
    _pyplot().close(fig)


def plot_study(sweeps: list[tuple[object, PlotSpec]], path: Path, *, title: str = "",
               units: Mapping[str, str] | None = None) -> None:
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
            _draw_panel(panels[i, col], rows, columns[0], plot, single_axis=True)
            if col == 0:
                panels[i, col].set_ylabel(_with_unit(name, units), fontsize=8)
        panels[-1, col].set_xlabel(_x_label(rows, plot), fontsize=8)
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
