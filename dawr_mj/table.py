"""Readable metric tables for the terminal: one row per compensator, one column per metric."""

from __future__ import annotations

import math

import numpy as np

COLUMNS = (
    ("overshoot", "overshoot"),
    ("peak_abs_xc", "peak |x_c|"),
    ("xc_at_release", "x_c(t_r)"),
    ("iae", "IAE"),
    ("settling_time", "settle [s]"),
    ("saturated_fraction", "sat. frac"),
    ("J", "J (eq. 12)"),
)


def _fmt(value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "never" if value is not None else "-"
    if value == 0:
        return "0"
    if abs(value) >= 1e4 or abs(value) < 1e-3:
        return f"{value:.3e}"
    return f"{value:.4g}"


def metrics_table(metrics: dict[str, dict[str, np.ndarray]], output_names: list[str]) -> str:
    """One row per compensator (per output when there are several)."""
    header = ["compensator"] + (["output"] if len(output_names) > 1 else []) + [c[1] for c in COLUMNS]
    rows = []
    for comp, values in metrics.items():
        for j, name in enumerate(output_names):
            row = [comp if j == 0 else ""] + ([name] if len(output_names) > 1 else [])
            row += [_fmt(float(values[key][j])) for key, _ in COLUMNS]
            rows.append(row)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(cell.rjust(w) if i else cell.ljust(w) for i, (cell, w) in enumerate(zip(r, widths)))  # noqa: E731
    return "\n".join([line(header), "  ".join("-" * w for w in widths), *map(line, rows)])
