"""Which cells a run figure has and where they go: a cell is one output's or one joint's column of
panels, cells are laid out at most `FigurePreset.max_columns` across, row group under row group.

Joint outputs (position control: one output per joint, each with its own actuator): a cell per
joint, y / x_c / u, the joints the saturated rows hold at the limit longest first, so the windup
is in the top-left cell. Other outputs (task space, a wall force over several joints): a cell per
output (y / x_c) in the output's order, then a cell per joint's effort u, saturating first.

By default only the joints that reach their effort limit are drawn (windup happens there; a
joint that never clamps runs as its twin does, and on a 7-joint arm its panels took the page and
most of the drawing time); the figure names the joints it leaves out. If no joint reaches its
limit, every joint is drawn. `--joints` chooses, `--joints all` draws every joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from dawr_mj.io.figures.options import ALL_JOINTS, DEFAULT_JOINT_CAP
from dawr_mj.sim.trace import Trace, samples_at_limit


@dataclass(frozen=True)
class Cell:
    """One column of panels: `output` (an index of the outputs) draws y and x_c, `actuator` (an
    index of the joints) u; either may be None. `title` names it."""

    title: str
    output: int | None
    actuator: int | None


def joint_order(traces: Sequence[Trace], joint_names: Sequence[str],
                chosen: Sequence[str] | None) -> list[int]:
    """The joints to draw, as indices: `chosen` in its order; `(ALL_JOINTS,)` every joint; None
    the joints some row of `traces` holds at the effort limit (every joint if none is), at most
    `DEFAULT_JOINT_CAP`. Saturating joints come first, the longest at the limit first (ties in
    joint order)."""
    if chosen is not None and tuple(chosen) != (ALL_JOINTS,):
        return [list(joint_names).index(name) for name in dict.fromkeys(chosen)]
    held = samples_at_limit(traces, len(joint_names))
    order = sorted(range(len(joint_names)), key=lambda i: -held[i])  # stable: ties keep joint order
    if chosen is not None:
        return order
    return ([i for i in order if held[i]] or order)[:DEFAULT_JOINT_CAP]


def left_out(twin: Trace, traces: Sequence[Trace], chosen: Sequence[str] | None) -> list[str]:
    """The joints a default figure does not draw, in joint order (none when the user chose)."""
    if chosen is not None:
        return []
    joints = _joint_names(twin)
    drawn = set(joint_order(traces, joints, None))
    return [name for i, name in enumerate(joints) if i not in drawn]


def _joint_names(twin: Trace) -> list[str]:
    return list(twin.joint_names) or [f"joint {i + 1}" for i in range(twin.u.shape[1])]


def cells(twin: Trace, traces: Sequence[Trace], chosen: Sequence[str] | None) -> list[list[Cell]]:
    """The figure's cells in groups that never share a row (outputs apart from joints' efforts);
    `traces` are the saturated rows whose time at the limit orders the joints."""
    joints = _joint_names(twin)
    order = joint_order(traces, joints, chosen)
    outputs = twin.output_names
    if len(outputs) == len(joints):  # an output per joint, driven by its own actuator
        titles = [outputs[i] if outputs[i] == joints[i] else f"{outputs[i]} ({joints[i]})" for i in order]
        return [[Cell(title, i, i) for title, i in zip(titles, order, strict=True)]]
    return [[Cell(name, k, None) for k, name in enumerate(outputs)],
            [Cell(f"{joints[i]} effort", None, i) for i in order]]


def rows_of(groups: list[list[Cell]], columns: int) -> list[list[Cell]]:
    """The groups cut into rows of at most `columns` cells."""
    return [group[i:i + columns] for group in groups for i in range(0, len(group), columns)]
