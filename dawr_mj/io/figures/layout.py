"""Which cells a run figure has and where they go: a cell is one output's or one joint's column of
panels, cells are laid out at most `FigurePreset.max_columns` across, row group under row group.

No cell is left empty: a group is cut into as few rows as it needs and filled evenly (7 joints in
threes: 3, 2, 2), a shorter row's cells drawn wider. A paper preset's figure is at most a page
tall (`FigurePreset.page_height`): its panels shrink to fit, down to `min_panel_height`; past
that, the default figure leaves out the joints held at the limit least (its heading names them)
and a `--joints` list that cannot fit is refused before the run (`check_page`), naming how many
fit. Splitting a figure over pages was not chosen: a run's file names are fixed before it starts
(the folder is checked against them), and a paper's figure is one float on one page anyway.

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

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.io.figures.options import ALL_JOINTS, DEFAULT_JOINT_CAP, FigurePreset
from dawr_mj.sim.trace import Trace, samples_at_limit

SMALL_MULTIPLES_PAST = 2
"""An overlay of more compensators than this draws u one small panel per compensator."""


@dataclass(frozen=True)
class Cell:
    """One column of panels: `output` (an index of the outputs) draws y and x_c, `actuator` (an
    index of the joints) u; either may be None. `title` names it."""

    title: str
    output: int | None
    actuator: int | None

    def panels(self, laws: int) -> int:
        """How many panels tall the cell is in a figure of `laws` saturated rows: y and x_c for an
        output, u for a joint (one small panel per law past `SMALL_MULTIPLES_PAST`)."""
        efforts = laws if laws > SMALL_MULTIPLES_PAST else 1
        return (2 if self.output is not None else 0) + (efforts if self.actuator is not None else 0)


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
    return cells_of(joint_order(traces, joints, chosen), joints, twin.output_names)


def cells_of(order: Sequence[int], joints: Sequence[str], outputs: Sequence[str]) -> list[list[Cell]]:
    """`cells` of the joints `order` (indices, in drawing order) of a robot with these joints and outputs."""
    if len(outputs) == len(joints):  # an output per joint, driven by its own actuator
        titles = [outputs[i] if outputs[i] == joints[i] else f"{outputs[i]} ({joints[i]})" for i in order]
        return [[Cell(title, i, i) for title, i in zip(titles, order, strict=True)]]
    return [[Cell(name, k, None) for k, name in enumerate(outputs)],
            [Cell(f"{joints[i]} effort", None, i) for i in order]]


def rows_of(groups: list[list[Cell]], columns: int) -> list[list[Cell]]:
    """Each group cut into as few rows of at most `columns` cells as it needs, filled evenly
    (the first rows one cell more): no row has an empty cell."""
    rows = []
    for group in groups:
        count = -(-len(group) // columns)
        if not count:
            continue
        size, longer = divmod(len(group), count)
        start = 0
        for r in range(count):
            stop = start + size + (r < longer)
            rows.append(group[start:stop])
            start = stop
    return rows


def panel_rows(rows: list[list[Cell]], laws: int) -> int:
    """How many panels tall `rows` are: each row as tall as its tallest cell."""
    return sum(max(cell.panels(laws) for cell in row) for row in rows)


def fit_page(groups: list[list[Cell]], style: FigurePreset, laws: int) -> tuple[list[list[Cell]], list[Cell]]:
    """(rows, the joint cells left out): `rows_of` the groups, leaving out the last joints' cells
    (those held at the limit least) until the figure fits `style`'s page (`FigurePreset.fits`);
    outputs' cells are always drawn."""
    groups = [list(group) for group in groups]
    dropped: list[Cell] = []
    while not style.fits(panel_rows(rows_of(groups, style.max_columns), laws)):
        joints = next((g for g in reversed(groups) if g and g[-1].actuator is not None and len(g) > 1), None)
        if joints is None:
            break  # one joint, or outputs only: drawn whatever the page
        dropped.insert(0, joints.pop())
    return rows_of([g for g in groups if g], style.max_columns), dropped


def check_page(chosen: Sequence[str] | None, joints: Sequence[str], outputs: Sequence[str], laws: int,
               style: FigurePreset, *, file: str) -> None:
    """Raise `ScenarioError` naming `--joints` when the joints it chooses (`(ALL_JOINTS,)`: every
    joint) do not fit `style`'s page in a figure of `laws` saturated rows, with how many do."""
    if chosen is None or style.page_height is None:
        return
    names = list(joints) if tuple(chosen) == (ALL_JOINTS,) else list(dict.fromkeys(chosen))
    order = [list(joints).index(name) for name in names]
    _, dropped = fit_page(cells_of(order, joints, outputs), style, laws)
    if dropped:
        fit = len(names) - len(dropped)
        allowed = (f"at most {fit} joint{'s' * (fit != 1)}: a {style.name} figure of {laws} compensators "
                   f"is at most {style.page_height:g} in tall (one page); name fewer, or use "
                   "--figure-preset screen")
        raise ScenarioError([Problem(file, "--joints", ",".join(chosen), allowed)])
