"""The sweep's summary figure drawn from small tables built here (no sweep runs): lines for one
axis, heatmaps for two grid axes, points for more; legend order, palette colours, missing cells."""

import math

import matplotlib
import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.colors import to_rgb
from matplotlib.patches import Rectangle
from PIL import Image

from dawr_mj.builders.experiment import build
from dawr_mj.conventions import TWIN
from dawr_mj.io.figures.palette import FIXED, colours, matplotlib_colour
from dawr_mj.runners.sweep.plot import (
    MAX_ANNOTATED_CELLS,
    NO_VALUE_LABEL,
    column_units,
    legend_order,
    plot_study,
    plot_summary,
    summary_figure,
)
from dawr_mj.runners.sweep.spec import PlotSpec
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the headless backend

BUILT_IN = ["none", "daw", "conditional", "backcalc", "clamp"]
UNITS = {"overshoot": "m", "J": "m^2 s^3"}


def _table(axes: dict[str, list], comps: list[str], *, failed=frozenset()) -> pa.Table:
    """Rows of the grid's product (first axis slowest), then each compensator and the twin, as a
    sweep's results table lists them; metrics made up from the row's place. `failed`: (index of
    the point, compensator) pairs whose run diverged."""
    keys = list(axes)
    points = [dict(zip(keys, combo, strict=True)) for combo in _product([axes[k] for k in keys])]
    rows = []
    for i, point in enumerate(points):
        for c, comp in enumerate([*comps, TWIN]):
            ok = (i, comp) not in failed
            j = 0.0 if comp == TWIN else 10.0 ** -(i + c)
            rows.append({**point, "compensator": comp, "status": "ok" if ok else "diverged",
                         "overshoot": 0.01 * (i + 1) * (c + 1), "J": j})
    return pa.Table.from_pylist(rows)


def _product(lists):
    if not lists:
        return [()]
    return [(v, *rest) for v in lists[0] for rest in _product(lists[1:])]


def _figure_legend_labels(fig) -> list[str]:
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def _data_axes(fig):
    """The panels that hold data: not colour bars, not the ones turned off."""
    return [a for a in fig.axes if a.axison and (a.images or a.lines)]


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# --------------------------------------------------------------------------------------------
# One axis: lines


def test_one_axis_lines_follow_the_fixed_order_and_the_palette():
    comps = ["clamp", "mylaw", "none", "daw"]  # as a scenario might list them, a plugin among them
    table = _table({"plant.friction.coulomb": [12.5, 25.0, 37.5]}, comps)
    fig = summary_figure(table, PlotSpec(x="plant.friction.coulomb", metrics=["overshoot", "J"]),
                         axes=["plant.friction.coulomb"], units=UNITS, title="a title")
    panels = _data_axes(fig)
    assert len(panels) == 2
    assert [p.get_ylabel() for p in panels] == ["overshoot [m]", "J, eq. (12) [m^2 s^3]"]
    assert _figure_legend_labels(fig) == ["none", "daw", "clamp", "mylaw", TWIN]
    assert all(p.get_legend() is None for p in panels)  # one legend for the figure, none on a panel
    palette = colours([*comps, TWIN])
    assert palette["mylaw"] not in FIXED.values()
    for panel in panels:
        for line in panel.lines:
            assert to_rgb(line.get_color()) == pytest.approx(matplotlib_colour(palette[line.get_label()]))
    j_labels = [line.get_label() for line in panels[1].lines]
    assert TWIN not in j_labels  # J is measured against the twin: identically zero there
    assert panels[1].get_yscale() == "log"


def test_the_title_and_the_legend_overlap_no_panel():
    table = _table({"sensing.delay": [0.0, 1.0, 2.0]}, BUILT_IN)
    fig = summary_figure(table, PlotSpec(x="sensing.delay", metrics=["overshoot", "J"]),
                         axes=["sensing.delay"], title="a title long enough to reach the legend if they met")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    title = fig._suptitle.get_window_extent(renderer)
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    for panel in _data_axes(fig):
        tight = panel.get_tightbbox(renderer)
        assert not tight.overlaps(title) and not tight.overlaps(box)
    assert not title.overlaps(box)
    assert 0 <= box.x0 and box.x1 <= fig.bbox.width and box.y0 >= 0  # not cut off


@settings(max_examples=60, deadline=None)
@given(st.permutations([*BUILT_IN, "law_a", "law_b", TWIN]).flatmap(
    lambda labels: st.integers(1, len(labels)).map(lambda n: labels[:n])))
def test_legend_order_is_fixed_whatever_the_listing(labels):
    order = legend_order(labels)
    assert sorted(order) == sorted(labels)
    assert [c for c in order if c in BUILT_IN] == [c for c in BUILT_IN if c in labels]
    assert [c for c in order if c.startswith("law_")] == [c for c in labels if c.startswith("law_")]
    if TWIN in labels:
        assert order[-1] == TWIN
    built_in = [order.index(c) for c in order if c in BUILT_IN]
    plugins = [order.index(c) for c in order if c.startswith("law_")]
    assert not built_in or not plugins or max(built_in) < min(plugins)


# --------------------------------------------------------------------------------------------
# Two grid axes: heatmaps

X_VALUES, Y_VALUES = [0.6667, 1.0, 1.3333, 2.0], [0.25, 0.5, 0.75]
GRID = {"model.mass_scale": X_VALUES, "plant.friction.coulomb": Y_VALUES}
PLOT = PlotSpec(x="model.mass_scale", metrics=["overshoot", "J"], x_label="model mass / plant mass")


def _heatmaps(table, plot=PLOT):
    return summary_figure(table, plot, axes=list(GRID), grid_axes=list(GRID), units=UNITS, title="t")


def test_two_grid_axes_draw_a_heatmap_per_metric_and_compensator():
    table = _table(GRID, ["daw", "none"])
    fig = _heatmaps(table)
    panels = _data_axes(fig)
    # overshoot: none, daw and the twin; J: none and daw (measured against the twin)
    assert [p.get_title() for p in panels] == ["none", "daw", TWIN, "", ""]
    for panel in panels:
        assert len(panel.images) == 1
        assert [t.get_text() for t in panel.get_xticklabels()] == ["0.6667", "1", "1.3333", "2"]
        assert [t.get_text() for t in panel.get_yticklabels()] == ["0.25", "0.5", "0.75"]
    bars = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    # J spans 12 decades here: the darkest colour stands for everything 1e-9 below the largest
    assert [b.get_ylabel() for b in bars] == ["overshoot [m]",
                                              "J, eq. (12) [m^2 s^3]\n(darkest: below 1e-09 of the largest)"]
    # cell (y i, x j) is the point (x_j, y_i): rows y upwards, columns x across
    rows = table.to_pylist()
    none = panels[0].images[0].get_array()
    for i, y in enumerate(Y_VALUES):
        for j, x in enumerate(X_VALUES):
            (row,) = [r for r in rows if r["compensator"] == "none" and r["model.mass_scale"] == x
                      and r["plant.friction.coulomb"] == y]
            assert none[i, j] == pytest.approx(row["overshoot"])
    # one colour scale per metric: the compensators of a row share it
    norms = [p.images[0].norm for p in panels]
    assert norms[0] is norms[1] is norms[2] and norms[3] is norms[4]
    assert (norms[0].vmin, norms[0].vmax) == pytest.approx((0.01, 0.01 * 12 * 3))
    assert panels[3].images[0].norm.__class__.__name__ == "LogNorm"
    first_of_none = next(r for r in rows if r["compensator"] == "none")
    assert f"{first_of_none['overshoot']:.2g}" in [t.get_text() for t in panels[0].texts]
    assert len(panels[0].texts) == len(X_VALUES) * len(Y_VALUES)


def test_each_compensator_is_titled_in_its_palette_colour():
    comps = ["backcalc", "none", "mylaw"]
    fig = _heatmaps(_table(GRID, comps))
    palette = colours([*comps, TWIN])
    titled = [p for p in _data_axes(fig) if p.get_title()]
    assert [p.get_title() for p in titled] == ["none", "backcalc", "mylaw", TWIN]
    for panel in titled:
        assert to_rgb(panel.title.get_color()) == pytest.approx(matplotlib_colour(palette[panel.get_title()]))


def test_a_cell_without_a_value_is_hatched_and_the_legend_says_why():
    failed = {(4, "daw")}  # point 4: x = 1.0, y = 0.5 (first axis slowest, 3 values of y each)
    fig = _heatmaps(_table(GRID, ["none", "daw"], failed=failed))
    panels = _data_axes(fig)
    daw = panels[1]
    values = daw.images[0].get_array()
    assert np.ma.is_masked(values[1, 1]) and np.ma.count_masked(values) == 1
    hatched = [p for p in daw.patches if isinstance(p, Rectangle) and p.get_hatch()]
    assert [(p.get_x(), p.get_y()) for p in hatched] == [(0.5, 0.5)]
    assert NO_VALUE_LABEL in _figure_legend_labels(fig)
    assert all(not p.patches for p in panels if p is not daw and p is not panels[4])  # J of daw too
    assert str(values.fill_value) and not any(t.get_text() == "nan" for t in daw.texts)


def test_no_legend_when_every_cell_has_a_value():
    fig = _heatmaps(_table(GRID, ["none", "daw"]))
    assert NO_VALUE_LABEL not in _figure_legend_labels(fig)


def test_a_big_grid_writes_no_values_in_its_cells():
    many = MAX_ANNOTATED_CELLS + 1
    grid = {"model.mass_scale": [0.5 + 0.1 * i for i in range(many)], "plant.friction.coulomb": [0.25, 0.5]}
    fig = summary_figure(_table(grid, ["none"]), PlotSpec(x="model.mass_scale", metrics=["overshoot"]),
                         axes=list(grid), grid_axes=list(grid))
    assert all(not p.texts for p in _data_axes(fig))


def test_a_mismatch_axis_is_labelled_in_percent():
    grid = {"plant.friction.coulomb": [12.5, 25.0, 37.5], "disturbances.0.value": [80.0, 98.0]}
    plot = PlotSpec(x="plant.friction.coulomb", relative_to=25.0, metrics=["overshoot"])
    fig = summary_figure(_table(grid, ["none"]), plot, axes=list(grid), grid_axes=list(grid))
    panel = _data_axes(fig)[0]
    assert [t.get_text() for t in panel.get_xticklabels()] == ["-50", "+0", "+50"]
    assert panel.get_xlabel() == "mismatch of plant.friction.coulomb [%]"


# --------------------------------------------------------------------------------------------
# Random axes, three axes: points against x


def test_random_or_three_axes_draw_points_and_name_the_axes_not_drawn():
    grid = {"a.x": [1.0, 2.0], "b.y": [1.0, 2.0], "c.z": [1.0, 2.0]}
    fig = summary_figure(_table(grid, ["none", "daw"]), PlotSpec(x="a.x", metrics=["overshoot"]),
                         axes=list(grid), grid_axes=list(grid))
    (panel,) = _data_axes(fig)
    assert all(line.get_linestyle() == "None" for line in panel.lines)
    assert panel.get_xlabel().endswith("b.y, c.z vary too: a point per row, not drawn")
    # two axes of which one is random: not a grid, so points too
    two = {"a.x": [1.0, 2.0], "b.y": [1.0, 2.0]}
    fig = summary_figure(_table(two, ["none"]), PlotSpec(x="a.x", metrics=["overshoot"]),
                         axes=list(two), grid_axes=["a.x"])
    assert not any(p.images for p in fig.axes)
    assert _data_axes(fig)[0].get_xlabel().endswith("b.y varies too: a point per row, not drawn")


# --------------------------------------------------------------------------------------------
# The PNG, the units


def test_plot_summary_writes_a_png_of_the_figure(tmp_path):
    path = tmp_path / "summary.png"
    plot_summary(_table(GRID, ["none", "daw"], failed={(0, "none")}), PLOT, path, axes=list(GRID),
                 grid_axes=list(GRID), units=UNITS, title="t")
    image = np.asarray(Image.open(path).convert("RGB"))
    assert image.shape[0] > 400 and image.shape[1] > 600 and image.std() > 20
    nan_grey = np.all(np.abs(image.astype(int) - round(0.85 * 255)) <= 1, axis=-1)
    assert nan_grey.sum() > 100  # the missing cell's grey is drawn
    assert not list(tmp_path.glob(".*"))  # written atomically: no temporary file left


@pytest.mark.parametrize(("suffix", "magic"), [(".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")])
def test_a_study_figure_is_written_in_the_format_its_suffix_names(tmp_path, suffix, magic):
    plot = PlotSpec(x="plant.friction.coulomb", metrics=["overshoot"])
    sweeps = [(_table({"plant.friction.coulomb": [12.5, 25.0]}, ["none", "daw"]), plot)] * 2
    path = tmp_path / f"study{suffix}"
    plot_study(sweeps, path, units=UNITS)
    data = path.read_bytes()
    assert data.startswith(magic)
    plot_study(sweeps, path, units=UNITS)
    assert path.read_bytes() == data  # no date or random id: the same figure, the same bytes


def test_column_units_come_from_the_outputs_and_the_joints():
    paper = column_units(build(load_scenario(SCENARIOS / "paper_position.yaml")))
    assert paper["overshoot"] == "m" and paper["peak_abs_xc"] == "m s" and paper["J"] == "m^2 s^3"
    assert paper["saturated_fraction"] == ""
    force = column_units(build(load_scenario(SCENARIOS / "paper_force.yaml")))
    assert force["overshoot"] == "N"
    assert not any(math.isnan(len(u)) for u in force.values())


# --------------------------------------------------------------------------------------------
# Diverged rows, and axes in words


def test_a_diverged_row_and_one_past_its_joints_range_are_crosses_on_the_top_edge_never_values():
    from dawr_mj.runners.sweep.plot import DIVERGED_LABEL, PEAK_ERROR

    rows = []
    for x in (5.0, 10.0, 20.0):
        for comp in ("none", "daw", TWIN):
            # none at 5 ran off (an error of 14 rad on a joint of 3.8 rad, its overshoot 0 on the
            # other side); daw at 20 gave up; every other row is fine
            peak = 14.5 if (comp, x) == ("none", 5.0) else 0.2
            status = "diverged" if (comp, x) == ("daw", 20.0) else "ok"
            rows.append({"x": x, "compensator": comp, "status": status, "error": "",
                         "overshoot": 0.0 if peak > 1 else 0.1, PEAK_ERROR: peak})
    table = pa.Table.from_pylist(rows)
    fig = summary_figure(table, PlotSpec(x="x", metrics=["overshoot", PEAK_ERROR]), axes=["x"],
                         units={"overshoot": "rad", PEAK_ERROR: "rad"}, ranges={PEAK_ERROR: 3.77})
    panels = _data_axes(fig)
    assert [p.get_ylabel() for p in panels] == ["overshoot [rad]", "peak error after release [rad]"]
    for panel in panels:
        drawn = {line.get_label(): list(line.get_xdata()) for line in panel.lines
                 if line.get_label() != DIVERGED_LABEL}
        assert drawn["none"] == [10.0, 20.0] and drawn["daw"] == [5.0, 10.0]  # no 0 overshoot at 5
        crosses = [line for line in panel.lines if line.get_label() == DIVERGED_LABEL]
        edge = sorted((line.get_xdata()[0], line.get_ydata()[0]) for line in crosses)
        assert edge == [(5.0, 1.0), (20.0, 1.0)]  # y in axes fraction: the top edge
        assert all(line.get_marker() == "x" and not line.get_clip_on() for line in crosses)
        colours_of = {line.get_xdata()[0]: to_rgb(line.get_color()) for line in crosses}
        assert colours_of[5.0] == pytest.approx(matplotlib_colour(FIXED["none"]))  # in the law's colour
    assert _figure_legend_labels(fig)[-1] == DIVERGED_LABEL
    assert "2 rows diverged: x on the top edge" in panels[-1].get_xlabel()
    # without the joint's range only the row that gave up is a cross; the other is drawn as it measured
    fig = summary_figure(table, PlotSpec(x="x", metrics=["overshoot"]), axes=["x"])
    (panel,) = _data_axes(fig)
    assert [line.get_xdata()[0] for line in panel.lines if line.get_label() == DIVERGED_LABEL] == [20.0]


def test_metric_axes_are_named_in_words_with_units():
    from dawr_mj.runners.sweep.plot import _with_unit, _x_name

    column = "peak_error_after_release.panda_joint6"
    assert _with_unit(column, {column: "rad"}) == "peak error after release, panda_joint6 [rad]"
    assert _with_unit("J", {"J": "m^2 s^3"}) == "J, eq. (12) [m^2 s^3]"
    assert _with_unit("iae", {}) == "integral of |error|"
    assert _x_name(PlotSpec(x="plant.friction.coulomb")) == "plant.friction.coulomb"
    assert _x_name(PlotSpec(x="actuation.bandwidth_hz")) == "actuation.bandwidth hz"
