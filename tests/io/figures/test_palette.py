"""One colour per compensator: the run figures, the sweep plots and the recording take theirs
from `dawr_mj.io.figures.palette`, so a law is the same colour in all three; a built-in's colour,
line style and marker are those its module declares (`dawr_mj.compensators.declaration`)."""

from __future__ import annotations

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pytest

from dawr_mj.compensators.declaration import builtin_laws
from dawr_mj.conventions import TWIN
from dawr_mj.io.figures.overlay import _draw
from dawr_mj.io.figures.palette import (
    EXTRA,
    FIXED,
    GREY_APART,
    LIMIT_IN_VIEWER,
    OTHER_LINE_STYLE,
    OTHER_MARKER,
    REFERENCE_IN_VIEWER,
    REFERENCE_LINE_STYLE,
    REFERENCE_ON_LIGHT,
    TWIN_LINE_STYLE,
    colours,
    grey_level,
    line_style,
    marker,
    matplotlib_colour,
)
from dawr_mj.io.recording import RecordingLayout
from dawr_mj.runners.sweep.plot import _draw_panel
from dawr_mj.runners.sweep.spec import PlotSpec
from dawr_mj.sim.trace import RunResult
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document
from tests.io.figures.test_overlay import _trace

LAWS = ("backcalc", "none", "mine", "daw")  # not the palette's order, and a plugin law among them


def test_built_in_laws_have_fixed_distinct_colours_and_others_take_the_extras_in_order():
    got = colours(["daw", "mine", "none", "theirs", TWIN, "mine"])
    assert got["daw"] == FIXED["daw"] and got["none"] == FIXED["none"] and got[TWIN] == FIXED[TWIN]
    assert (got["mine"], got["theirs"]) == EXTRA[:2]
    assert len(set(FIXED.values())) == len(FIXED)
    assert not set(FIXED.values()) & set(EXTRA)  # a plugin law never looks like a built-in one
    assert colours(["none"]) == {"none": FIXED["none"]}  # a law's colour does not hang on who else ran
    assert all(FIXED[name] == law.colour for name, law in builtin_laws().items())


def _expected(label: str) -> tuple[float, float, float]:
    return matplotlib_colour(colours([*LAWS, TWIN])[label])


def _drawn(axes) -> dict[str, tuple]:
    return {line.get_label(): mcolors.to_rgb(line.get_color())
            for ax in axes for line in ax.get_lines() if not line.get_label().startswith("_")}


def test_the_run_figure_draws_each_law_in_its_palette_colour():
    t = np.linspace(0.0, 5.0, 200)
    result = RunResult(
        scenario=validate_scenario(paper_document()),
        traces={law: _trace(law, t, True, 1.0 + i) for i, law in enumerate(LAWS)},
        twin=_trace(TWIN, t, False, 0.5), release_time=None, timestep=t[1] - t[0],
    )
    drawn = _drawn(_draw(result, list(result.traces.values()), "all", None).axes)
    for label in (*LAWS, TWIN):
        assert drawn[label] == pytest.approx(_expected(label)), label


def test_the_sweep_plot_draws_each_law_in_its_palette_colour():
    rows = [{"compensator": law, "status": "ok", "x": x, "overshoot": x * (i + 1)}
            for i, law in enumerate((*LAWS, TWIN)) for x in (1.0, 2.0)]
    fig, panel = plt.subplots()
    _draw_panel(panel, rows, "overshoot", PlotSpec(x="x"), single_axis=True)
    drawn = _drawn([panel])
    plt.close(fig)
    for label in (*LAWS, TWIN):
        assert drawn[label] == pytest.approx(_expected(label)), label


def test_the_recording_colours_each_run_as_the_figures_do():
    layout = RecordingLayout(runs=(*LAWS, TWIN), joints=("slider",), outputs=("slider",), y_name="q",
                             yd_name="q_d", has_wall=False, robot="r")
    for label in (*LAWS, TWIN):
        assert matplotlib_colour(layout.color(label)) == pytest.approx(_expected(label)), label
    # the reference and the limits stay visible on the viewer's dark theme and on its light one
    for grey in (REFERENCE_IN_VIEWER, LIMIT_IN_VIEWER):
        assert all(abs(c - 0) > 100 and abs(c - 255) > 100 for c in grey)


def test_the_figures_draw_each_law_in_its_declared_line_style_and_the_sweep_plot_with_its_marker():
    laws = (*LAWS, *(name for name in builtin_laws() if name not in LAWS))  # every built-in, and a plugin
    t = np.linspace(0.0, 5.0, 200)
    result = RunResult(
        scenario=validate_scenario(paper_document()),
        traces={law: _trace(law, t, True, 1.0 + i) for i, law in enumerate(laws)},
        twin=_trace(TWIN, t, False, 0.5), release_time=None, timestep=t[1] - t[0],
    )
    lines = [line for ax in _draw(result, list(result.traces.values()), "all", None).axes
             for line in ax.get_lines() if line.get_label() in laws]
    assert {line.get_label() for line in lines} == set(laws)
    for line in lines:
        assert line.get_linestyle() == line_style(line.get_label()), line.get_label()
    rows = [{"compensator": law, "status": "ok", "x": x, "overshoot": x * (i + 1)}
            for i, law in enumerate((*laws, TWIN)) for x in (1.0, 2.0)]
    fig, panel = plt.subplots()
    _draw_panel(panel, rows, "overshoot", PlotSpec(x="x"), single_axis=True)
    drawn = {line.get_label(): (line.get_marker(), line.get_linestyle()) for line in panel.get_lines()}
    plt.close(fig)
    for name, law in builtin_laws().items():
        assert drawn[name] == (law.marker, law.line_style), name
    assert drawn["mine"] == (OTHER_MARKER, OTHER_LINE_STYLE) and (marker("mine"), line_style("mine")) == (
        OTHER_MARKER, OTHER_LINE_STYLE)
    assert drawn[TWIN] == ("", TWIN_LINE_STYLE)


def _looks() -> dict[str, tuple[float, str]]:
    """What tells each drawn line apart in greyscale: its grey and its line style."""
    looks = {name: (grey_level(FIXED[name]), line_style(name)) for name in builtin_laws()}
    looks[TWIN] = (grey_level(FIXED[TWIN]), TWIN_LINE_STYLE)
    looks["reference"] = (grey_level(REFERENCE_ON_LIGHT), REFERENCE_LINE_STYLE)
    return looks


def _alike_in_grey(looks: dict[str, tuple[float, str]]) -> list[tuple[str, str]]:
    """The pairs of lines a greyscale print cannot tell apart: close greys and one line style."""
    names = list(looks)
    return [(a, b) for i, a in enumerate(names) for b in names[i + 1:]
            if abs(looks[a][0] - looks[b][0]) < GREY_APART and looks[a][1] == looks[b][1]]


def test_in_greyscale_every_two_lines_differ_in_grey_or_in_line_style():
    assert _alike_in_grey(_looks()) == []
    # the twin and the reference have styles of their own: no law reads as either
    assert not {TWIN_LINE_STYLE, REFERENCE_LINE_STYLE} & {line_style(name) for name in builtin_laws()}
    assert len({law.marker for law in builtin_laws().values()}) == len(builtin_laws())
    # the check can fail: the former palette (matplotlib's tab10, every law solid) did
    former = {"none": (214, 39, 40), "daw": (31, 119, 180), "conditional": (44, 160, 44),
              "backcalc": (148, 103, 189), "clamp": (255, 127, 14)}
    alike = _alike_in_grey({name: (grey_level(rgb), "-") for name, rgb in former.items()})
    assert ("none", "daw") in alike and ("daw", "conditional") in alike


def test_the_greys_are_those_of_pillows_greyscale_conversion():
    from PIL import Image

    for rgb in (*FIXED.values(), *EXTRA):
        grey = Image.new("RGB", (1, 1), rgb).convert("L").getpixel((0, 0))
        assert abs(grey - grey_level(rgb)) <= 1, rgb
