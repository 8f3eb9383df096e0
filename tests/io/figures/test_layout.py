"""Run figures a paper can take: joints in a grid of at most three cells across, the saturating
joints first, `--joints` choosing them, small multiples of u past two compensators, one legend
per figure, and the presets' sizes, formats and identical bytes run after run."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from dawr_mj.errors import ScenarioError
from dawr_mj.io.figures.layout import cells, joint_order, left_out, rows_of
from dawr_mj.io.figures.options import ALL_JOINTS, DEFAULT_JOINT_CAP, PRESETS, FigureOptions, check_joints
from dawr_mj.io.figures.overlay import LIMIT_LABEL, _draw, draw_figures, write_figures
from dawr_mj.sim.trace import RunResult, Trace
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document

LIMIT = 1.0


def _arm(label: str, t: np.ndarray, peaks: list[float], *, outputs: list[str] | None = None) -> Trace:
    """A row of len(peaks) joints: joint i's u swings to peaks[i], so it is held at the limit
    (|u| > 1) the longer the larger its peak. outputs: task-space output names (default: the joints)."""
    joints = [f"j{i + 1}" for i in range(len(peaks))]
    outputs = outputs or joints
    n, nv, m = t.size, len(peaks), len(outputs)
    u = np.sin(t)[:, None] * np.asarray(peaks)[None, :]
    y = np.cos(t)[:, None] * np.ones((1, m))
    return Trace(label=label, saturated=label != "unsaturated", t=t, q=np.zeros((n, nv)),
                 qd=np.zeros((n, nv)), y=y, dy=np.zeros((n, m)), y_d=np.zeros((n, m)), x_c=0.1 * y,
                 x_aw=np.zeros((n, 2, m)), u=u,
                 sat_u=np.clip(u, -LIMIT, LIMIT), f_wall=np.zeros(n), d=np.zeros((n, nv)),
                 output_names=outputs, joint_names=joints, output_units=["rad"] * m, joint_units=["rad"] * nv)


def _result(laws: list[str], peaks: list[float], **kwargs) -> RunResult:
    t = np.linspace(0.0, 2 * np.pi, 60)
    return RunResult(scenario=validate_scenario(paper_document()),
                     traces={law: _arm(law, t, peaks, **kwargs) for law in laws},
                     twin=_arm("unsaturated", t, [0.5] * len(peaks), **kwargs), release_time=None,
                     timestep=t[1] - t[0])


def _cells_drawn(fig) -> list[tuple[str, int, int]]:
    """(title, grid row, grid column) of each cell, from its titled top panel."""
    return [(ax.get_title(), ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start)
            for ax in fig.axes if ax.get_title()]


@pytest.mark.parametrize("joints, row_sizes", [(1, [1]), (2, [2]), (3, [3]), (4, [2, 2]), (5, [3, 2]),
                                               (7, [3, 2, 2])])
def test_joints_are_cells_at_most_three_across_and_no_cell_is_left_empty(joints, row_sizes):
    peaks = [0.5] * joints  # none saturates: joint order
    fig = _draw(_result(["none", "daw"], peaks), [], "none, daw", np.full(joints, LIMIT))
    drawn = _cells_drawn(fig)
    assert [title for title, _, _ in drawn] == [f"j{i + 1}" for i in range(joints)]
    rows = sorted({row for _, row, _ in drawn})
    assert rows == [3 * k for k in range(len(row_sizes))]  # y, x_c, u per cell
    across = fig.axes[0].get_subplotspec().get_gridspec().ncols
    for row, size in zip(rows, row_sizes, strict=True):
        spans = sorted((ax.get_subplotspec().colspan.start, ax.get_subplotspec().colspan.stop)
                       for ax in fig.axes if ax.get_title() and ax.get_subplotspec().rowspan.start == row)
        assert len(spans) == size
        assert [start for start, _ in spans] == [k * across // size for k in range(size)]
        assert spans[-1][1] == across  # the row's cells fill it: a shorter row's are wider
    assert len(fig.axes) == 3 * joints
    assert fig.get_size_inches() == pytest.approx((8.0 * row_sizes[0], 9.0 * len(row_sizes)))
    assert len(fig.legends) == 1 and not any(ax.get_legend() for ax in fig.axes)  # one legend per figure


@pytest.mark.parametrize("preset", ["paper-1col", "paper-2col"])
def test_a_paper_figure_is_at_most_a_page_and_leaves_out_the_joints_that_do_not_fit(preset):
    peaks = [3.0, 2.9, 2.8, 2.7, 2.6, 2.5, 2.4, 2.3, 2.2]  # nine joints, all at the limit, j1 longest
    style = PRESETS[preset]
    figures = draw_figures(_result(["none", "daw"], peaks), effort_limit=np.full(9, LIMIT),
                           options=FigureOptions(preset=preset))
    for fig in figures.values():
        assert fig.get_size_inches()[1] <= style.page_height
        assert len({ax.get_subplotspec().get_gridspec().nrows for ax in fig.axes}) == 1
    drawn = [title for title, _, _ in _cells_drawn(figures["overlay"])]
    fit = {"paper-1col": 6, "paper-2col": 9}[preset]  # 11 panels of 0.8 in: 3 or 2 rows of 3 panels
    assert drawn == [f"j{i + 1}" for i in range(fit)]  # the longest at the limit kept
    heading = figures["overlay"].legends[0].get_title().get_text()
    if fit < 9:
        assert f"not drawn, no room on a {preset} page: j7, 8, 9" in heading
    assert [title for title, _, _ in _cells_drawn(figures["none"])] == drawn  # the overlay's cells


def test_a_joints_list_that_cannot_fit_a_page_is_refused_naming_how_many_fit():
    from dawr_mj.io.figures.layout import check_page

    joints = [f"j{i + 1}" for i in range(7)]
    style = PRESETS["paper-2col"]
    check_page(("j1", "j2", "j3"), joints, joints, 7, style, file="s.yaml")  # 3 x 9 panels: one row
    check_page(None, joints, joints, 7, style, file="s.yaml")  # the default drops what does not fit
    check_page((ALL_JOINTS,), joints, joints, 7, PRESETS["screen"], file="s.yaml")  # a screen has no page
    with pytest.raises(ScenarioError) as err:
        check_page((ALL_JOINTS,), joints, joints, 7, style, file="s.yaml")
    assert str(err.value) == ("s.yaml: field '--joints': got 'all'; at most 3 joints: a paper-2col figure "
                              "of 7 compensators is at most 9.5 in tall (one page); name fewer, or use "
                              "--figure-preset screen")


def test_by_default_only_the_saturating_joints_are_drawn_and_the_heading_names_the_others():
    peaks = [0.5, 0.9, 0.2, 0.5, 0.8, 3.0, 0.1]  # only j6 passes the limit, as in panda_push
    for fig in draw_figures(_result(["none", "daw"], peaks), effort_limit=np.full(7, LIMIT)).values():
        assert [title for title, _, _ in _cells_drawn(fig)] == ["j6"]
        assert fig.legends[0].get_title().get_text().endswith(
            "\nnot drawn, never at the effort limit: j1, 2, 3, 4, 5, 7")


def test_joints_all_draws_every_joint_saturating_first_in_every_figure():
    peaks = [0.5, 0.9, 0.2, 0.5, 0.8, 3.0, 0.1]
    figures = draw_figures(_result(["none", "daw"], peaks), effort_limit=np.full(7, LIMIT),
                           options=FigureOptions(joints=(ALL_JOINTS,)))
    for fig in figures.values():
        assert [title for title, _, _ in _cells_drawn(fig)] == ["j6", "j1", "j2", "j3", "j4", "j5", "j7"]
        assert _cells_drawn(fig)[0][1:] == (0, 0)  # top left
        assert "not drawn" not in fig.legends[0].get_title().get_text()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.sampled_from([0.5, 1.5, 2.5, 4.0]), min_size=1, max_size=12))
def test_joints_are_ordered_by_time_at_the_limit_then_by_joint_order(peaks):
    result = _result(["none", "daw"], peaks)
    held = [np.count_nonzero(np.abs(result.traces["none"].u[:, i]) > LIMIT) for i in range(len(peaks))]
    order = sorted(range(len(peaks)), key=lambda i: (-held[i], i))
    drawn = joint_order(list(result.traces.values()), result.twin.joint_names, None)
    assert drawn == ([i for i in order if held[i]] or order)[:DEFAULT_JOINT_CAP]
    assert joint_order(list(result.traces.values()), result.twin.joint_names, (ALL_JOINTS,)) == order


def test_without_joints_a_figure_shows_the_nine_longest_at_the_limit_and_joints_lifts_the_cap():
    peaks = [1.5] * 11 + [3.0]  # all saturate, j12 the longest
    result = _result(["none"], peaks)
    (shown,) = cells(result.twin, list(result.traces.values()), None)
    assert len(shown) == DEFAULT_JOINT_CAP == 9 and shown[0].title == "j12"
    (chosen,) = cells(result.twin, list(result.traces.values()), result.twin.joint_names)
    assert [cell.title for cell in chosen] == result.twin.joint_names
    (every,) = cells(result.twin, list(result.traces.values()), (ALL_JOINTS,))
    assert len(every) == 12 and every[0].title == "j12"


def test_with_no_joint_at_its_limit_every_joint_is_drawn():
    result = _result(["none"], [0.5, 0.9, 0.2])
    (shown,) = cells(result.twin, list(result.traces.values()), None)
    assert [cell.title for cell in shown] == ["j1", "j2", "j3"]
    assert left_out(result.twin, list(result.traces.values()), None) == []


def test_joints_draws_only_those_in_the_order_given():
    options = FigureOptions(joints=("j3", "j1", "j3"))
    fig = _draw(_result(["none"], [3.0, 0.5, 0.5]), [], "none", np.full(3, LIMIT), options)
    assert [title for title, _, _ in _cells_drawn(fig)] == ["j3", "j1"]
    assert {ax.get_label() for ax in fig.axes} == {"y.2", "x_c.2", "u.2", "y.0", "x_c.0", "u.0"}


def test_an_unknown_joint_names_the_option_the_value_and_the_robots_joints():
    check_joints(None, ["a", "b"], file="s.yaml")
    check_joints(("b",), ["a", "b"], file="s.yaml")
    check_joints((ALL_JOINTS,), ["a", "b"], file="s.yaml")
    with pytest.raises(ScenarioError) as caught:
        check_joints(("panda_joint6", "panda_jiont2"), ["panda_joint2", "panda_joint6"], file="s.yaml")
    assert str(caught.value) == ("s.yaml: field '--joints': got 'panda_jiont2'; one of the robot's joints: "
                                 "panda_joint2, panda_joint6, or all alone (did you mean 'panda_joint2'?)")
    with pytest.raises(ScenarioError, match="got 'all'"):
        check_joints((ALL_JOINTS, "a"), ["a", "b"], file="s.yaml")


def test_task_space_outputs_come_first_then_each_joints_effort_saturating_first():
    result = _result(["none"], [1.5, 2.0, 0.5], outputs=["f_e", "t1"])
    groups = cells(result.twin, list(result.traces.values()), None)
    assert [[(c.title, c.output, c.actuator) for c in group] for group in groups] == [
        [("f_e", 0, None), ("t1", 1, None)],
        [("j2 effort", None, 1), ("j1 effort", None, 0)],  # j3 never reaches its limit
    ]
    assert [len(row) for row in rows_of(groups, 2)] == [2, 2]  # outputs never share a row with efforts
    assert [len(row) for row in rows_of(cells(result.twin, list(result.traces.values()), (ALL_JOINTS,)), 2)] \
        == [2, 2, 1]


def _effort_axes(fig):
    return [ax for ax in fig.axes if ax.get_label().startswith("u.")]


@pytest.mark.parametrize("laws", [["none"], ["none", "daw"], ["none", "daw", "clamp"],
                                  ["none", "daw", "conditional", "backcalc", "clamp"]])
def test_past_two_laws_the_overlay_draws_u_one_small_panel_per_law_on_one_scale(laws):
    figures = draw_figures(_result(laws, [3.0, 2.0]), effort_limit=np.full(2, LIMIT))
    efforts = _effort_axes(figures["overlay"])
    per_cell = len(laws) if len(laws) > 2 else 1
    assert len(efforts) == 2 * per_cell
    for joint in ("u.0", "u.1"):
        panels = [ax for ax in efforts if ax.get_label() == joint]
        assert len({ax.get_ylim() for ax in panels}) == 1  # shared y-limits
        for ax in panels:
            limits = sorted(line.get_ydata()[0] for line in ax.get_lines() if line.get_label() == LIMIT_LABEL)
            assert limits == [-LIMIT, LIMIT]  # each small panel keeps the limit lines
        if per_cell > 1:
            assert [ax.get_ylabel().split("\n")[0] for ax in panels] == laws
    for law in laws:  # a law's own figure: one effort panel per joint, the overlay's scale
        own = _effort_axes(figures[law])
        assert len(own) == 2
        assert own[0].get_ylim() == next(ax for ax in efforts if ax.get_label() == "u.0").get_ylim()


def _write(tmp_path, options, name="a"):
    return write_figures(_result(["none", "daw"], [3.0, 2.0]), tmp_path / name,
                         effort_limit=np.full(2, LIMIT), options=options)


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_each_format_writes_a_valid_file_with_the_same_bytes_every_time(tmp_path, fmt):
    options = FigureOptions(fmt=fmt, preset="paper-2col")
    first, second = _write(tmp_path, options, "a"), _write(tmp_path, options, "b")
    assert [p.name for p in first] == [f"overlay.{fmt}", f"none.{fmt}", f"daw.{fmt}"]
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]
    data = first[0].read_bytes()
    if fmt == "pdf":
        assert data.startswith(b"%PDF-") and b"CreationDate" not in data
    elif fmt == "svg":
        root = ElementTree.fromstring(data)
        assert root.tag == "{http://www.w3.org/2000/svg}svg" and root.get("width") == "515.52pt"  # 7.16 in
        assert b"<dc:date>" not in data
    else:
        assert Image.open(io.BytesIO(data)).size[0] == 2148  # 7.16 in at 300 dpi


@pytest.mark.slow
@pytest.mark.parametrize("preset, width, dpi", [("screen", 8.0, 100), ("paper-1col", 3.5, 300),
                                                ("paper-2col", 7.16, 300)])
def test_a_presets_png_has_its_width_in_inches_and_its_dpi(tmp_path, preset, width, dpi):
    overlay = _write(tmp_path, FigureOptions(preset=preset))[0]
    image = Image.open(overlay)
    assert image.info["dpi"] == pytest.approx((dpi, dpi), abs=0.01)
    # one column of two joints on paper (a fixed width), two columns of 8 in on a screen
    assert image.size[0] == round(width * dpi * (2 if preset == "screen" else 1))


def test_paper_text_stays_readable_when_printed():
    for name in ("paper-1col", "paper-2col"):
        fig = _draw(_result(["none", "daw"], [3.0, 2.0]), [], "none, daw", None, FigureOptions(preset=name))
        texts = [ax.yaxis.label for ax in fig.axes] + [t for ax in fig.axes for t in ax.get_yticklabels()]
        texts += list(fig.legends[0].get_texts())
        assert min(text.get_fontsize() for text in texts) >= 7
        assert fig.get_size_inches()[0] == PRESETS[name].width
