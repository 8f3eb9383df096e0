"""The layout a recording opens with: the 3D arms beside time-series panels that overlay the runs."""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from dawr_mj.control.outputs import WALL_GROUP
from dawr_mj.io.recording.layout import EVENTS, TIMELINE, RecordingLayout

Eye = tuple[Sequence[float], Sequence[float]]
"""A 3D view's eye position and look target [m]."""


def build_blueprint(layout: RecordingLayout, *, eye: Eye | None = None) -> rrb.Blueprint:
    """The opening layout.

    Left: the 3D scene, framed by `eye` (position, look target) when given, above tabs with the
    `info` text and the timeline's events. Right, for each joint-position output, one tab: y vs
    y_d, x_c, u vs sat(u) with the effort limits, and the tabs `e`, `x_aw pos`, `x_aw vel` and `d`.
    For the wall-force output one tab with f_e vs f_d, x_c, each joint's u vs sat(u) and the same
    detail tabs (d of every joint in one panel). A wall adds the contact force. Task-space outputs:
    one tab per output (y vs y_d, x_c, e, x_aw) and a `joints` tab with the contact force, each
    joint's u vs sat(u) and every joint's d. Joint tabs open on `layout.opening`, the joint that
    saturates longest.
    """
    runs, p = layout.runs, layout.path

    def series(name: str, entities: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            name=name, origin="/", contents=[f"/{e}" for e in entities], plot_legend=rrb.Corner2D.LeftTop
        )

    def effort(joint: str) -> rrb.TimeSeriesView:  # every run's u and sat(u), and the limits
        return series(f"{joint}: u vs sat(u)", [p(joint, "effort")])

    def disturbance(joints: Sequence[str]) -> rrb.TimeSeriesView:
        name = f"{joints[0]}: d" if len(joints) == 1 else "d (every joint)"
        return series(name, [p(j, "d") for j in joints])

    def details(output: str, joints: Sequence[str]) -> rrb.Tabs:
        views = [  # the twin has no compensator, so no x_aw series
            series(f"{output}: e", [p(output, "e")]),
            series(f"{output}: x_aw pos", [p(output, "x_aw", "pos")]),
            series(f"{output}: x_aw vel", [p(output, "x_aw", "vel")]),
        ]
        if joints:
            views.append(disturbance(joints))
        return rrb.Tabs(*views, name=f"{output}: details")

    def contact() -> rrb.TimeSeriesView:
        return series("contact force f_wall", [p(WALL_GROUP, "f_wall")])

    tabs = []
    for output in layout.outputs:
        panels: list = [
            # every run's output and the reference
            series(f"{output}: {layout.y_name} vs {layout.yd_name}", [p(output, layout.y_name)]),
            series(f"{output}: x_c", [p(output, "x_c")]),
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
        tabs.append(rrb.Vertical(*panels, name=output))
    if layout.task_space:
        # the joints' saturation once, not under each of the six outputs
        panels = [effort(j) for j in layout.joints] + [disturbance(layout.joints)]
        if layout.has_wall:
            panels.insert(0, contact())
        tabs.append(rrb.Vertical(*panels, name="joints"))
    opening = layout.outputs.index(layout.opening) if layout.opening in layout.outputs else 0
    right = tabs[0] if len(tabs) == 1 else rrb.Tabs(*tabs, active_tab=opening)
    scene_contents = []
    for r in runs:
        scene_contents += [f"/{p(r, 'scene')}/**", f"/{p(r, layout.robot)}/**"]
    camera = None
    if eye is not None:
        position, target = eye
        camera = rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital, position=list(position), look_target=list(target), eye_up=[0, 0, 1]
        )
    left = rrb.Vertical(
        rrb.Spatial3DView(name="arm", origin="/", contents=scene_contents, eye_controls=camera),
        rrb.Tabs(
            rrb.TextDocumentView(name="info", origin="/info"),
            rrb.TextLogView(name="events", origin=f"/{EVENTS}"),
        ),
        row_shares=[3, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[1, 1]),
        rrb.TimePanel(timeline=TIMELINE),
        collapse_panels=False,
    )
