"""report.html's tables: the headline (per law, a few numbers, the best marked) and, collapsed
below it, every metric of every row per output.

The headline renders `dawr_mj.analysis.headline` (the same model the terminal's headline renders:
which numbers, which is best, which joints saturate are chosen there, never here): one table per
block (per output unit), then a table per saturating joint. The full table is what metrics.json
holds, one row per law and output, in a `<details>` so that it costs no height until opened, and
in a box of its own width (it scrolls sideways inside, the page never does).

Both read the way the terminal's tables do: headers in words with their units, numbers to 4
significant digits (`terminal_table.format_value`), a settling or unwinding time of 0 as `in band`
(already within its band at release: nothing to settle) and one that never came as `never`, a
metric against a diverged twin as `undefined` (its tooltip says why), a sensitive row `NAME ~`.
The headline's status and footnotes are the terminal's (`terminal_table.status_text`, its notes),
a row's runaway flags listed once under the tables; the best value of a column is starred, bold
and on a green ground, so it survives print and greyscale.
"""

from __future__ import annotations

import html
import math

import numpy as np

from dawr_mj.analysis.headline import Cell, Headline, HeadlineBlock, HeadlineRow, headline
from dawr_mj.analysis.metrics import metric_unit
from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.builders.output import joint_units
from dawr_mj.conventions import METRICS, TWIN
from dawr_mj.io.terminal_table import (
    BEST,
    BEST_NOTE,
    COLUMNS,
    IN_BAND,
    IN_BAND_NOTE,
    NEVER_NOTE,
    OVER_OUTPUTS_NOTE,
    RAN_AWAY,
    RAN_AWAY_NOTE,
    SENSITIVE,
    SENSITIVE_NOTE,
    SETTLED_IN_BAND_NOTE,
    UNDEFINED,
    WHEN_NONZERO,
    format_value,
    status_text,
)

_SINCE_RELEASE = ("settling_time", "unwinding_time")
"""Times counted from the release: 0 reads `in band`, NaN `never`."""
_TITLES = {
    **{metric: title for metric, title, _ in (*COLUMNS, *WHEN_NONZERO)},
    "xc_at_release": "x_c at t_r",
    "error_at_release": "e at t_r",
    "l2_gain": "L2 gain",
    "peak_torque_rate": "peak effort rate",
}
"""The full table's headers: the terminal's titles, and words for the metrics it leaves out."""


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _number(value: float, *, time: bool) -> str:
    """A value as the terminal reads it; `time`: a time since the release (0: in band, NaN: never)."""
    if time and value == 0:
        return IN_BAND
    return format_value(value, "settling_time" if time else "")


def _header(title: str, unit: str) -> str:
    shown = f'<br><span class="unit">[{_e(unit)}]</span>' if unit else ""
    return f"<th>{_e(title)}{shown}</th>"


def headline_tables(outcome: ScenarioOutcome) -> str:
    """The headline blocks of `outcome`, then the saturating joints' own blocks, with notes."""
    model = headline(outcome)
    several = len(model.blocks) > 1
    parts = []
    for block in model.blocks:
        caption = f"outputs in {block.unit}: {', '.join(block.outputs)}" if several else ""
        parts.append(_block_table(block, caption))
    one_output = len(outcome.output_names) == 1  # its own block would repeat the headline
    if model.joint_blocks and not one_output:
        parts.append(f"<h3>The saturating joints: {_e(', '.join(model.saturating))}</h3>")
        parts.append('<div class="joints">\n' + "\n".join(_block_table(block, block.joint)
                                                         for block in model.joint_blocks) + "\n</div>")
    elif model.saturating:
        parts.append(f"<p>Joints at their effort limit in some row: {_e(', '.join(model.saturating))}.</p>")
    else:
        parts.append("<p>No joint reaches its effort limit in any row.</p>")
    parts.append(_runaways(model))
    parts.append(_headline_notes(model, several_outputs=len(outcome.output_names) > 1))
    return "\n".join(part for part in parts if part)


def _block_table(block: HeadlineBlock, caption: str) -> str:
    head = ['<th class="name">law</th>', '<th class="name">status</th>']
    head += [_header(column.label, column.unit.replace("{y}", block.unit)) for column in block.columns]
    rows = [_headline_row(block, row) for row in block.rows]
    title = f"<caption>{_e(caption)}</caption>\n" if caption else ""
    return (f'<table class="headline">\n{title}<thead><tr>{"".join(head)}</tr></thead>\n<tbody>\n'
            + "\n".join(rows) + "\n</tbody>\n</table>")


def _headline_row(block: HeadlineBlock, row: HeadlineRow) -> str:
    status = status_text(row.status)
    kind = "" if status == "ok" else " bad"
    cells = [f'<td class="name">{_e(row.label)}</td>', f'<td class="name{kind}">{_e(status)}</td>']
    several = len(block.outputs) > 1  # which output a worst value comes from, when there is a choice
    for column in block.columns:
        time = column.metric == "settling_time"
        cells.append(_headline_cell(row.cells[column.key], time=time, named=several))
    twin = ' class="twin"' if row.twin else ""
    return f'<tr{twin} data-law="{_e(row.label)}">{"".join(cells)}</tr>'


def _runaways(model: Headline) -> str:
    """Each row's runaway flags in words, once for every block (a row's joints are the same in all)."""
    items = [
        f"<li>{_e(RAN_AWAY)}: {_e(row.label)}: "
        + _e("; ".join(f"{r.joint} {', '.join(r.flags)}" for r in row.status.runaways)) + "</li>"
        for row in (model.blocks[0].rows if model.blocks else ()) if row.status.runaways
    ]
    return '<ul class="runaways">\n' + "\n".join(items) + "\n</ul>" if items else ""


def _headline_cell(cell: Cell, *, time: bool, named: bool) -> str:
    if cell.undefined:
        return f'<td class="bad" title="{_e(cell.undefined)}">{UNDEFINED}</td>'
    text = _number(cell.value, time=time)
    shown = named and cell.output and not math.isnan(cell.value)
    where = f' <span class="unit">{_e(cell.output)}</span>' if shown else ""
    if cell.best:
        return f'<td class="best">{_e(text)}{BEST}{where}</td>'
    return f"<td>{_e(text)}{where}</td>"


def full_table(outcome: ScenarioOutcome) -> str:
    """Every metric (`METRICS`) of every row, one row per law and output, in a `<details>`."""
    exp = outcome.experiment
    names, units = outcome.output_names, exp.output.units
    forces = ["N" if unit == "m" else "N m" for unit in joint_units(exp.model)]
    any_force = " or ".join(sorted(set(forces)))
    several = len(names) > 1
    runs = {**outcome.result.traces, TWIN: outcome.result.twin}
    sensitive = set(outcome.sensitive_rows())
    # each column's unit per output; one unit for the whole column goes in its header
    cell_units = {
        metric: [metric_unit(metric, units[j], force=forces[j] if exp.output.is_joint_position else any_force,
                             disturbance=any_force) for j in range(len(names))]
        for metric in METRICS
    }
    shared = {metric: us[0] if len(set(us)) == 1 else None for metric, us in cell_units.items()}
    head = ['<th class="name">law</th>', '<th class="name">status</th>']
    head += ['<th class="name">output</th>'] if several else []
    head += [_header(_TITLES[metric], shared[metric] or "") for metric in METRICS]
    bodies = []
    for comp, values in outcome.metrics.items():
        trace = runs[comp]
        undefined = outcome.undefined(comp)  # {metric: why}: measured against a twin that diverged
        rows = []
        for j, name in enumerate(names):
            cells = []
            if j == 0:
                span = f' rowspan="{len(names)}"' if several else ""
                mark = SENSITIVE if comp in sensitive else ""
                cells.append(f'<td class="name"{span}>{_e(comp + mark)}</td>')
                kind = "" if trace.status == "ok" else " bad"
                status = "ok" if trace.status == "ok" else trace.ended
                cells.append(f'<td class="name{kind}"{span}>{_e(status)}</td>')
            if several:
                cells.append(f'<td class="name">{_e(name)}</td>')
            for metric in METRICS:
                if metric in undefined:
                    cells.append(f'<td class="bad" title="{_e(undefined[metric])}">{UNDEFINED}</td>')
                    continue
                value = float(np.asarray(values[metric])[j])
                own = cell_units[metric][j] if shared[metric] is None and not math.isnan(value) else ""
                shown = f' <span class="unit">{_e(own)}</span>' if own else ""
                cells.append(f"<td>{_e(_number(value, time=metric in _SINCE_RELEASE))}{shown}</td>")
            rows.append(f'<tr data-compensator="{_e(comp)}">{"".join(cells)}</tr>')
        bodies.append('<tbody class="comp">\n' + "\n".join(rows) + "\n</tbody>")
    what = f"per law and output ({len(names)} outputs)" if several else "per law"
    return (
        f"<details>\n<summary>Every metric, {what}: the numbers of <code>metrics.json</code></summary>\n"
        f'<div class="wide">\n<table class="metrics">\n<thead><tr>{"".join(head)}</tr></thead>\n'
        + "\n".join(bodies) + "\n</table>\n</div>\n" + _full_notes(outcome) + "\n</details>"
    )


def _headline_notes(model: Headline, *, several_outputs: bool) -> str:
    """The terminal headline's footnotes that apply to `model`."""
    rows = [row for block in model.blocks for row in block.rows]
    cells = [cell for row in rows for cell in row.cells.values()]
    notes = [f"{BEST_NOTE}; its cell is green"]
    notes += [OVER_OUTPUTS_NOTE] if several_outputs else []
    notes += [SETTLED_IN_BAND_NOTE] if any(row.cells["settling"].value == 0 for row in rows) else []
    notes += [NEVER_NOTE] if any(cell.never for cell in cells) else []
    notes += [f"{UNDEFINED}: measured against the unsaturated twin, which (or the row itself) diverged "
              "(the cell's tooltip says when)"] if any(cell.undefined for cell in cells) else []
    notes += [RAN_AWAY_NOTE] if any(row.status.runaways for row in rows) else []
    notes += [SENSITIVE_NOTE] if any(row.status.sensitive for row in rows) else []
    return _list([*notes, _DEFINITIONS])


def _full_notes(outcome: ScenarioOutcome) -> str:
    notes = [f"{IN_BAND_NOTE}; never: not within the run; -: undefined (e.g. an L2 gain without a "
             f"disturbance); {UNDEFINED}: measured against the unsaturated twin, which (or the row itself) "
             "diverged (the cell's tooltip says when)"]
    notes += [SENSITIVE_NOTE] if outcome.sensitive_rows() else []
    return _list([*notes, _DEFINITIONS])


_DEFINITIONS = "definitions: dawr-mj metrics (dawr_mj.analysis.metrics.DEFINITIONS)"


def _list(notes: list[str]) -> str:
    items = "\n".join(f"<li>{_e(note)}</li>" for note in notes)
    return f'<ul class="notes">\n{items}\n</ul>'
