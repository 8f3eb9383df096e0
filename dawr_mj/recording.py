"""Rerun recordings of a finished scenario, for replay in the rerun viewer.

`write_recording(outcome, path)` writes one `.rrd` file holding every compensator's saturated run
and the unsaturated twin, a 3D scene per run (the URDF arm driven by the run's joint values, the
wall, the end-effector path and the contact force) and a blueprint, embedded in the file, that
opens the 3D view beside time-series panels overlaying the runs.

Every time-varying value is on the timeline `sim_time` (a duration: the simulation time t_k of
sample k, rounded to whole nanoseconds). Entity paths, with RUN a compensator (`none`, `daw`, ...)
or `unsaturated` (the twin), JOINT a joint of the URDF and OUTPUT a controlled output:

    RUN/JOINT/q            joint position q [m or rad]
    RUN/JOINT/u            commanded force u of eq. (9) [N or N m]
    RUN/JOINT/sat_u        applied force sat(u) [N or N m]
    RUN/JOINT/d            disturbance force d [N or N m]
    RUN/OUTPUT/q_d         reference of a joint-position output (OUTPUT = JOINT); or
    RUN/wall/f_e, f_d      the wall-force output and its reference [N] (force control, sec. 5.2)
    RUN/OUTPUT/y, y_d      a task-space output and its reference (OUTPUT = f_e [N], t1, t2, n,
                           x, y, z [m], rx, ry, rz; dawr_mj.task_space)
    RUN/OUTPUT/e           tracking error y - y_d
    RUN/OUTPUT/x_c         controller state x_c (the PID's integral of e + x_aw,pos, eq. 8)
    RUN/OUTPUT/x_aw/pos    compensator state, position part (eq. 18)
    RUN/OUTPUT/x_aw/vel    compensator state, velocity part
    RUN/wall/f_wall        normal force the wall exerts on the robot [N] (scenarios with a wall)

    RUN/ROBOT/...          the URDF's visual geometry, as rerun's URDF loader logs it (ROBOT is
                           the URDF's robot name; a mesh that cannot be found is left out);
                           its frames are named RUN/LINK
    RUN/scene              the run's place in the 3D view (runs stand side by side along y);
                           RUN/scene/mount hangs the URDF's root link there, and
                           RUN/scene/urdf_transforms holds the URDF's fixed joint transforms
    RUN/scene/joints/JOINT joint transform over time (from the run's q)
    RUN/scene/end_effector the end-effector point over time
    RUN/scene/path         the end effector's whole path
    RUN/scene/name         the run's name, under its robot
    RUN/scene/wall         the wall plane (point and normal of the scenario)
    RUN/scene/contact_force  the wall's force on the robot, an arrow at the contact point
    info                   the scenario, the metrics table and the run order, as markdown

So for the paper's slider, `daw/slider/x_c` is DAW's integrator state and `unsaturated/slider/q`
the twin's position. Time series are sent whole, sample for sample, so they equal the trace's
arrays (float64). The 3D scene is sampled every `view_period` [s] (5 ms by default, or every
step if steps are longer): the viewer shows the latest sample at the time cursor, and the forward
kinematics behind it stay cheap beside the simulation.
Contact-force arrows are scaled so that the largest contact force of the recording is drawn half
as long as the scene is large; `info` states the scale.
"""

from __future__ import annotations

import re
import tempfile
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import rerun as rr
import rerun.blueprint as rrb
from rerun.urdf import UrdfTree

from dawr_mj.artifacts import replacing
from dawr_mj.conventions import TWIN
from dawr_mj.loop import simulate
from dawr_mj.meshes import MeshFile, mesh_files, resolve_uri
from dawr_mj.outputs import WALL_GROUP
from dawr_mj.palette import REFERENCE_ON_DARK, colours
from dawr_mj.plant import WallContact, quat_z_to
from dawr_mj.table import outcome_table
from dawr_mj.trace import Trace

if TYPE_CHECKING:
    from dawr_mj.outcome import ScenarioOutcome

TIMELINE = "sim_time"
RECORDING_FILE = "recording.rrd"
APPLICATION_ID = "dawr_mj"
VIEW_PERIOD = 5e-3  # [s] between 3D samples: 200 per simulated second, smooth even in slow motion
SIZING_SAMPLES = 25  # configurations per run that size the 3D scene


# The joint types whose value moves the child link; fixed joints stay as the URDF loader logs them.
_MOVING_JOINTS = ("revolute", "continuous", "prismatic")
_TOOL_NAME = re.compile(r"(^|_)(tcp|tool\d*|ee|ee_link|end_effector|flange)($|_)", re.IGNORECASE)


@dataclass(frozen=True)
class RecordingLayout:
    """Which entity holds what, for one outcome: shared by the logging and by the blueprint.

    `outputs` are the controlled outputs as entity groups (the joint names for joint-position
    control, `wall` for the wall-force output); `y_name`, `yd_name` the leaves of the output and
    its reference (`q`/`q_d` or `f_e`/`f_d`); `robot` the URDF's robot name, under which rerun's
    URDF loader logs the geometry.
    """

    runs: tuple[str, ...]
    joints: tuple[str, ...]
    outputs: tuple[str, ...]
    y_name: str
    yd_name: str
    has_wall: bool
    robot: str
    opening: str | None = None
    """The output tab the blueprint opens on: the joint that saturates longest (None: the first)."""

    @classmethod
    def of(cls, outcome: ScenarioOutcome) -> RecordingLayout:
        exp = outcome.experiment
        joints = tuple(exp.model.joint_names)
        outputs, y_name, yd_name = exp.output.recording_groups(list(joints))
        return cls(
            runs=(*outcome.result.traces, TWIN),
            joints=joints,
            outputs=outputs,
            y_name=y_name,
            yd_name=yd_name,
            has_wall=exp.plant.wall is not None,
            robot=ElementTree.parse(exp.plant.urdf).getroot().get("name", "robot"),
            opening=_most_saturated(outcome.result.traces, outputs) if outputs == joints else None,
        )

    @property
    def outputs_are_joints(self) -> bool:
        return self.outputs == self.joints

    @property
    def task_space(self) -> bool:
        """Several outputs that are not joints (dawr_mj.task_space): the joints get a tab of their own."""
        return not self.outputs_are_joints and len(self.outputs) > 1

    def path(self, *parts: str) -> str:
        """`RUN/GROUP/LEAF` with each part escaped (joint names may hold any character)."""
        return "/".join(rr.escape_entity_path_part(p) for p in parts)

    def color(self, run: str) -> tuple[int, int, int]:
        """The run's colour (`dawr_mj.palette`: the same as in the figures and sweep plots)."""
        return colours(self.runs)[run]


def write_recording(outcome: ScenarioOutcome, path: Path, *, view_period: float = VIEW_PERIOD) -> Path:
    """Write `outcome` as a rerun recording with its blueprint to `path`, atomically.

    Rerun streams to the file as data is logged, so it writes to a temporary file beside `path`
    and renames it when the stream is closed: a crash never leaves half a recording.
    """
    path = Path(path)
    layout = RecordingLayout.of(outcome)
    # An explicit stream with its own id: never the global recording, and two recordings written
    # by one process stay two recordings.
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    with replacing(path) as tmp:
        try:
            rec.save(tmp)
            # Active, not only default: the viewer keeps one blueprint per application, and a layout
            # left from another robot's recording would name entities this one does not have.
            rec.send_blueprint(build_blueprint(layout), make_active=True, make_default=True)
            rec.send_recording_name(outcome.experiment.scenario.name)
            log_outcome(rec, outcome, layout, view_period=view_period)
            rec.flush()
        finally:
            rec.disconnect()  # closes the file and writes its footer (or releases it on failure)
    return path


def log_outcome(
    rec: rr.RecordingStream,
    outcome: ScenarioOutcome,
    layout: RecordingLayout,
    *,
    view_period: float = VIEW_PERIOD,
) -> None:
    """Log every run's signals and 3D scene to `rec` (see the module docstring for the paths)."""
    result = outcome.result
    traces = {**result.traces, TWIN: result.twin}
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # URDFs are z-up
    for run in layout.runs:
        _log_signals(rec, layout, run, traces[run])
    scene = _SceneGeometry.of(outcome, traces, view_period=view_period)
    with _viewer_urdf(scene.urdf, outcome.experiment.meshes) as urdf:
        for i, run in enumerate(layout.runs):
            offset = scene.offset(i, len(layout.runs))
            _log_scene(rec, layout, run, traces[run], scene, offset=offset, urdf=urdf)
    info = _info_markdown(outcome, layout, scene, traces)
    rec.log("info", rr.TextDocument(info, media_type="text/markdown"), static=True)


def _sim_time(t: np.ndarray) -> rr.TimeColumn:
    """The `sim_time` column for sample times t [s], rounded to whole nanoseconds.

    Rerun stores durations in integer nanoseconds and truncates float seconds (1.025 s would
    become 1.024999999 s), so the rounding is done here, once, the same way for every entity.
    """
    return rr.TimeColumn(TIMELINE, duration=np.round(np.asarray(t) * 1e9).astype("timedelta64[ns]"))


def _log_signals(rec: rr.RecordingStream, layout: RecordingLayout, run: str, trace: Trace) -> None:
    """One run's time series, each sent whole with its line style (colour per run) logged once."""
    times = [_sim_time(trace.t)]
    color = layout.color(run)

    def send(parts: tuple[str, ...], values: np.ndarray, name: str, *, rgb=color, width: float = 1.5) -> None:
        entity = layout.path(run, *parts)
        columns = rr.Scalars.columns(scalars=np.asarray(values, dtype=float))
        rec.send_columns(entity, indexes=times, columns=columns)
        # zoomed out, rerun would average a chattering u into a line the PNGs never show: keep
        # each pixel column's min and max, as the figures' envelopes do
        style = rr.SeriesLines(colors=[rgb], names=[name], widths=[width], aggregation_policy="minmax")
        rec.log(entity, style, static=True)

    light = tuple(int(c + (255 - c) * 0.55) for c in color)  # u drawn paler than sat(u)
    for j, joint in enumerate(layout.joints):
        send((joint, "q"), trace.q[:, j], run)
        send((joint, "u"), trace.u[:, j], f"{run} u", rgb=light, width=1.0)
        send((joint, "sat_u"), trace.sat_u[:, j], f"{run} sat(u)", width=2.0)
        send((joint, "d"), trace.d[:, j], run)
    for i, group in enumerate(layout.outputs):
        if not layout.outputs_are_joints:
            send((group, layout.y_name), trace.y[:, i], run)
        send((group, layout.yd_name), trace.y_d[:, i], "reference", rgb=REFERENCE_ON_DARK, width=1.0)
        send((group, "e"), trace.e[:, i], run)
        send((group, "x_c"), trace.x_c[:, i], run)
        send((group, "x_aw", "pos"), trace.x_aw[:, 0, i], run)
        send((group, "x_aw", "vel"), trace.x_aw[:, 1, i], run)
    if layout.has_wall:
        send((WALL_GROUP, "f_wall"), trace.f_wall, run)
    if trace.measured is not None:  # imperfect sensing: what the controller read, beside the truth
        q_measured, qd_measured, f_measured = trace.measured
        for j, joint in enumerate(layout.joints):
            send((joint, "q_measured"), q_measured[:, j], f"{run} measured", rgb=light, width=1.0)
            send((joint, "qd_measured"), qd_measured[:, j], f"{run} measured", rgb=light, width=1.0)
        if layout.has_wall:
            send((WALL_GROUP, "f_wall_measured"), f_measured, f"{run} measured", rgb=light, width=1.0)


@dataclass(frozen=True)
class _SceneGeometry:
    """What the 3D scenes of all runs share: the URDF, the end-effector point, sizes and scales.

    `ee_frame` and `ee_point` name the end effector: the wall's contact sphere centre when the
    scenario has a wall, else the origin of `end_effector_frame`'s choice.
    """

    urdf: Path
    model: pin.Model
    ee_frame: int
    ee_point: np.ndarray
    stride: int
    size: float
    spacing: float
    force_scale: float  # [m/N]
    wall: WallContact | None

    @classmethod
    def of(cls, outcome: ScenarioOutcome, traces: dict[str, Trace], *, view_period: float) -> _SceneGeometry:
        exp = outcome.experiment
        model = exp.model.model
        wall = exp.plant.wall
        if wall is not None:
            ee_frame, ee_point = model.getFrameId(wall.body), np.asarray(wall.sphere_center, dtype=float)
        else:
            ee_frame, ee_point = end_effector_frame(model), np.zeros(3)
        stride = max(1, int(round(view_period / exp.timestep)))
        # Size the scene from where the frames go, over a few configurations spread over each run.
        data = model.createData()
        points = [np.zeros(3)]
        for trace in traces.values():
            picks = np.linspace(0, len(trace.q) - 1, min(SIZING_SAMPLES, len(trace.q))).astype(int)
            for q in trace.q[picks]:
                pin.framesForwardKinematics(model, data, q)
                points.extend(f.translation for f in data.oMf)
        points = np.array(points)
        extent = points.max(axis=0) - points.min(axis=0)
        size = max(float(np.linalg.norm(extent)), 0.2)
        f_max = max((float(np.abs(t.f_wall).max()) for t in traces.values() if len(t.f_wall)), default=0.0)
        return cls(
            urdf=exp.plant.urdf,
            model=model,
            ee_frame=ee_frame,
            ee_point=ee_point,
            stride=stride,
            size=size,
            spacing=float(extent[1]) + size,  # the arm's sideways sweep, then a gap of its size
            force_scale=0.5 * size / f_max if f_max > 0 else 0.0,
            wall=wall,
        )

    def offset(self, index: int, count: int) -> list[float]:
        """Where run `index` of `count` stands: side by side along y, centred on the origin."""
        return [0.0, (index - (count - 1) / 2) * self.spacing, 0.0]

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """End-effector point in the robot's base frame for each row of q: (n, 3) [m]."""
        data = self.model.createData()
        out = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            pin.forwardKinematics(self.model, data, qk)
            placement = pin.updateFramePlacement(self.model, data, self.ee_frame)
            out[k] = placement.translation + placement.rotation @ self.ee_point
        return out


def _log_scene(
    rec: rr.RecordingStream,
    layout: RecordingLayout,
    run: str,
    trace: Trace,
    scene: _SceneGeometry,
    *,
    offset,
    urdf: Path,
) -> None:
    """The URDF arm of one run (`urdf`: its copy for the viewer, `_viewer_urdf`), its joint
    motion, end-effector path, wall and contact force."""
    base = layout.path(run, "scene")
    tree = UrdfTree.from_file_path(
        urdf, entity_path_prefix=run, frame_prefix=f"{run}/",
        static_transform_entity_path=f"{base}/urdf_transforms",
    )
    rec.send_chunks(tree.stream())
    # The run's implicit frame tf#/RUN/scene carries the offset; the URDF's root link hangs off it,
    # so everything logged under RUN/scene is in the robot's base frame.
    rec.log(base, rr.Transform3D(translation=offset), static=True)
    rec.log(
        f"{base}/mount",
        rr.Transform3D(parent_frame=f"tf#/{base}", child_frame=f"{run}/{tree.root_link().name}"),
        static=True,
    )
    rec.log(
        f"{base}/name",
        rr.Points3D([[0.0, 0.0, -0.1 * scene.size]], radii=[0.0], labels=[run], colors=[layout.color(run)]),
        static=True,
    )

    sample = slice(None, None, scene.stride)
    times = [_sim_time(trace.t[sample])]
    q = trace.q[sample]
    if len(q) == 0:
        return
    names = list(trace.joint_names)
    for joint in tree.joints():
        if joint.joint_type not in _MOVING_JOINTS:
            continue
        if joint.name in names:
            values = q[:, names.index(joint.name)]
        elif joint.mimic is not None and joint.mimic.joint in names:
            # Pinocchio may drop a mimic joint from the model; its URDF rule still places the link
            values = joint.mimic.multiplier * q[:, names.index(joint.mimic.joint)] + joint.mimic.offset
        else:
            continue  # not simulated: the URDF loader's static transform (value 0) stays
        columns = joint.compute_transform_columns(values.tolist(), clamp=False)
        entity = f"{base}/joints/{rr.escape_entity_path_part(joint.name)}"
        rec.send_columns(entity, indexes=times, columns=columns)

    color = layout.color(run)
    ee = scene.end_effector(q)
    rec.send_columns(f"{base}/end_effector", indexes=times, columns=rr.Points3D.columns(positions=ee))
    marker = rr.Points3D.from_fields(colors=[color], radii=[0.01 * scene.size])
    rec.log(f"{base}/end_effector", marker, static=True)
    rec.log(f"{base}/path", rr.LineStrips3D([ee], colors=[color], radii=[0.002 * scene.size]), static=True)

    wall = scene.wall
    if wall is None:
        return
    w, x, y, z = quat_z_to(wall.normal)
    thickness = 0.005 * scene.size
    rec.log(
        f"{base}/wall",
        rr.Boxes3D(
            centers=[np.asarray(wall.point) - wall.normal * thickness],
            half_sizes=[[0.3 * scene.size, 0.3 * scene.size, thickness]],
            quaternions=[rr.Quaternion(xyzw=[x, y, z, w])],
            colors=[(150, 150, 170, 120)],
            fill_mode="solid",
        ),
        static=True,
    )
    # The arrow starts where the contact sphere meets the wall and shows the force on the robot.
    contact = ee - wall.sphere_radius * wall.normal
    vectors = trace.f_wall[sample, None] * scene.force_scale * wall.normal[None, :]
    rec.send_columns(
        f"{base}/contact_force", indexes=times,
        columns=rr.Arrows3D.columns(origins=contact, vectors=vectors),
    )
    rec.log(f"{base}/contact_force", rr.Arrows3D.from_fields(colors=[color]), static=True)


def end_effector_frame(model: pin.Model) -> int:
    """The Pinocchio body frame that stands for the end effector when the scenario names none.

    A body frame named like a tool point (`tcp`, `tool0`, `ee_link`, `end_effector`, `flange`, as
    arm URDFs name it) if there is one, else the deepest body frame; among several, the one on
    the deepest joint, then the last. Depth is the parent joint's index, which grows along each
    chain (Pinocchio numbers joints parents first).
    """
    bodies = [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    named = [i for i in bodies if _TOOL_NAME.search(model.frames[i].name)]
    return max(named or bodies, key=lambda i: (model.frames[i].parentJoint, i))


@contextmanager
def _viewer_urdf(urdf: Path, meshes: Sequence[MeshFile] | None) -> Iterator[Path]:
    """A copy of `urdf` for rerun's URDF loader, in a temporary folder while inside the block.

    Each mesh is named by the absolute path `dawr_mj.meshes` resolved it to (`meshes`, else
    resolved here): the loader finds `package://` folders only through ROS_PACKAGE_PATH and would
    miss the layouts other projects ship (a package folder beside or below the URDF,
    `robot.mesh_dirs`). A visual whose mesh is missing is left out (its link keeps its frame; the
    build has warned about it), and so are the collision shapes, which repeat the visual ones and
    would double the file for mesh arms.
    """
    urdf = Path(urdf)
    if meshes is None:
        meshes = mesh_files(urdf)
    found = {(m.link, m.uri): m.path for m in meshes}
    root = ElementTree.parse(urdf).getroot()
    for link in root.iter("link"):
        name = link.get("name", "")
        for collision in link.findall("collision"):
            link.remove(collision)
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            path = found.get((name, mesh.get("filename", "")))
            if path is None:
                link.remove(visual)
            else:
                mesh.set("filename", str(path))
    for texture in root.iter("texture"):  # material textures, named like meshes
        path = resolve_uri(texture.get("filename", ""), urdf)
        if path is not None:
            texture.set("filename", str(path))
    with tempfile.TemporaryDirectory(prefix="dawr_mj_urdf_") as folder:
        copy = Path(folder) / urdf.name
        ElementTree.ElementTree(root).write(copy, encoding="utf-8", xml_declaration=True)
        yield copy


def _most_saturated(traces: dict[str, Trace], joints: tuple[str, ...]) -> str | None:
    """The joint whose actuator the saturated rows hold at the limit longest (u != sat(u)), or None
    if none saturates: a 7-joint recording should open where the windup is, not on joint 1."""
    clamped = np.zeros(len(joints))
    for trace in traces.values():
        clamped += np.count_nonzero(trace.u[:, : len(joints)] != trace.sat_u[:, : len(joints)], axis=0)
    return joints[int(np.argmax(clamped))] if clamped.any() else None


def build_blueprint(layout: RecordingLayout) -> rrb.Blueprint:
    """The opening layout: the 3D scene (and `info`) beside time series that overlay the runs.

    One tab per joint-position output (q vs q_d, x_c, u vs sat(u)); for the wall-force output one
    tab with f_e vs f_d, x_c and each joint's u vs sat(u). A wall adds the contact force.
    Task-space outputs: one tab per output (y vs y_d, x_c) and a `joints` tab with the contact
    force and each joint's u vs sat(u). Joint tabs open on `layout.opening`, the joint that
    saturates longest.
    """
    runs, p = layout.runs, layout.path

    def series(name: str, entities: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            name=name, origin="/", contents=[f"/{e}" for e in entities], plot_legend=rrb.Corner2D.LeftTop
        )

    def effort(joint: str) -> rrb.TimeSeriesView:
        return series(f"{joint}: u vs sat(u)", [p(r, joint, leaf) for r in runs for leaf in ("u", "sat_u")])

    tabs = []
    for output in layout.outputs:
        panels = [
            series(
                f"{output}: {layout.y_name} vs {layout.yd_name}",
                [p(r, output, layout.y_name) for r in runs]
                + [p(TWIN, output, layout.yd_name)],
            ),
            series(f"{output}: x_c", [p(r, output, "x_c") for r in runs]),
        ]
        if layout.outputs_are_joints:
            panels.append(effort(output))
        elif not layout.task_space:
            panels += [effort(j) for j in layout.joints]
        if layout.has_wall and layout.outputs_are_joints:
            panels.append(series("contact force f_wall", [p(r, WALL_GROUP, "f_wall") for r in runs]))
        tabs.append(rrb.Vertical(*panels, name=output))
    if layout.task_space:
        # the joints' saturation once, not under each of the six outputs
        panels = [effort(j) for j in layout.joints]
        if layout.has_wall:
            panels.insert(0, series("contact force f_wall", [p(r, WALL_GROUP, "f_wall") for r in runs]))
        tabs.append(rrb.Vertical(*panels, name="joints"))
    opening = layout.outputs.index(layout.opening) if layout.opening in layout.outputs else 0
    right = tabs[0] if len(tabs) == 1 else rrb.Tabs(*tabs, active_tab=opening)
    scene_contents = []
    for r in runs:
        scene_contents += [f"/{p(r, 'scene')}/**", f"/{p(r, layout.robot)}/**"]
    left = rrb.Vertical(
        rrb.Spatial3DView(name="arm", origin="/", contents=scene_contents),
        rrb.TextDocumentView(name="info", origin="/info"),
        row_shares=[3, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[1, 1]),
        rrb.TimePanel(timeline=TIMELINE),
        collapse_panels=False,
    )


def _info_markdown(
    outcome: ScenarioOutcome, layout: RecordingLayout, scene: _SceneGeometry, traces: dict[str, Trace]
) -> str:
    """The `info` panel: what ran, its metrics, which run diverged, how to read the 3D view."""
    scenario = outcome.experiment.scenario
    h = outcome.result.timestep
    lines = [
        f"# {scenario.name}",
        "",
        scenario.description,
        "",
        f"Time step {h:g} s; the 3D scene is sampled every {scene.stride * h:g} s.",
        "",
        "```",
        outcome_table(outcome),
        "```",
        "",
        "Runs in the 3D view, side by side along +y: " + ", ".join(layout.runs) + ".",
    ]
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
            lines.append(f"\n**{run} diverged at t = {when}**: {trace.reason}; its data ends there.")
    return "\n".join(lines) + "\n"


class RecordingOverhead(NamedTuple):
    """The cost of writing the recording, measured in one process."""

    run_seconds: float
    """Wall time of the simulation (all compensators and the twin) [s]."""
    recording_seconds: float
    """Wall time of `write_recording` for that outcome [s]."""
    ratio: float
    """(run + recording) / run: how much longer `dawr-mj run` takes with the recording."""
    file_bytes: int
    """Size of the written `.rrd` [bytes]."""


def measure_overhead(outcome: ScenarioOutcome) -> RecordingOverhead:
    """Time the simulation of `outcome`'s experiment again, then its recording, in this process.

    The run is timed as `simulate` of the same experiment and compensators (build and metrics
    are small beside it); the recording goes to a temporary folder that is removed.
    """
    start = time.perf_counter()
    simulate(outcome.experiment, list(outcome.result.traces))
    run_seconds = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / RECORDING_FILE
        start = time.perf_counter()
        write_recording(outcome, path)
        recording_seconds = time.perf_counter() - start
        size = path.stat().st_size
    ratio = (run_seconds + recording_seconds) / run_seconds
    return RecordingOverhead(run_seconds, recording_seconds, ratio, size)
