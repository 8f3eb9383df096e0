"""The layout a recording opens with: the 3D arms above time-series panels that overlay the runs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from dawr_mj.control.outputs import WALL_GROUP
from dawr_mj.io.recording.layout import EVENTS, TIMELINE, RecordingLayout
from dawr_mj.io.recording.signals import window_bar

Eye = tuple[Sequence[float], Sequence[float]]
"""A 3D view's eye position and look target [m]."""

SCENE_AND_PLOTS = (2, 3)
"""Shares of the window's height: the 3D strip above, the plots below."""


LIMIT_MARGIN = 1.3
"""An effort panel's u axis spans +-this x u_max, as the figures' effort panels do: the limits and
the command's overshoot of them both in view."""
PANEL_COLUMNS = 2
"""Panels side by side in an output's tab; a tab of more than four panels takes three columns."""


def build_blueprint(layout: RecordingLayout, *, eye: Eye | None = None) -> rrb.Blueprint:
    """The opening layout.

    Top, in tabs: the 3D scene (a strip as wide as the window, which suits the arms standing side
    by side), framed by `eye` (position, look target) when given, the `info` text and the
    timeline's events. Below, for each joint-position output, one tab of panels in a grid: y vs
    y_d, x_c, u vs sat(u) with the effort limits, and the tabs `e`, `x_aw pos`, `x_aw vel` and `d`.
    For the wall-force output one tab with f_e vs f_d, x_c, each joint's u vs sat(u) and the same
    detail tabs (d of every joint in one panel). A wall adds the contact force. Task-space outputs:
    one tab per output (y vs y_d, x_c, e, x_aw) and a `joints` tab with the contact force, each
    joint's u vs sat(u) and every joint's d. Joint tabs open on `layout.opening`, the joint that
    saturates longest.

    Each panel's title names its signals and their unit. Only the output's panel shows a legend
    (every run and the reference), in its right top corner, away from the push onset; the other
    panels draw the same runs in the same colours. An effort panel's axis spans +-1.3 u_max. The
    side panels (blueprint, selection) start collapsed and the time panel small, so the plots get
    the window; the time panel selects the first disturbance window, and each time-series panel
    marks every window with an amber bar along its bottom (`signals.log_windows`). Rerun 0.41's
    blueprint cannot place the time cursor (its time panel has no such field): the viewer opens
    at the end of the recording; `replay --screenshot T` shows a chosen time.
    """
    runs, p = layout.runs, layout.path

    def bars(entities: list[str]) -> list[str]:  # each panel's disturbance-window bar
        return [f"/{window_bar(e)}" for e in entities] if layout.windows else []

    def titled(name: str, unit: str) -> str:
        return f"{name} [{unit}]" if unit else name

    def series(name: str, entities: list[str], *, legend: bool = False,
               axis: rrb.ScalarAxis | None = None) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            name=name, origin="/", contents=[f"/{e}" for e in entities] + bars(entities), axis_y=axis,
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=legend),
        )

    def effort(joint: str) -> rrb.TimeSeriesView:  # every run's u and sat(u), and the limits
        limit = layout.limit(joint)
        bound = LIMIT_MARGIN * limit
        axis = rrb.ScalarAxis(range=(-bound, bound)) if np.isfinite(limit) else None
        name = titled(f"{joint}: u (pale) vs sat(u), limits +-u_max", layout.effort_unit(joint))
        return series(name, [p(joint, "effort")], axis=axis)

    def disturbance(joints: Sequence[str]) -> rrb.TimeSeriesView:
        unit = layout.effort_unit(joints[0])
        name = f"{joints[0]}: d" if len(joints) == 1 else "d (every joint)"
        return series(titled(name, unit), [p(j, "d") for j in joints])

    def details(output: str, joints: Sequence[str]) -> rrb.Tabs:
        unit = layout.output_unit(output)
        views = [  # the twin has no compensator, so no x_aw series
            series(titled(f"{output}: e", unit), [p(output, "e")]),
            series(titled(f"{output}: x_aw pos", unit), [p(output, "x_aw", "pos")]),
            series(titled(f"{output}: x_aw vel", f"{unit}/s" if unit else ""), [p(output, "x_aw", "vel")]),
        ]
        if joints:
            views.append(disturbance(joints))
        return rrb.Tabs(*views, name=f"{output}: details")

    def contact() -> rrb.TimeSeriesView:
        return series("contact force f_wall [N]", [p(WALL_GROUP, "f_wall")])

    def grid(panels: list, name: str) -> rrb.Grid:
        columns = PANEL_COLUMNS if len(panels) <= 2 * PANEL_COLUMNS else PANEL_COLUMNS + 1
        return rrb.Grid(*panels, grid_columns=columns, name=name)

    tabs = []
    for output in layout.outputs:
        unit = layout.output_unit(output)
        panels: list = [
            # every run's output and the reference
            series(titled(f"{output}: {layout.y_name} vs {layout.yd_name}", unit), [p(output, layout.y_name)],
                   legend=True),
            series(titled(f"{output}: x_c", f"{unit} s" if unit else ""), [p(output, "x_c")]),
        ]
        if layout.outputs_are_joints:
            panels.append(effort(output))
            panels.append(details(output, [output]))
        elif not layout.task_space:
            panels += [effort(j) for j in layout.joints]
            panels.append(details(output, layout.joints))
        else:
            panels.append(details(output, []))
        if layout.has_wall and layout.outputs_are_joints:
            panels.append(contact())
        tabs.append(grid(panels, output))
    if layout.task_space:
        # the joints' saturation once, not under each of the six outputs
        panels = [effort(j) for j in layout.joints] + [disturbance(layout.joints)]
        if layout.has_wall:
            panels.insert(0, contact())
        tabs.append(grid(panels, "joints"))
    opening = layout.outputs.index(layout.opening) if layout.opening in layout.outputs else 0
    plots = tabs[0] if len(tabs) == 1 else rrb.Tabs(*tabs, active_tab=opening)
    scene_contents = []
    for r in runs:
        scene_contents += [f"/{p(r, 'scene')}/**", f"/{p(r, layout.robot)}/**"]
    camera = None
    if eye is not None:
        position, target = eye
        camera = rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital, position=list(position), look_target=list(target), eye_up=[0, 0, 1]
        )
    scene = rrb.Tabs(
        rrb.Spatial3DView(name="arm", origin="/", contents=scene_contents, eye_controls=camera),
        rrb.TextDocumentView(name="info", origin="/info"),
        rrb.TextLogView(name="events", origin=f"/{EVENTS}"),
    )
    window = None
    if layout.windows:  # the time-series panels shade the time panel's selection
        first = layout.windows[0]
        window = rrb.components.AbsoluteTimeRange(
            min=rr.TimeInt(nanos=round(first.start * 1e9)), max=rr.TimeInt(nanos=round(first.end * 1e9))
        )
    return rrb.Blueprint(
        rrb.Vertical(scene, plots, row_shares=list(SCENE_AND_PLOTS)),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused", time_selection=window),
        collapse_panels=False,
    )
