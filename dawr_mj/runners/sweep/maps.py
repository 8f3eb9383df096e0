"""A map of one law over a sweep's grid: metrics over two axes, one column of panels per value of a
third, and the points where the paper's condition (11) holds marked (a `plot: {kind: map}` block,
`sweep_spec.MapSpec`).

Each panel is a grid of cells, `x` across and `y` up, one cell per point: the law's metric, or
its ratio to another law's at the same point (`overshoot/none`). A ratio is drawn on a
logarithmic scale centred on 1 (blue: the law's value is smaller), other metrics on one scale per
row (values at or below zero on a logarithmic scale drawn as its darkest). Cells where condition
(11) holds (the table's `condition_11`: the disturbance exceeds a saturation margin of eq. (10))
are dotted. A cell without a value (a run that diverged or failed, a ratio whose denominator is
below `RATIO_FLOOR` of its largest) is grey.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from dawr_mj.runners.sweep import plot as sweep_plot
from dawr_mj.runners.sweep.plot import NO_VALUE, _pyplot, _save, _with_unit, metric_series
from dawr_mj.runners.sweep.spec import MapSpec
from dawr_mj.runners.sweep.table import CONDITION_11

CONDITION_HATCH = ".."
CONDITION_LABEL = "dotted: condition (11) holds (the disturbance exceeds a saturation margin, eq. 10)"
RATIO_SPAN = (0.5, 3.0)
"""A ratio's colour scale reaches at least 10^-0.5 and 10^0.5 and at most 10^-3 and 10^3 (beyond:
the scale's end colour)."""
RATIO_FLOOR = 1e-3
"""A ratio is drawn only where its denominator is at least this fraction of the denominator's
largest value on the map: where the other law's value is round-off (nothing saturated, say), the
ratio says nothing."""


def _levels(rows: list[dict], key: str) -> list[float]:
    """A numeric axis's distinct values, ascending (the table is sorted by its axes)."""
    return [float(value) for value in sweep_plot._levels(rows, key)]


def _edges(levels: list[float]) -> np.ndarray:
    """Cell borders halfway between levels (the outer ones as far out as the inner ones)."""
    values = np.asarray(levels, dtype=float)
    if values.size == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5])
    middle = (values[1:] + values[:-1]) / 2
    return np.concatenate([[2 * values[0] - middle[0]], middle, [2 * values[-1] - middle[-1]]])


def _value(row: dict | None, column: str) -> float:
    """The row's metric (`sweep_plot._value`), NaN where the point has no such row."""
    return math.nan if row is None else sweep_plot._value(row, column)


def _hatch(panel, cells: np.ndarray, xe: np.ndarray, ye: np.ndarray, *, hatch: str, colour: str) -> None:
    """Hatch the cells where `cells` (len(ye) - 1, len(xe) - 1) is true, without a border."""
    from matplotlib.patches import Rectangle

    for i, j in zip(*np.nonzero(cells), strict=True):
        panel.add_patch(Rectangle((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i], fill=False,
                                  linewidth=0, hatch=hatch, edgecolor=colour))


def _nearest(levels: list[float], value: float) -> float:
    return min(levels, key=lambda level: abs(level - value))


class _Grid:
    """The table's rows by point (x, y, facet) and law."""

    def __init__(self, table, plot: MapSpec):
        self.rows = table.to_pylist()
        self.plot = plot
        self.xs, self.ys = _levels(self.rows, plot.x), _levels(self.rows, plot.y)
        levels = _levels(self.rows, plot.facet) if plot.facet else [math.nan]
        self.facets = [_nearest(levels, v) for v in plot.facet_values] if plot.facet_values else levels
        self.by = {}
        for row in self.rows:
            facet = float(row[plot.facet]) if plot.facet else math.nan
            self.by[(float(row[plot.x]), float(row[plot.y]), facet, row["compensator"])] = row

    def _row(self, x, y, facet, law):
        return self.by.get((x, y, facet, law))

    def values(self, column: str, law: str, facet: float) -> np.ndarray:
        """(len(ys), len(xs)): `law`'s value of `column` at each point (NaN: none)."""
        grid = np.full((len(self.ys), len(self.xs)), math.nan)
        for i, y in enumerate(self.ys):
            for j, x in enumerate(self.xs):
                grid[i, j] = _value(self._row(x, y, facet, law), column)
        return grid

    def cells(self, column: str, law_over: str | None) -> list[np.ndarray]:
        """Per facet, (len(ys), len(xs)): the law's value of `column`, over `law_over`'s if given
        (where that is at least `RATIO_FLOOR` of its largest on the map)."""
        own = [self.values(column, self.plot.compensator, facet) for facet in self.facets]
        if law_over is None:
            return own
        base = [self.values(column, law_over, facet) for facet in self.facets]
        largest = max((float(np.nanmax(b)) for b in base if np.isfinite(b).any()), default=math.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            return [np.where(b >= RATIO_FLOOR * largest, v / b, math.nan)
                    for v, b in zip(own, base, strict=True)]

    def condition(self, facet: float) -> np.ndarray:
        """(len(ys), len(xs)): 1 where the point meets condition (11), 0 where not, NaN unknown."""
        grid = np.full((len(self.ys), len(self.xs)), math.nan)
        for i, y in enumerate(self.ys):
            for j, x in enumerate(self.xs):
                row = self._row(x, y, facet, self.plot.compensator)
                if row is not None and row.get(CONDITION_11) is not None:
                    grid[i, j] = float(row[CONDITION_11])
        return grid


def _panels(plot: MapSpec, table) -> list[tuple[str, str | None, str]]:
    """(column, law over which it is a ratio or None, label) per metric row."""
    found = []
    for name in plot.metrics:
        metric, _, over = name.partition("/")
        for column in metric_series(table, metric):
            found.append((column, over or None, column))
    return found


def map_figure(table, plot: MapSpec, *, units: Mapping[str, str] | None = None, title: str = ""):
    """The map as a matplotlib Figure (the caller closes it)."""
    from matplotlib.colors import LogNorm, Normalize, TwoSlopeNorm
    from matplotlib.patches import Patch
    from matplotlib.ticker import FuncFormatter

    plt = _pyplot()
    units = units or {}
    grid = _Grid(table, plot)
    panels = _panels(plot, table)
    xe, ye = _edges(grid.xs), _edges(grid.ys)
    cols = len(grid.facets)
    fig, axes = plt.subplots(len(panels), cols, squeeze=False, layout="constrained", sharex=True, sharey=True,
                             figsize=(2.6 * cols + 1.6, 2.3 * len(panels) + 1.0))
    missing = False
    for r, (column, over, _) in enumerate(panels):
        cells = grid.cells(column, over)
        finite = np.concatenate([c[np.isfinite(c)] for c in cells]) if cells else np.array([])
        if over is not None:
            least, most = RATIO_SPAN
            logs = np.log10(finite[finite > 0]) if (finite > 0).any() else np.zeros(1)
            low = -min(most, max(least, -float(logs.min())))
            high = min(most, max(least, float(logs.max())))
            with np.errstate(divide="ignore", invalid="ignore"):  # 0 and beyond the ends: the end colours
                shown = [np.where(np.isnan(c), np.nan, np.clip(np.log10(np.maximum(c, 10.0 ** low)),
                                                               low, high)) for c in cells]
            norm, cmap = TwoSlopeNorm(0.0, low, high), plt.get_cmap("RdBu_r")
            label = f"{column} of {plot.compensator} / {over}"
        else:
            positive = finite[finite > 0]
            log = positive.size > 0 and positive.max() / positive.min() > 100
            norm = LogNorm(positive.min(), positive.max()) if log else Normalize(
                float(finite.min()) if finite.size else 0.0, float(finite.max()) if finite.size else 1.0)
            cmap = plt.get_cmap("viridis")
            label = _with_unit(column, units) + f" of {plot.compensator}"
            shown = cells
            if log:  # 0 (Theorem 1 exact, say) is a value: the darkest colour, not a gap
                shown = [np.where(c <= 0, positive.min(), c) for c in cells]
                label += "\n(darkest: at or below its lowest)" if (finite <= 0).any() else ""
        cmap = cmap.with_extremes(bad=NO_VALUE["facecolor"])
        image = None
        for k, (facet, values) in enumerate(zip(grid.facets, shown, strict=True)):
            panel = axes[r, k]
            with np.errstate(invalid="ignore", divide="ignore"):
                image = panel.pcolormesh(xe, ye, np.ma.masked_invalid(values), cmap=cmap, norm=norm,
                                         shading="flat")
            missing |= bool(np.isnan(values).any())
            _hatch(panel, np.isnan(values), xe, ye, hatch=NO_VALUE["hatch"], colour=NO_VALUE["edgecolor"])
            _hatch(panel, grid.condition(facet) == 1.0, xe, ye, hatch=CONDITION_HATCH, colour="0.15")
            if r == 0 and plot.facet:
                panel.set_title(f"{plot.facet_label or plot.facet} = {facet:g}", fontsize=8)
            if r == len(panels) - 1:
                panel.set_xlabel(plot.x_label or plot.x, fontsize=8)
            if k == 0:
                panel.set_ylabel(plot.y_label or plot.y, fontsize=8)
            panel.tick_params(labelsize=7)
        bar = fig.colorbar(image, ax=list(axes[r, :]), shrink=0.95, pad=0.01)
        if over is not None:
            bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{10 ** v:.2g}"))
            label += f"\n(log scale; blue: {plot.compensator} smaller)"
        bar.set_label(label, fontsize=7)
        bar.ax.tick_params(labelsize=7)
    handles = [Patch(facecolor="white", edgecolor="0.15", hatch=CONDITION_HATCH, label=CONDITION_LABEL)]
    if missing:
        label = (f"grey: no value (a run diverged or failed, or a ratio's denominator below {RATIO_FLOOR:g} "
                 "of its largest)")
        handles.append(Patch(**NO_VALUE, label=label))
    fig.legend(handles=handles, loc="outside lower center", fontsize=7, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_map(table, plot: MapSpec, path: Path, *, units: Mapping[str, str] | None = None,
             title: str = "") -> None:
    """Write `map_figure` as a PNG at `path` (atomically)."""
    fig = map_figure(table, plot, units=units, title=title)
    _save(fig, path)
    _pyplot().close(fig)
