"""One colour and one line style per compensator, the same in every figure, sweep plot and recording.

People compare a run's PNGs, a sweep's summary and the rerun viewer side by side; if `none` were
blue in one and red in another they would read one law for the other. So the colours are read
here and nowhere else: each built-in law has the colour and line style its declaration gives
(`dawr_mj.compensators.declaration`), the twin its fixed grey, and any other label (a plugin
law) takes the next free colour of `EXTRA`, in the order the labels come (a run's rows always
come in the scenario's order, so a run's figures and its recording agree).

The built-ins' colours are Okabe and Ito's (hanus and mraw: two of Paul Tol's "muted"), which stay
apart for red-green colour-blind readers (none's vermillion is not conditional's bluish green). No
seven colours stay apart in greyscale, so each law also has a line style: two laws whose grey
(`grey_level`, the luminance Pillow's greyscale conversion gives) is within `GREY_APART` of each
other are drawn one solid and one dashed, and in every figure each has its own marker. The
reference is the dotted line (the paper's "(the dotted line)"), the unsaturated twin a thin grey
dash-dot: no law is drawn in either style.

Colours are 0-255 RGB triples; `matplotlib_colour` turns one into what matplotlib takes.
"""

from __future__ import annotations

from collections.abc import Iterable

from dawr_mj.compensators.declaration import RGB, builtin_laws
from dawr_mj.conventions import TWIN

TWIN_COLOUR: RGB = (110, 110, 110)
"""The unsaturated twin's grey, drawn thin and dash-dot (`TWIN_LINE_STYLE`): a reference, not a competitor."""
TWIN_LINE_STYLE = "-."
"""The twin's line style in figures and sweep plots; no built-in law is drawn dash-dot."""
REFERENCE_LINE_STYLE = ":"
"""The reference y_d's line style: dotted, as in the paper's figures; no built-in law is drawn dotted."""
GREY_APART = 25
"""Two built-in laws whose greys (`grey_level`, 0-255) are closer than this have different line styles."""

FIXED: dict[str, RGB] = {**{name: law.colour for name, law in builtin_laws().items()}, TWIN: TWIN_COLOUR}
"""The built-in laws' colours (their declarations', in rank order) and the unsaturated twin's."""

LINE_STYLES: dict[str, str] = {name: law.line_style for name, law in builtin_laws().items()}
"""Each built-in law's line style in figures and sweep plots (its declaration's)."""
MARKERS: dict[str, str] = {name: law.marker for name, law in builtin_laws().items()}
"""Each built-in law's marker in figures (sparse) and sweep plots (its declaration's)."""
OTHER_LINE_STYLE = "-"
"""The line style of any other law (a plugin)."""
OTHER_MARKER = "^"
"""The marker of any other law (a plugin)."""

EXTRA: tuple[RGB, ...] = ((51, 34, 136), (68, 170, 153), (153, 153, 51), (204, 102, 119))
"""Colours for other labels (plugin laws), in turn (Tol's muted indigo, teal, olive, rose); past
four they repeat."""

REFERENCE_ON_LIGHT: RGB = (0, 0, 0)
"""The reference y_d on a white figure."""
REFERENCE_IN_VIEWER: RGB = (150, 150, 150)
"""The reference y_d in the rerun viewer: a mid grey, seen on its dark theme and its light one
(black would vanish on the first, light grey on the second)."""
LIMIT_IN_VIEWER: RGB = (150, 150, 150)
"""The effort limits +-u_max in the rerun viewer, the same mid grey (they share no panel)."""
DISTURBANCE: RGB = (230, 171, 2)
"""The rerun viewer's mark of a disturbance (a bar over its window, the push's arrows): amber."""
DISTURBANCE_SHADE: RGB = (150, 150, 150)
"""The run figures' shade over a disturbance window: neutral grey, no law's hue (amber read as
clamp's orange there, and a grey shade survives a greyscale print as it is)."""


def colours(labels: Iterable[str]) -> dict[str, RGB]:
    """Each label's colour: `FIXED` where it has one, else the next of `EXTRA` in label order."""
    result, extra = {}, 0
    for label in labels:
        if label in result:
            continue
        if label in FIXED:
            result[label] = FIXED[label]
        else:
            result[label] = EXTRA[extra % len(EXTRA)]
            extra += 1
    return result


def line_style(label: str) -> str:
    """The line style a law's curves are drawn with: its declaration's, or `OTHER_LINE_STYLE`."""
    return LINE_STYLES.get(label, OTHER_LINE_STYLE)


def marker(label: str) -> str:
    """The marker a law's points are drawn with in sweep plots: its declaration's, or `OTHER_MARKER`."""
    return MARKERS.get(label, OTHER_MARKER)


def matplotlib_colour(rgb: RGB) -> tuple[float, float, float]:
    """`rgb` as matplotlib's 0-1 floats."""
    return tuple(c / 255.0 for c in rgb)


def grey_level(rgb: RGB) -> float:
    """`rgb`'s grey, 0-255, as a greyscale print or Pillow's `convert("L")` gives it (ITU-R 601-2 luma)."""
    r, g, b = rgb
    return (299 * r + 587 * g + 114 * b) / 1000
