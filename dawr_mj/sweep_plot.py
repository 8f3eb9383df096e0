"""The summary figure of a sweep: chosen metrics against one axis, one line per compensator."""

from __future__ import annotations

import io
from pathlib import Path

import pyarrow as pa

from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN
from dawr_mj.sweep_spec import PlotSpec, SweepSpec

_STYLE = {
    "none": dict(color="tab:red", marker="o"),
    "daw": dict(color="tab:blue", marker="s"),
    "conditional": dict(color="tab:green", marker="^"),
    "backcalc": dict(color="tab:purple", marker="v"),
    "clamp": dict(color="tab:orange", marker="D"),
    TWIN: dict(color="0.45", marker="", linestyle="--"),
}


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


def plot_summary(table, plot: PlotSpec, path: Path, *, axes: list[str], title: str = "") -> None:
    """Write a PNG: one panel per metric column, x = the axis (or its mismatch in %).

    With several `axes` the other axes vary along x too, so points are drawn without lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table.to_pylist()
    columns = [c for name in plot.metrics for c in metric_series(table, name)]
    comps = sorted({r["compensator"] for r in rows}, key=lambda c: (c == TWIN, c))
    single_axis = len(axes) == 1

    def x_of(row):
        x = row[plot.x]
        return 100.0 * (x / plot.relative_to - 1.0) if plot.relative_to else x

    fig, panels = plt.subplots(
        len(columns), 1, figsize=(7.0, 2.6 * len(columns) + 0.6), sharex=True, squeeze=False
    )
    for panel, column in zip(panels[:, 0], columns, strict=True):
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
            style = dict(_STYLE.get(comp, {"marker": "^"}))
            if not single_axis:
                style["linestyle"] = "none"  # other axes vary too: points, not a curve
                style["marker"] = style["marker"] or "x"
            panel.plot([p[0] for p in ok], [p[1] for p in ok], label=comp, markersize=4, **style)
            values += [p[1] for p in ok]
        if column.startswith("J"):
            _log_axis(panel, values)
        panel.set_ylabel(column)
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize=8)
    failed = sum(1 for r in rows if r["status"] != "ok")
    label = plot.x_label or (f"mismatch of {plot.x} [%]" if plot.relative_to else plot.x)
    panels[-1, 0].set_xlabel(label + (f"   ({failed} rows diverged or failed: not drawn)" if failed else ""))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120, metadata={"Software": None})
    plt.close(fig)
    write_atomic(Path(path), buffer.getvalue())
