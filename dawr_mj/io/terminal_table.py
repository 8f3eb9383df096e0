"""Readable metric tables for the terminal: the headline (the default) and the wide table (`--wide`).

The headline (`headline_table`) renders `dawr_mj.analysis.headline`'s model within `WIDTH`
columns: per output kind a title line and one line per law (the twin last, under a rule) with
the worst joint's peak |e| after release and its name, J, ||y - y_twin||, settle, time saturated
and a status (`ok`, `diverged`, `failed`, `ran away`, and ` ~` for a sensitive row); `*` marks a
column's best law. Then, for joint outputs, a block per saturating joint (peak |e|, settle, time
saturated per law), the runaway flags in words, and footnotes ending "definitions: dawr-mj
metrics". Joint names lose their common part (`panda_`, `_joint`) only where the full names
would make a line longer than `WIDTH`.

The wide table (`outcome_table`, `metrics_table`): one row per compensator, one column per
metric. Each header carries its unit, built from the outputs' units (`Output.units`):
`overshoot [m]`, `peak |x_c| [m s]`. When the outputs' units differ (a task-space pose: m and
rad), a `unit` column gives each row's and the headers read `[unit]`, `[unit s]`.

In both, a settling or unwinding time of exactly 0 (the output already within its band at t_r
and for the rest of the run: there was nothing to settle) reads `in band`, explained in a note
under the table; `never`: not within the run. A row whose run diverged reads `diverged` (in the
wide table `NAME (diverged)`), one whose law failed (it raised or gave back what is not x_c)
`failed`, and a metric that is undefined because a run ended early (a metric against the twin,
`metrics.undefined_metrics`) reads `undefined`: the numbers of what ran before a divergence must
not pass for results; notes under the table say so. A sensitive row
(`dawr_mj.analysis.sensitivity`: a headline metric moves by more than 1 % when the initial state
moves by a hair, so its numbers are not reproducible across MuJoCo releases) is marked ` ~`, with
a legend under the table.
"""

from __future__ import annotations

import math
import os
import textwrap
from typing import TYPE_CHECKING

import numpy as np

from dawr_mj.analysis.headline import Cell, Column, Headline, HeadlineBlock, HeadlineRow, RowStatus, headline
from dawr_mj.analysis.metrics import METRIC_UNITS
from dawr_mj.analysis.runaway import RANGE_TOLERANCE
from dawr_mj.analysis.sensitivity import PERTURBATION_TEXT, SENSITIVE_CHANGE
from dawr_mj.conventions import TWIN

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
(`metrics.DEFINITIONS` gives each one's unit and meaning)."""
WHEN_NONZERO = (_with_unit("time_at_joint_limit", "outside range"),)
"""Columns added only when some row has a nonzero value: most runs never leave a joint's range
(`time_at_joint_limit`: the time outside the URDF range, not at the effort limit)."""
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
_DIVERGED_MEANS = (
    "the run stopped early (see below); its numbers cover only what it ran; "
    f"{UNDEFINED}: a metric against the twin, with the twin or the row diverged"
)
DIVERGED_NOTE = f"(diverged): {_DIVERGED_MEANS}"
FAILED = " (failed)"
"""After the name of a row whose law failed."""
_FAILED_MEANS = ("the row's law raised or gave back what is not x_c (see stderr); its numbers cover only "
                 "what it ran")
FAILED_NOTE = f"(failed): {_FAILED_MEANS}"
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


def _aligned(headers: list[list[str]], body: list[list[str] | None], left: int) -> list[str]:
    """The lines of a table: the header rows (bottom-aligned lines of the column titles), a rule,
    then `body`'s rows (None: a rule); the first `left` columns left-aligned, the others right."""
    rows = [row for row in body if row is not None]
    widths = [max(len(r[i]) for r in [*headers, *rows]) for i in range(len(headers[0]))]

    def line(r: list[str]) -> str:
        cells = enumerate(zip(r, widths, strict=True))
        return "  ".join(cell.ljust(w) if i < left else cell.rjust(w) for i, (cell, w) in cells).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return [*map(line, headers), rule, *(rule if row is None else line(row) for row in body)]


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
    body: list[list[str] | None] = []
    for b, block in enumerate(blocks):
        body += [None] if several and b else []  # a rule between the compensators' blocks
        body += block
    lines = _aligned([header], body, left=1 + several + mixed)  # name, output and unit read left to right
    if in_band:
        lines.append(IN_BAND_NOTE)
    if diverged or any(undefined.values()):
        lines.append(DIVERGED_NOTE)
    if failed:
        lines.append(FAILED_NOTE)
    if sensitive & set(metrics):
        lines.append(SENSITIVE_NOTE)
    return "\n".join(lines)


# ---- the headline: `dawr_mj.analysis.headline`'s model within WIDTH columns

WIDTH = 100
"""The headline's lines are at most this long (footnotes are wrapped to it)."""
_HEADERS = {
    "peak_error": ("peak |e|", "after release"),
    "J": ("J", "(eq. 12)"),
    "deviation": ("||y - y_twin||",),
    "settling": ("settle",),
    "saturated": ("time", "saturated"),
}
"""Each headline column's title (`Column.label`) in lines, so that the headline fits `WIDTH`."""
BEST = "*"
"""After a column's best value."""
RAN_AWAY = "ran away"
"""The status of a row in which a joint ran away (`dawr_mj.analysis.runaway`)."""
BEST_NOTE = (f"{BEST}: the column's best law (lowest; ties share it, no mark when all tie); the twin "
             f"({TWIN}) is the reference, not a law")
SETTLED_IN_BAND_NOTE = f"{IN_BAND}: a settle time of 0: |e| within the settling band from t_r to the end"
OVER_OUTPUTS_NOTE = ("over several outputs: J is summed, ||y - y_twin|| is their norm (the root of the sum "
                     "of squares), the others are the worst output's")
NEVER_NOTE = "never: not within the run (settle: |e| does not stay within the settling band)"
RAN_AWAY_NOTE = (f"{RAN_AWAY}: a joint went more than a turn from its initial position, or more than "
                 f"{RANGE_TOLERANCE['rad']:g} rad ({100 * RANGE_TOLERANCE['m']:g} cm) past its URDF range")
DEFINITIONS_NOTE = "definitions: dawr-mj metrics; every metric of every output: --wide"


def status_text(status: RowStatus) -> str:
    """`ok`, `diverged`, `failed`, `ran away` (or two of them), ` ~` after a sensitive row's (the
    headline's status column, here and in report.html)."""
    words = [status.state] if status.state != "ok" else []
    words += [RAN_AWAY] if status.runaways else []
    return ", ".join(words or ["ok"]) + (SENSITIVE if status.sensitive else "")


def _value(cell: Cell, key: str) -> str:
    """A cell: its value (`format_value`), `undefined`, `never` or `in band`, then `*` for the best or a
    space (the numbers stay aligned)."""
    if cell.undefined:
        text = UNDEFINED
    elif key == "settling" and cell.value == 0:
        text = IN_BAND
    else:
        text = format_value(cell.value, "settling_time" if key == "settling" else "")
    return text + (BEST if cell.best else " ")


def _unit(column: Column, unit: str) -> str:
    return f"[{column.unit.format(y=unit)}]"


def _kind_title(block: HeadlineBlock, joints: bool) -> list[str]:
    """The block's title: its outputs and their unit, wrapped to `WIDTH`."""
    n = len(block.outputs)
    what = f"{n} joints" if joints and n > 1 else ", ".join(block.outputs)
    return textwrap.wrap(f"{what} [{block.unit}]", WIDTH, subsequent_indent="  ")


def _title_lines(titles: list[tuple[str, ...]]) -> list[list[str]]:
    """The header rows of columns whose titles have one or more lines, bottom-aligned."""
    depth = max(map(len, titles))
    return [[(("",) * (depth - len(t)) + t)[i] for t in titles] for i in range(depth)]


def _law_rows(block: HeadlineBlock, cells) -> list[list[str] | None]:
    """The laws' rows, then a rule and the twin's; `cells(row)` gives a row's cells after its label."""
    laws = [[row.label, *cells(row)] for row in block.rows if not row.twin]
    twin = [[row.label, *cells(row)] for row in block.rows if row.twin]
    return [*laws, *([None, *twin] if twin else [])]


def _headline_block(block: HeadlineBlock, joints: bool, short: dict[str, str]) -> list[str]:
    columns = block.columns
    worst = len(block.outputs) > 1  # the worst output's name beside the peak |e|
    titles = [("law",), _HEADERS[columns[0].key], *([("worst", "joint" if joints else "output")] * worst),
              *(_HEADERS[c.key] for c in columns[1:]), ("status",)]
    units = ["", _unit(columns[0], block.unit), *[""] * worst, *(_unit(c, block.unit) for c in columns[1:])]
    units.append("")  # status

    def cells(row: HeadlineRow) -> list[str]:
        peak = row.cells[columns[0].key]
        rest = [_value(row.cells[c.key], c.key) for c in columns[1:]]
        name = [short.get(peak.output, peak.output)] * worst
        return [_value(peak, columns[0].key), *name, *rest, status_text(row.status)]

    headers = _title_lines(titles)
    lines = _aligned([*headers, units], _law_rows(block, cells), left=1)
    # the worst output's name and the status read left to right
    named = [2] * worst + [len(titles) - 1]
    return [*_kind_title(block, joints), *_left_columns(lines, named, len(headers) + 1)]


def _spans(rule: str) -> list[tuple[int, int]]:
    """(start, end) of each column of an `_aligned` table, from its rule line."""
    spans, start = [], 0
    for dashes in rule.split("  "):
        spans.append((start, start + len(dashes)))
        start += len(dashes) + 2
    return spans


def _left_columns(lines: list[str], columns: list[int], header_lines: int) -> list[str]:
    """`lines` (`_aligned`'s, `header_lines` above the rule) with `columns` (indices)
    left-aligned: `_aligned` right-aligns all but the first."""
    rule = lines[header_lines]
    spans = _spans(rule)
    out = []
    for line in lines:
        padded = line.ljust(len(rule))
        for c in columns:
            a, b = spans[c]
            padded = padded[:a] + padded[a:b].strip().ljust(b - a) + padded[b:]
        out.append(padded.rstrip())
    return out


def _joint_table(chunk: tuple[HeadlineBlock, ...], short: dict[str, str]) -> list[str]:
    """Saturating joints' blocks side by side: each joint's name over its columns, one row per law."""
    titles = [("law",)] + [_HEADERS[c.key] for b in chunk for c in b.columns]
    units = [""] + [_unit(c, b.unit) for b in chunk for c in b.columns]
    headers = _title_lines(titles)
    by_label = [{row.label: row for row in b.rows} for b in chunk]  # every block has the same rows

    def cells(row: HeadlineRow) -> list[str]:
        return [_value(rows[row.label].cells[c.key], c.key) for b, rows in zip(chunk, by_label, strict=True)
                for c in b.columns]

    table = _aligned([*headers, units], _law_rows(chunk[0], cells), left=1)
    spans = _spans(table[len(headers) + 1])
    names = ""
    for k, b in enumerate(chunk):  # each joint's name over its first column
        names = names.ljust(spans[1 + k * len(b.columns)][0]) + short.get(b.joint, b.joint)
    return [names, *table]


def _joint_blocks(blocks: tuple[HeadlineBlock, ...], short: dict[str, str]) -> list[str]:
    """The saturating joints' blocks, as many side by side as fit `WIDTH`."""
    if not blocks:
        return []
    for fit in range(len(blocks), 0, -1):
        chunks = [blocks[first:first + fit] for first in range(0, len(blocks), fit)]
        lines = [line for chunk in chunks for line in _joint_table(chunk, short)]
        if max(map(len, lines)) <= WIDTH:
            break
    return ["saturating joints (they reach their effort limit in some row), per law:", *lines]


def _runaway_lines(model: Headline) -> list[str]:
    """The runaway flags in words, one wrapped paragraph per row that has any."""
    rows = {row.label: row.status.runaways for row in model.blocks[0].rows} if model.blocks else {}
    lines = []
    for label, runaways in rows.items():
        if runaways:
            said = "; ".join(f"{r.joint} {', '.join(r.flags)}" for r in runaways)
            lines += textwrap.wrap(f"{RAN_AWAY}: {label}: {said}", WIDTH, subsequent_indent="  ")
    return lines


def _short_names(names: list[str]) -> dict[str, str]:
    """{name: the name without the part every name shares, at an `_`}: `panda_joint6` -> `joint6`,
    `shoulder_lift_joint` -> `shoulder_lift`; {} when nothing is shared or it would leave two alike."""
    if len(names) < 2:
        return {}
    prefix = os.path.commonprefix(names)
    prefix = prefix[:prefix.rfind("_") + 1]
    suffix = os.path.commonprefix([n[::-1] for n in names])[::-1]
    suffix = suffix[suffix.find("_"):] if "_" in suffix else ""
    short = {n: n[len(prefix):len(n) - len(suffix)] for n in names}
    return short if all(short.values()) and len(set(short.values())) == len(names) else {}


def headline_table(outcome: ScenarioOutcome) -> str:
    """The default table: the headline of `outcome` (the module's docstring says what it holds)."""
    model = headline(outcome)
    joints = model.joint_outputs
    for short in ({}, _short_names(list(outcome.experiment.model.joint_names))):
        lines = []
        for block in model.blocks:
            lines += _headline_block(block, joints, short)
        lines += _joint_blocks(model.joint_blocks, short)
        if max(map(len, lines)) <= WIDTH:
            break
    if model.saturating and not model.joint_blocks and not joints:
        lines += textwrap.wrap("saturating joints (they reach their effort limit in some row): "
                               + ", ".join(model.saturating), WIDTH, subsequent_indent="  ")
    lines += _runaway_lines(model)
    rows = [row for block in (*model.blocks, *model.joint_blocks) for row in block.rows]
    cells = [(key, cell) for row in rows for key, cell in row.cells.items()]
    notes = [BEST_NOTE] + [OVER_OUTPUTS_NOTE] * any(len(block.outputs) > 1 for block in model.blocks)
    if any(key == "settling" and cell.value == 0 for key, cell in cells):
        notes.append(SETTLED_IN_BAND_NOTE)
    if any(cell.never for _, cell in cells):
        notes.append(NEVER_NOTE)
    if any(row.status.state == "diverged" for row in rows) or any(cell.undefined for _, cell in cells):
        notes.append(f"diverged: {_DIVERGED_MEANS}")
    if any(row.status.state == "failed" for row in rows):
        notes.append(f"failed: {_FAILED_MEANS}")
    if any(row.status.runaways for row in rows):
        notes.append(RAN_AWAY_NOTE)
    if any(row.status.sensitive for row in rows):
        notes.append(SENSITIVE_NOTE)
    notes.append(DEFINITIONS_NOTE)
    for note in notes:
        lines += textwrap.wrap(note, WIDTH, subsequent_indent="  ")
    return "\n".join(lines)

