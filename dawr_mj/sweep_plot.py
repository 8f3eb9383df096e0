"""The summary figure of a sweep: chosen metrics against one axis, one line per compensator."""

from __future__ import annotations

import io
from pathlib import Path

import pyarrow as pa

from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN
from dawr_mj.palette import colours, matplotlib_colour
from dawr_mj.sweep_spec import PlotSpec, SweepSpec

_MARKERS = {"none": "o", "daw": "s", "conditional": "^", "backcalc": "v", "clamp": "D", TWIN: ""}
"""Each built-in law's marker (colours: `dawr_mj.palette`); other laws take "^"."""


def _log_axis(panel, values: list[float], *, span: float = 1e9) -> None:
    """J spans decades; where Theorem 1 holds it is round-off (~1e-32), which would flatten the
    rest, so the axis ends `span` below the largest value and says so."""
    positive = [v for v in values if v > 0]
    if not positive:
        return
    if len(positive) == len(values):
        panel.set_yscale("log")
    else:  # exact zeros: linear around 0, logarithmic beyond
        panel.set_yscale("symlog", linthresh=min(positive))
    floor = max(positive) / span
    if min(positive) < floor:
        panel.set_ylim(bottom=floor)
        panel.annotate(
            f"below the axis: < {1 / span:.0e} of the largest (round-off)",
            xy=(0.01, 0.02),
            xycoords="axes fraction",
            fontsize=7,
            color="0.35",
        )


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


def _draw_panel(panel, rows: list[dict], column: str, plot: PlotSpec, *, single_axis: bool) -> None:
    """One metric column against the plot's x, one line per compensator (points only when other
    axes vary too); J on a logarithmic axis."""
    comps = sorted({r["compensator"] for r in rows}, key=lambda c: (c == TWIN, c))

    def x_of(row):
        x = row[plot.x]
        return 100.0 * (x / plot.relative_to - 1.0) if plot.relative_to else x

    values = []
    for comp in comps:
        if column.startswith("J") and comp == TWIN:
            continue  # J is measured against the twin: identically zero there
        ok = sorted(
            (x_of(r), r[column])
            for r in rows
            if r["compensator"] == comp and r["status"] == "ok" and r[column] is not None
        )
        if not ok:
            continue
        style = {"color": matplotlib_colour(colours(comps)[comp]), "marker": _MARKERS.get(comp, "^")}
        if comp == TWIN:
            style["linestyle"] = "--"
        if not single_axis:
            style["linestyle"] = "none"  # other axes vary too: points, not a curve
            style["marker"] = style["marker"] or "x"
        panel.plot([p[0] for p in ok], [p[1] for p in ok], label=comp, markersize=4, **style)
        values += [p[1] for p in ok]
    if column.startswith("J") or plot.y_scale == "log":
        _log_axis(panel, values)
    panel.set_xscale(plot.x_scale)
    panel.grid(True, alpha=0.3)


def _x_label(rows: list[dict], plot: PlotSpec) -> str:
    failed = sum(1 for r in rows if r["status"] != "ok")
    label = plot.x_label or (f"mismatch of {plot.x} [%]" if plot.relative_to else plot.x)
    return label + (f"   ({failed} rows diverged or failed: not drawn)" if failed else "")


def _save(fig, path: Path) -> None:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120, metadata={"Software": None})
    write_atomic(Path(path), buffer.getvalue())


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_summary(table, plot: PlotSpec, path: Path, *, axes: list[str], title: str = "") -> None:
    """Write a PNG: one panel per metric column, x = the axis (or its mismatch in %).

    With several `axes` the other axes vary along x too, so points are drawn without lines.
    """
    plt = _pyplot()
    rows = table.to_pylist()
    columns = [c for name in plot.metrics for c in metric_series(table, name)]
    fig, panels = plt.subplots(
        len(columns), 1, figsize=(7.0, 2.6 * len(columns) + 0.6), sharex=True, squeeze=False
    )
    for panel, column in zip(panels[:, 0], columns, strict=True):
        _draw_panel(panel, rows, column, plot, single_axis=len(axes) == 1)
        panel.set_ylabel(column)
        panel.legend(fontsize=8)
    panels[-1, 0].set_xlabel(_x_label(rows, plot))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_study(sweeps: list[tuple[object, PlotSpec]], path: Path, *, title: str = "") -> None:
    """Write a PNG of several one-axis sweeps side by side: one column per (table, plot) pair,
    one row per metric (the i-th metric of every plot: they must have as many), one line per
    compensator, the legend once."""
    plt = _pyplot()
    counts = {len(plot.metrics) for _, plot in sweeps}
    if len(counts) != 1:
        raise ValueError("the sweeps of one study figure must plot as many metrics each")
    n_metrics = counts.pop()
    fig, panels = plt.subplots(
        n_metrics, len(sweeps), figsize=(3.6 * len(sweeps), 2.5 * n_metrics + 0.9), squeeze=False
    )
    for col, (table, plot) in enumerate(sweeps):
        rows = table.to_pylist()
        for i, name in enumerate(plot.metrics):
            columns = metric_series(table, name)
            if len(columns) != 1:
                raise ValueError(f"'{name}' names {len(columns)} columns; a study panel shows one "
                                 "(METRIC.OUTPUT)")
            _draw_panel(panels[i, col], rows, columns[0], plot, single_axis=True)
            if col == 0:
                panels[i, col].set_ylabel(name)
        panels[-1, col].set_xlabel(_x_label(rows, plot), fontsize=8)
    handles, labels = panels[0, 0].get_legend_handles_labels()
    top = 1.0 - 0.55 / fig.get_figheight()  # room for the title, then the legend below it
    if title:
        fig.suptitle(title, fontsize=11, y=1.0 - 0.12 / fig.get_figheight(), va="top")
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, top))
    fig.tight_layout(rect=(0, 0, 1, top - 0.3 / fig.get_figheight()))
    _save(fig, path)
    plt.close(fig)
