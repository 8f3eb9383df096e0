"""The recording's `info` panel: what ran, its metrics, which run diverged, how to read the views."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dawr_mj.io.recording.layout import RecordingLayout
from dawr_mj.io.recording.scene import SceneGeometry
from dawr_mj.io.terminal_table import outcome_table
from dawr_mj.sim.trace import Trace

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome


def info_markdown(
    outcome: ScenarioOutcome,
    layout: RecordingLayout,
    scene: SceneGeometry,
    traces: dict[str, Trace],
    *,
    tolerance: float,
) -> str:
    """The `info` text, as markdown."""
    scenario = outcome.experiment.scenario
    h = outcome.result.timestep
    lines = [
        f"# {scenario.name}",
        "",
        scenario.description,
        "",
        f"Time step {h:g} s; the 3D scene is sampled every {scene.stride * h:g} s.",
    ]
    if tolerance > 0:
        lines.append(
            f"Time series are thinned for the viewer: the drawn line is within {tolerance:g} of each "
            "series' range of every sample; `traces.parquet` in the run folder has every sample."
        )
    lines += ["", "```", outcome_table(outcome), "```", ""]
    lines.append("Runs in the 3D view, side by side along +y: " + ", ".join(layout.runs) + ".")
    lines.append(_entity_paths(layout))
    if layout.windows:
        shown = "; ".join(f"{w.label} on [{w.start:g}, {w.end:g}) s" for w in layout.windows)
        lines.append(f"Disturbances (also in `events`; the amber bar along each panel's bottom): {shown}.")
    if layout.limited_joints:
        lines.append("Effort limits are the grey lines of the u vs sat(u) panels; in the 3D view a magenta "
                     "sphere marks a joint while its actuator is at the limit.")
    if scene.pushes:
        lines.append(f"Push arrows (amber, while the push acts) end on the point pushed: "
                     f"{scene.push_scale * 1000:.3g} mm per N.")
    if scene.force_scale > 0:
        lines.append(f"Contact-force arrows: {scene.force_scale * 1000:.3g} mm per N.")
    meshes = outcome.experiment.meshes or ()
    missing = [m for m in meshes if m.path is None and not m.skipped]
    if missing:
        shown = ", ".join(f"`{m.uri}` (link {m.link})" for m in missing)
        lines.append(f"Meshes not found, left out of the 3D view: {shown}.")
    skipped = [m for m in meshes if m.skipped]
    if skipped:
        shown = ", ".join(f"`{m.uri}` (link {m.link})" for m in skipped)
        lines.append(f"Not mesh files or out of their package folder, left out of the 3D view: {shown}.")
    for run in layout.runs:
        trace = traces[run]
        if trace.status != "ok":
            when = f"{trace.diverged_at:.6g} s"
            lines.append(f"\n**{run} {trace.status} at t = {when}**: {trace.reason}; its data ends there.")
    return "\n".join(lines) + "\n"


def _entity_paths(layout: RecordingLayout) -> str:
    """Where this recording's signals are: one entity per panel, one series per run."""
    joint, output = layout.joints[0], layout.outputs[0]
    y = layout.path(output, layout.y_name)
    paths = [
        f"`JOINT/q`, `JOINT/d` (e.g. `{layout.path(joint, 'q')}`): a series per run",
        "`JOINT/effort`: `RUN u`, `RUN sat(u)` and the `effort limit`",
        f"`{y}`: every run's {layout.y_name} and the `reference` {layout.yd_name}",
        f"`{layout.path(output, 'e')}`, `{layout.path(output, 'x_c')}`, "
        f"`{layout.path(output, 'x_aw', 'pos')}`, `{layout.path(output, 'x_aw', 'vel')}`",
    ]
    if layout.has_wall:
        paths.append("`wall/f_wall`")
    paths.append("`PANEL/disturbance` (the window's bar under each of those)")
    paths.append("`RUN/scene/joints` (every joint's motion), `RUN/scene/end_effector`, `RUN/scene/push`, "
                 "`RUN/scene/saturated`, `events`")
    return "Entities (the viewer's panels draw one each): " + "; ".join(paths) + "."
