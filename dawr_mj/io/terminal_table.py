"""Readable metric tables for the terminal: one row per compensator, one column per metric.

Each header carries its unit, built from the outputs' units (`Output.units`): `overshoot [m]`,
`peak |x_c| [m s]`. When the outputs' units differ (a task-space pose: m and rad), a `unit`
column gives each row's and the headers read `[unit]`, `[unit s]`. A settling or unwinding time
of exactly 0 (the output already within its band at t_r and for the rest of the run: there was
nothing to settle) reads `in band`, explained in a note under the table; `never`: not within the
run. A row whose run diverged reads `NAME (diverged)`, one whose law failed (it raised or gave
back what is not x_c) `NAME (failed)`, and a metric that is undefined because a run ended early
(a metric against the twin, `metrics.undefined_metrics`) reads `undefined`: the numbers of what
ran before a divergence must not pass for results; notes under the table say so.
A sensitive row (`dawr_mj.analysis.sensitivity`: a headline metric moves by more than 1 % when the initial
state moves by a hair, so its numbers are not reproducible across MuJoCo releases) reads
`NAME ~`, with a legend under the table.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from dawr_mj.analysis.metrics import METRIC_UNITS
from dawr_mj.analysis.sensitivity import PERTURBATION_TEXT, SENSITIVE_CHANGE

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome

_SHOWN = (
    ("overshoot", "overshoot"),
    ("peak_error_after_release", "peak |e| after t_r"),
    ("peak_abs_xc", "peak |x_c|"),
    ("iae", "IAE"),
    ("settling_time", "settle"),
    ("unwinding_time", "unwind"),
    ("saturated_fraction", "sat. frac"),
    ("J", "J (eq. 12)"),
    ("tracking_deviation", "||y - y_twin||"),
)


def _with_unit(metric: str, title: str) -> tuple[str, str, str]:
    """(metric, title, unit) with the unit of `metrics.METRIC_UNITS`, {u} standing for the output's."""
    return metric, title, METRIC_UNITS[metric].replace("{y}", "{u}")


COLUMNS = tuple(_with_unit(metric, title) for metric, title in _SHOWN)
"""The terminal's columns: metric, title, unit ({u}: the output's); metrics.json has every metric
(`metrics.METRICS`, whose docstring gives each unit)."""
WHEN_NONZERO = (_with_unit("time_at_joint_limit", "at limit"),)
"""Columns added only when some row has a nonzero value: most runs never reach a joint's stop."""
IN_BAND = "in band"
"""A settling or unwinding time of exactly 0."""
IN_BAND_NOTE = (
    f"{IN_BAND}: a time of 0, within the settling band from t_r to the end "
    "(settle: |e|; unwind: |x_c - the twin's x_c|)"
)
_SINCE_RELEASE = ("settling_time", "unwinding_time")
UNDEFINED = "undefined"
"""A metric that cannot be had: measured against a twin (or on a row) that diverged."""
DIVERGED = " (diverged)"
"""After the name of a row whose run diverged."""
DIVERGED_NOTE = (
    "(diverged): the run stopped early (see below); its numbers cover only what it ran; "
    f"{UNDEFINED}: a metric against the twin, with the twin or the row diverged"
)
FAILED = " (failed)"
"""After the name of a row whose law failed."""
FAILED_NOTE = (
    "(failed): the row's law raised or gave back what is not x_c (see stderr); its numbers cover "
    "only what it ran"
)
SENSITIVE = " ~"
"""After the name of a sensitive row."""
SENSITIVE_NOTE = (
    f"~: sensitive: a headline metric moves by more than {100 * SENSITIVE_CHANGE:g} % when the initial state "
    f"moves by {PERTURBATION_TEXT} of each joint's range (chaotic: its numbers change with a MuJoCo release)"
)


def table_columns(metrics: dict[str, dict[str, np.ndarray]]) -> tuple[tuple[str, str, str], ...]:
    """`COLUMNS`, then each of `WHEN_NONZERO` that some compensator's metric exceeds 0 in."""
    shown = tuple(
        column for column in WHEN_NONZERO
        if any(np.any(np.asarray(values[column[0]]) > 0) for values in metrics.values())
    )
    return COLUMNS + shown


def format_value(value: float, metric: str = "") -> str:
    """A value to 4 significant digits (as report.html shows it too); NaN reads `never` for a time
    since the release (it never settled), else `-`."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "never" if value is not None and metric in _SINCE_RELEASE else "-"
    if value == 0:
        return "0"
    if abs(value) >= 1e4 or abs(value) < 1e-3:
        return f"{value:.3e}"
    return f"{value:.4g}"


def _title(title: str, unit: str, output_unit: str) -> str:
    """`title [unit]`, the output's unit put in; no brackets without a unit."""
    if "{u}" in unit and not output_unit:
        return title
    return f"{title} [{unit.format(u=output_unit)}]" if unit else title


def outcome_table(outcome: ScenarioOutcome) -> str:
    """`metrics_table` of a finished scenario, its diverged rows and undefined metrics marked."""
    return metrics_table(
        outcome.metrics, outcome.output_names, outcome.experiment.output.units,
        diverged=set(outcome.diverged()),
        failed=set(outcome.failed()),
        undefined={label: outcome.undefined(label) for label in outcome.metrics},
        sensitive=set(outcome.sensitive_rows()),
    )


def metrics_table(
    metrics: dict[str, dict[str, np.ndarray]],
    output_names: list[str],
    units: list[str] | None = None,
    *,
    diverged: set[str] = frozenset(),
    failed: set[str] = frozenset(),
    undefined: dict[str, dict[str, str]] | None = None,
    sensitive: set[str] = frozenset(),
) -> str:
    """One row per compensator (per output when there are several), the units in the headers.

    diverged: the labels of the rows whose run diverged, marked `(diverged)`; failed: those whose
    law failed, marked `(failed)`; undefined: {label:
    {metric: why}} for the metrics shown as `undefined` (`ScenarioOutcome.undefined`); sensitive:
    the labels of the sensitive rows, marked ` ~` (`ScenarioOutcome.sensitive_rows`).

    With several outputs each compensator is a block of rows, one per output (names left-aligned),
    and a rule separates the blocks, so a 7-joint arm reads as one block per compensator. The
    columns are `table_columns(metrics)`: the time a joint spent past its stop shows only when
    some row has any. The module's docstring says how units and zero times read.
    """
    several = len(output_names) > 1
    units = list(units) if units is not None else [""] * len(output_names)
    mixed = len(set(units)) > 1
    output_unit = "unit" if mixed else units[0]
    columns = table_columns(metrics)
    header = ["compensator"] + (["output"] if several else []) + (["unit"] if mixed else [])
    header += [_title(title, unit, output_unit) for _, title, unit in columns]
    undefined = undefined or {}
    blocks, in_band = [], False
    for comp, values in metrics.items():
        block = []
        label = comp + (SENSITIVE if comp in sensitive else "") + (DIVERGED if comp in diverged else "")
        label += FAILED if comp in failed else ""
        lacking = undefined.get(comp, {})
        for j, name in enumerate(output_names):
            row = [label if j == 0 else ""] + ([name] if several else []) + ([units[j]] if mixed else [])
            for key, _, _ in columns:
                value = float(values[key][j])
                zero = key in _SINCE_RELEASE and value == 0
                in_band |= zero
                row.append(UNDEFINED if key in lacking else IN_BAND if zero else format_value(value, key))
            block.append(row)
        blocks.append(block)
    rows = [row for block in blocks for row in block]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    left = 1 + several + mixed  # compensator, output name and unit columns read left to right

    def line(r):
        cells = enumerate(zip(r, widths, strict=True))
        return "  ".join(cell.ljust(w) if i < left else cell.rjust(w) for i, (cell, w) in cells)

    rule = "  ".join("-" * w for w in widths)
    lines = [line(header), rule]
    for b, block in enumerate(blocks):
        if several and b:
            lines.append(rule)
        lines.extend(map(line, block))
    if in_band:
        lines.append(IN_BAND_NOTE)
    if diverged or any(undefined.values()):
        lines.append(DIVERGED_NOTE)
    if failed:
        lines.append(FAILED_NOTE)
    if sensitive & set(metrics):
        lines.append(SENSITIVE_NOTE)
    return "\n".join(lines)
