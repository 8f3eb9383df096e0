"""What a run's figures show and how they are drawn: the user's choices (`--joints`,
`--figure-format`, `--figure-preset`) and the presets' sizes, fonts and line widths.

Light on purpose (no matplotlib): the CLI needs the file names (`figure_names`) before a run, to
refuse a folder whose files the run would replace.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from dawr_mj.errors import Problem, ScenarioError, did_you_mean

FORMATS = ("png", "pdf", "svg")
"""File formats: PNG a raster at the preset's dpi; PDF and SVG vector."""


@dataclass(frozen=True)
class FigurePreset:
    """The look of one figure kind. Sizes in inches, fonts in points at the final printed size."""

    name: str
    column_width: float
    """Width of one column of joint panels; the figure is `columns * column_width` wide, unless
    `width` fixes it (a paper's column does not widen with the number of joints)."""
    panel_height: float
    max_columns: int
    dpi: int
    font_size: float
    tick_size: float
    legend_size: float
    line_scale: float
    """Multiplies every line width (law lines are 1.3 pt at 1)."""
    width: float | None = None
    page_height: float | None = None
    """A paper's page: the figure is at most this tall, its panels shrunk to fit (None: no limit)."""
    min_panel_height: float = 0.0
    """The panels shrink no further than this (below it a 7-8 pt panel's ticks and title collide)."""

    def figure_size(self, columns: int, panel_rows: int) -> tuple[float, float]:
        """(width, height) in inches of a figure of `columns` cells across and `panel_rows` panels
        down, at most `page_height` tall; the legend and title take their room out of the panels
        (constrained layout)."""
        width = self.width if self.width is not None else self.column_width * columns
        height = self.panel_height * panel_rows
        return width, height if self.page_height is None else min(height, self.page_height)

    def fits(self, panel_rows: int) -> bool:
        """Whether `panel_rows` panels down fit the page at `min_panel_height` or taller."""
        return self.page_height is None or panel_rows * self.min_panel_height <= self.page_height

    def legend_columns(self, width: float) -> int:
        """Legend entries that fit across `width` inches: the longest ("sat(u) applied", its
        handle and the gap) takes about 11 times the font size in points."""
        return max(1, int(width * 72 / (11 * self.legend_size)))


PRESETS: dict[str, FigurePreset] = {
    preset.name: preset
    for preset in (
        # a screen or a slide: 8 x 9 in at 100 dpi per joint, matplotlib's 10 pt text
        FigurePreset("screen", column_width=8.0, panel_height=3.0, max_columns=3, dpi=100, font_size=10,
                     tick_size=10, legend_size=8, line_scale=1.0),
        # IEEE one column (3.5 in) and two columns (7.16 in): 7-8 pt text as printed, thinner lines,
        # 300 dpi, at most a page's 9.5 in of text height; one column holds two joints across, or
        # its panels would be too narrow to read
        FigurePreset("paper-1col", column_width=1.75, width=3.5, panel_height=1.2, max_columns=2, dpi=300,
                     font_size=8, tick_size=7, legend_size=7, line_scale=0.6, page_height=9.5,
                     min_panel_height=0.8),
        FigurePreset("paper-2col", column_width=2.39, width=7.16, panel_height=1.4, max_columns=3, dpi=300,
                     font_size=8, tick_size=7, legend_size=7, line_scale=0.7, page_height=9.5,
                     min_panel_height=0.8),
    )
}

DEFAULT_JOINT_CAP = 9
"""Without `--joints`, a figure shows at most this many joints (3 x 3 cells), those held at the
limit longest: a 30-joint robot's figure would be panels too small to read. `--joints` lifts it."""
ALL_JOINTS = "all"
"""`--joints all`: every joint, saturating ones first (the default draws only those)."""


@dataclass(frozen=True)
class FigureOptions:
    """The run's figure choices. joints: the joints to draw, in the user's order; `(ALL_JOINTS,)`
    every joint; None the joints that reach their effort limit (`dawr_mj.io.figures.layout`), up
    to `DEFAULT_JOINT_CAP`; fmt: one of `FORMATS`; preset: a `PRESETS` key."""

    joints: tuple[str, ...] | None = None
    fmt: str = "png"
    preset: str = "screen"

    @property
    def style(self) -> FigurePreset:
        return PRESETS[self.preset]

    def file_name(self, stem: str) -> str:
        return f"{stem}.{self.fmt}"

    def figure_names(self, labels: Sequence[str]) -> list[str]:
        """The figure files of a run with saturated rows `labels`: the overlay, then one per law."""
        return [self.file_name(stem) for stem in ("overlay", *labels)]


DEFAULT_FIGURES = FigureOptions()
"""The joints that reach their limit, PNG, the screen preset."""


def check_joints(joints: Sequence[str] | None, robot_joints: Sequence[str], *, file: str) -> None:
    """Raise `ScenarioError` naming `--joints`, the first unknown name and the robot's joints
    (`file`: the scenario the robot comes from); None and `ALL_JOINTS` alone are always fine."""
    if joints is not None and tuple(joints) == (ALL_JOINTS,):
        return
    for name in joints or ():
        if name not in robot_joints:
            known = ", ".join(robot_joints)
            hint = did_you_mean(name, robot_joints)
            allowed = f"one of the robot's joints: {known}, or {ALL_JOINTS} alone{hint}"
            raise ScenarioError([Problem(file, "--joints", name, allowed)])
