"""The headline of a finished scenario: a few numbers per law, which law did best, which joints saturated.

Pure data for any renderer (the terminal table, report.html): no text layout here, only values,
labels, units and markers. From a `ScenarioOutcome`:

- one `HeadlineBlock` per output kind, the outputs grouped by unit: a joint-space arm's joints
  (rad, or m for prismatic joints), a task-space pose's positions (m) and rotations (rad), a
  wall force (N). Per block, one `HeadlineRow` per row (each law, then the twin) with one `Cell`
  per `HEADLINE_COLUMNS`:

  * `peak_error`: max over the block's outputs of `peak_error_after_release` (two-sided: a joint
    that runs away on the side it was pushed to reads as large, never as 0), with the output's name;
  * `J`: eq. (12) summed over the block's outputs;
  * `deviation`: the norm over the block's outputs of `tracking_deviation`,
    sqrt(sum over outputs of ||y_j - y_twin,j||^2) = ||y - y_twin||_2 of the whole block (the
    norm, not the worst output: it sums the squares as J does, so a law that spreads the
    deviation over joints is not favoured over one that keeps it on one);
  * `settling`: the worst output's `settling_time` (NaN, "never", if any output never settles);
  * `saturated`: time saturated [s], h x the clamped steps (`metrics.clamped_steps`) of the
    worst output (the saturated fraction as a time: 0.087 s reads better than 0.0124).

  and a `RowStatus`: "ok", "diverged" or "failed", sensitive or not (`analysis.sensitivity`),
  and the runaway flags of its joints (`analysis.runaway`).
- `best`: in each column, the laws with the smallest value (every column is lower-is-better).
  The twin is no competitor, nor is a row that diverged or failed (its numbers cover only what it
  ran); an undefined value (NaN against a twin that diverged) competes with nothing; a settling
  time that is "never" loses to any time. Values within `TIE` x the column's largest share the best;
  when every competitor ties, or there is one competitor, no value is marked: nothing
  distinguishes them.
- `saturating`: the joints that reach their effort limit (|u| > limit) in some saturated row, in
  joint order; when the outputs are two or more joints, `joint_blocks` gives each of them a
  `HeadlineBlock` of its own (peak error, settling, time saturated), marked the same way (with
  one joint, its block would be the headline again).

The terminal's headline (`dawr_mj.io.terminal_table`) and report.html render this model; every
metric's definition is in `metrics.DEFINITIONS` (`dawr-mj metrics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from dawr_mj.analysis.metrics import clamped_actuators, clamped_steps
from dawr_mj.analysis.runaway import Runaway
from dawr_mj.conventions import TWIN

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome

TIE = 1e-9
"""Values within this fraction of the column's largest |value| of the smallest tie for best
(round-off)."""


@dataclass(frozen=True)
class Column:
    """One headline column: key, its label and unit ({y}: the block's output unit), the metric
    it is read from (`metrics.DEFINITIONS`; "" for the time saturated, counted from the clamps),
    how it goes over the block's outputs: "worst" (max, with the output), "sum" or "norm", and
    what it is, in words (`dawr-mj metrics` prints it)."""

    key: str
    label: str
    unit: str
    metric: str
    over_outputs: str
    text: str


HEADLINE_COLUMNS = (
    Column("peak_error", "peak |e| after release", "{y}", "peak_error_after_release", "worst",
           "the worst output's `peak_error_after_release`, and which output it is"),
    Column("J", "J (eq. 12)", "{y}^2 s^3", "J", "sum", "`J` summed over the outputs"),
    Column("deviation", "||y - y_twin||", "{y} s^0.5", "tracking_deviation", "norm",
           "the norm of `tracking_deviation` over the outputs, sqrt(sum of squares): ||y - y_twin||_2 "
           "of them all"),
    Column("settling", "settle", "s", "settling_time", "worst",
           "the worst output's `settling_time` (`never` if one never settles)"),
    Column("saturated", "time saturated", "s", "", "worst",
           "h x the steps in which the saturation changed the output's command (`saturated_fraction` "
           "as a time), the worst output's"),
)
"""The headline block's columns, in order."""
JOINT_COLUMNS = tuple(c for c in HEADLINE_COLUMNS if c.key in ("peak_error", "settling", "saturated"))
"""The columns of a saturating joint's own block."""


@dataclass(frozen=True)
class Cell:
    """One value: NaN for a time that is "never" (`never`) or a metric that is undefined
    (`undefined`, the reason); `output`, the output a "worst" value comes from; `best`, whether it
    is (one of) the column's best."""

    value: float
    output: str = ""
    best: bool = False
    undefined: str = ""

    @property
    def never(self) -> bool:
        return math.isnan(self.value) and not self.undefined


@dataclass(frozen=True)
class RowStatus:
    """state: "ok", "diverged" or "failed"; sensitive: a headline metric moves by more than 1 %
    under a hair's perturbation of q0; runaways: the joints that ran away."""

    state: str = "ok"
    sensitive: bool = False
    runaways: tuple[Runaway, ...] = ()

    @property
    def competes(self) -> bool:
        """Whether the row may be best: it ran to the end."""
        return self.state == "ok"


@dataclass(frozen=True)
class HeadlineRow:
    label: str
    twin: bool
    status: RowStatus
    cells: dict[str, Cell]


@dataclass(frozen=True)
class HeadlineBlock:
    """The rows over `outputs` (all in `unit`); `columns` their columns; `joint`: the joint a
    saturating joint's block is about, else ""."""

    unit: str
    outputs: tuple[str, ...]
    columns: tuple[Column, ...]
    rows: tuple[HeadlineRow, ...]
    joint: str = ""

    def best(self, key: str) -> list[str]:
        """The labels of the rows best in column `key`."""
        return [row.label for row in self.rows if row.cells[key].best]


@dataclass(frozen=True)
class Headline:
    scenario: str
    description: str
    blocks: tuple[HeadlineBlock, ...]
    saturating: tuple[str, ...]
    """The joints that reach their effort limit in some saturated row."""
    joint_outputs: bool = False
    """Whether the outputs are the arm's joints (y = q)."""
    joint_blocks: tuple[HeadlineBlock, ...] = field(default=())
    """One block per saturating joint when the outputs are two or more joints; else empty."""


def _cell_values(outcome: ScenarioOutcome, label: str, column: Column, outputs: list[int],
                 saturated: dict[str, np.ndarray]) -> tuple[float, str]:
    """(value, output name) of `column` for row `label` over the output indices `outputs`."""
    values = saturated[label] if not column.metric else outcome.metrics[label][column.metric]
    values = np.asarray(values, dtype=float)[outputs]
    names = [outcome.output_names[j] for j in outputs]
    if column.over_outputs == "sum":
        return float(values.sum()), ""
    if column.over_outputs == "norm":
        return float(np.sqrt(np.sum(values**2))), ""
    if np.isnan(values).any():  # "never" (or undefined) on one output is the block's worst
        return math.nan, names[int(np.argmax(np.isnan(values)))]
    j = int(np.argmax(values))
    several_alike = len(names) > 1 and values.min() == values[j]
    return float(values[j]), "" if several_alike else names[j]  # all equal: no worst one


def _mark_best(rows: list[dict], columns: tuple[Column, ...], competes: list[bool]) -> None:
    """Set "best" in each column's cells (dicts) of the competing rows: the module's rules."""
    for column in columns:
        values = [row[column.key]["value"] if ok and not row[column.key]["undefined"] else math.nan
                  for row, ok in zip(rows, competes, strict=True)]
        finite = [v for v in values if not math.isnan(v)]
        contenders = sum(competes)
        if contenders < 2 or not finite:
            continue
        low, scale = min(finite), max(map(abs, finite))
        # relative to the column's largest value: J of 1.7e-32 and 6e-33 against none's 0.014 are
        # both round-off zeros (Theorem 1), and neither is better
        best = [not math.isnan(v) and v - low <= TIE * scale for v in values]
        if sum(best) == contenders:
            continue  # every competitor ties (a "never" loses: it is not one of them)
        for row, is_best in zip(rows, best, strict=True):
            row[column.key]["best"] = is_best


def _block(outcome: ScenarioOutcome, unit: str, outputs: list[int], columns: tuple[Column, ...],
           statuses: dict[str, RowStatus], saturated: dict[str, np.ndarray],
           joint: str = "") -> HeadlineBlock:
    cells = []
    for label in outcome.metrics:
        undefined = outcome.undefined(label)
        row = {}
        for column in columns:
            value, output = _cell_values(outcome, label, column, outputs, saturated)
            why = undefined.get(column.metric, "")
            row[column.key] = {"value": value, "output": output, "best": False, "undefined": why}
        cells.append(row)
    competes = [label != TWIN and statuses[label].competes for label in outcome.metrics]
    _mark_best(cells, columns, competes)
    rows = tuple(
        HeadlineRow(label, label == TWIN, statuses[label], {key: Cell(**cell) for key, cell in row.items()})
        for label, row in zip(outcome.metrics, cells, strict=True)
    )
    names = tuple(outcome.output_names[j] for j in outputs)
    return HeadlineBlock(unit, names, columns, rows, joint)


def headline(outcome: ScenarioOutcome) -> Headline:
    """The headline of `outcome` (the module's docstring says what it holds)."""
    judging = outcome.judging
    sensitive = set(outcome.sensitive_rows())
    statuses = {
        label: RowStatus(outcome.trace(label).status, label in sensitive, tuple(outcome.runaways(label)))
        for label in outcome.metrics
    }
    # time saturated [s] per output: h x the steps the saturation changed the output's command
    saturated = {
        label: clamped_steps(outcome.trace(label), judging.effort_limit, judging.saturation).sum(axis=0)
        * judging.h
        for label in outcome.metrics
    }
    units = list(outcome.experiment.output.units)
    kinds = list(dict.fromkeys(units))  # in the outputs' order
    blocks = tuple(
        _block(outcome, unit, [j for j, u in enumerate(units) if u == unit], HEADLINE_COLUMNS, statuses,
               saturated)
        for unit in kinds
    )
    joints = list(outcome.experiment.model.joint_names)
    reach = np.zeros(len(joints), dtype=bool)
    for trace in outcome.result.traces.values():
        if trace.t.size:  # the clip policy's clamps: exactly the steps with |u| > limit
            reach |= clamped_actuators(trace, judging.effort_limit, "clip").any(axis=0)
    saturating = tuple(name for name, hit in zip(joints, reach, strict=True) if hit)
    joint_outputs = outcome.output_names == joints
    joint_blocks = ()
    if joint_outputs and len(joints) > 1:
        joint_blocks = tuple(
            _block(outcome, units[joints.index(name)], [joints.index(name)], JOINT_COLUMNS, statuses,
                   saturated, joint=name)
            for name in saturating
        )
    scenario = outcome.experiment.scenario
    return Headline(scenario.name, scenario.description, blocks, saturating, joint_outputs, joint_blocks)
