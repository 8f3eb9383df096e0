"""The 3D view of a recording: one URDF arm per run, side by side, with its path, wall and force.

The scene is sampled every `VIEW_PERIOD` (or every step if steps are longer) and thinned: the
viewer holds a pose until its next sample, so each joint sends only the samples where it has
moved more than `JOINT_TOLERANCE` since the last one it sent (`dawr_mj.io.thinning.keep_held`); a
still arm costs a few samples, a moving one every view sample. The end effector, its path and the
contact force are computed where any joint sent a sample, so they always match the arm drawn.
Each arm is tinted with its run's colour (`RecordingLayout.tint`).

While a push (`ee_wrench`) acts, an arrow ends at the point it acts on, along its force, labelled
with it; while a joint's actuator is at its limit (u != sat(u)) a sphere marks the joint. Both are
sent at the view samples where they appear, move or vanish (an empty batch: nothing drawn).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import pyarrow as pa
import rerun as rr
from rerun.urdf import UrdfTree

from dawr_mj.conventions import in_window
from dawr_mj.io.figures.palette import DISTURBANCE
from dawr_mj.io.recording.layout import RecordingLayout, rgba32
from dawr_mj.io.recording.signals import sim_time
from dawr_mj.io.thinning import keep_held, relative_tolerance
from dawr_mj.plant.mujoco_plant import WallContact, quat_z_to
from dawr_mj.sim.trace import Trace

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome

VIEW_PERIOD = 5e-3  # [s] between 3D samples: 200 per simulated second, smooth even in slow motion
JOINT_TOLERANCE = 2e-4  # [rad or m]: a link 1 m out moves 0.2 mm before its pose is sent again
FORCE_TOLERANCE = 1e-3  # of the largest contact force: the arrow's length before it is sent again
SIZING_SAMPLES = 25  # configurations per run that size the 3D scene
FIELD_OF_VIEW = np.radians(50.0)  # vertical; narrower than the viewer's, so the framing holds
VIEW_ASPECT = 4.0  # width / height the framing counts on: the blueprint's 3D strip is 4.8 in 1920x1080
LINK_MARGIN = 0.08  # of the scene's size: how far a link's mesh reaches past its frame, for the framing
PUSH_LENGTH = 0.25  # of the scene's size: the arrow of the largest push
SATURATED = (230, 0, 230)  # the mark of a joint at its effort limit: magenta, no law's hue
SATURATED_RADIUS = 0.07  # of the scene's size: wider than the link round the joint, not hidden in it

# The joint types whose value moves the child link; fixed joints stay as the URDF loader logs them.
_MOVING_JOINTS = ("revolute", "continuous", "prismatic")
_TOOL_NAME = re.compile(r"(^|_)(tcp|tool\d*|ee|ee_link|end_effector|flange)($|_)", re.IGNORECASE)
_VIEW_DIRECTION = np.array([1.0, 0.0, 0.55]) / np.linalg.norm([1.0, 0.0, 0.55])  # from the front, above


@dataclass(frozen=True)
class Push:
    """An `ee_wrench` as the 3D view draws it: on Pinocchio frame `frame` at `point` (the frame's
    coordinates [m]), `force` [N] in the world frame, on [start, end) [s]."""

    frame: int
    point: np.ndarray
    force: np.ndarray
    start: float
    end: float

    @property
    def label(self) -> str:
        return f"push {np.linalg.norm(self.force):.0f} N"


@dataclass(frozen=True)
class SceneGeometry:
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
    points: np.ndarray
    """Where one arm's frames go (the configurations that size the scene), (n, 3) [m], base frame."""
    pushes: tuple[Push, ...] = ()

    @classmethod
    def of(cls, outcome: ScenarioOutcome, traces: dict[str, Trace], *, view_period: float) -> SceneGeometry:
        exp = outcome.experiment
        model = exp.model.model
        wall = exp.plant.wall
        if wall is not None:
            ee_frame, ee_point = model.getFrameId(wall.body), np.asarray(wall.sphere_center, dtype=float)
        else:
            ee_frame, ee_point = end_effector_frame(model), np.zeros(3)
        stride = max(1, int(round(view_period / exp.timestep)))
        # Size the scene from where the frames go: a few configurations spread over each run, and
        # those where a joint is at its extremes (the peak excursion after the release, say).
        data = model.createData()
        points, sizing = [np.zeros(3)], []
        for trace in traces.values():
            if len(trace.q) == 0:
                continue
            spread = np.linspace(0, len(trace.q) - 1, min(SIZING_SAMPLES, len(trace.q))).astype(int)
            picks = np.unique(np.concatenate([spread, trace.q.argmin(axis=0), trace.q.argmax(axis=0)]))
            sizing.append(trace.q[picks])
            for q in trace.q[picks]:
                pin.framesForwardKinematics(model, data, q)
                points.extend(f.translation.copy() for f in data.oMf)  # pinocchio reuses its arrays
        points = np.array(points)
        extent = points.max(axis=0) - points.min(axis=0)
        size = max(float(np.linalg.norm(extent)), 0.2)
        f_max = max((float(np.abs(t.f_wall).max()) for t in traces.values() if len(t.f_wall)), default=0.0)
        pushes = tuple(
            Push(model.getFrameId(w.body), np.asarray(w.point, dtype=float), np.asarray(w.force, dtype=float),
                 float(w.start), float(w.end))
            for w in exp.wrenches if np.any(w.force)
        )
        shown = [points, [[0.0, 0.0, -0.1 * size]]]  # the run's name, under its robot
        for push in pushes:  # each push arrow's tail, where the arm goes
            for q in sizing:
                tail = push.force * push_scale(pushes, size)
                shown.append(_point_of(model, push.frame, push.point, q) - tail)
        return cls(
            urdf=exp.plant.urdf,
            model=model,
            ee_frame=ee_frame,
            ee_point=ee_point,
            stride=stride,
            size=size,
            spacing=float(extent[1]) + 0.75 * size,  # the arm's sideways sweep, then a gap
            force_scale=0.5 * size / f_max if f_max > 0 else 0.0,
            wall=wall,
            points=np.vstack(shown),
            pushes=pushes,
        )

    def offset(self, index: int, count: int) -> list[float]:
        """Where run `index` of `count` stands: side by side along y, centred on the origin."""
        return [0.0, (index - (count - 1) / 2) * self.spacing, 0.0]

    def camera(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(eye position, look target) [m] from which a pinhole of `FIELD_OF_VIEW` high and
        `VIEW_ASPECT` times as wide sees every one of `count` arms whole: the target is the centre of
        the box round the places their frames go (`points`), the eye on `_VIEW_DIRECTION` just far
        enough that each of those places, widened by `LINK_MARGIN` for the meshes round the frames, lies
        inside the view, plus a tenth."""
        row = np.concatenate([self.points + self.offset(i, count) for i in range(count)])
        target = (row.min(axis=0) + row.max(axis=0)) / 2
        back = _VIEW_DIRECTION
        right = np.cross([0.0, 0.0, 1.0], back)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        c = row - target
        reach = np.tan(FIELD_OF_VIEW / 2)
        # a point c at depth D - c.back in front of the eye needs |c.up| <= depth * reach and
        # |c.right| <= depth * reach * VIEW_ASPECT
        sideways = np.abs(c @ right) / VIEW_ASPECT
        needed = c @ back + (np.maximum(sideways, np.abs(c @ up)) + LINK_MARGIN * self.size) / reach
        distance = 1.1 * max(float(needed.max()), 0.5 * self.size)
        return target + distance * back, target

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """End-effector point in the robot's base frame for each row of q: (n, 3) [m]."""
        return self.point_of(self.ee_frame, self.ee_point, q)

    def point_of(self, frame: int, point: np.ndarray, q: np.ndarray) -> np.ndarray:
        """`point` of Pinocchio frame `frame` in the robot's base frame for each row of q: (n, 3) [m]."""
        return _point_of(self.model, frame, point, q)

    def joint_origins(self, q: np.ndarray) -> np.ndarray:
        """Every moving joint's origin in the robot's base frame for each row of q: (n, nv, 3) [m]
        (Pinocchio's joints 1.., one degree of freedom each in the arms this harness drives)."""
        data = self.model.createData()
        out = np.empty((len(q), self.model.njoints - 1, 3))
        for k, qk in enumerate(q):
            pin.forwardKinematics(self.model, data, qk)
            out[k] = [data.oMi[j].translation for j in range(1, self.model.njoints)]
        return out

    @property
    def push_scale(self) -> float:
        """[m/N]: the largest push is drawn `PUSH_LENGTH` of the scene long."""
        return push_scale(self.pushes, self.size)


def log_scene(
    rec: rr.RecordingStream,
    layout: RecordingLayout,
    run: str,
    trace: Trace,
    scene: SceneGeometry,
    *,
    offset,
    urdf: Path,
) -> None:
    """The URDF arm of one run (`urdf`: its copy for the viewer, tinted with the run's colour,
    `viewer_urdf`), with its joint motion, end-effector path, wall and contact force."""
    base = layout.path(run, "scene")
    tree = UrdfTree.from_file_path(
        urdf, entity_path_prefix=run, frame_prefix=f"{run}/",
        static_transform_entity_path=f"{base}/urdf_transforms",
    )
    rec.send_chunks(tree.stream())
    color = rgba32([layout.color(run)])
    # The run's implicit frame tf#/RUN/scene carries the offset; the URDF's root link hangs off it,
    # so everything logged under RUN/scene is in the robot's base frame. What never changes is
    # logged once per entity, every archetype of it in one call.
    placed = [
        rr.Transform3D(translation=offset),
        rr.Points3D([[0.0, 0.0, -0.1 * scene.size]], radii=[0.0], labels=[run], colors=color),
    ]
    wall = scene.wall
    if wall is not None:
        w, x, y, z = quat_z_to(wall.normal)
        thickness = 0.005 * scene.size
        placed.append(
            rr.Boxes3D(
                centers=[np.asarray(wall.point) - wall.normal * thickness],
                half_sizes=[[0.3 * scene.size, 0.3 * scene.size, thickness]],
                quaternions=[rr.Quaternion(xyzw=[x, y, z, w])],
                colors=rgba32([(150, 150, 170, 120)]),
                fill_mode="solid",
            )
        )
    rec.log(base, *placed, static=True)
    rec.log(
        f"{base}/mount",
        rr.Transform3D(parent_frame=f"tf#/{base}", child_frame=f"{run}/{tree.root_link().name}"),
        static=True,
    )

    sample = slice(None, None, scene.stride)
    t, q = trace.t[sample], trace.q[sample]
    if len(q) == 0:
        return
    moved = keep_held(q.T, JOINT_TOLERANCE)  # (nv, samples)
    _log_joints(rec, f"{base}/joints", tree, list(trace.joint_names), t, q, moved)

    force = trace.f_wall[sample]
    shown = moved.any(axis=0)
    if wall is not None:
        shown |= keep_held(force, FORCE_TOLERANCE * relative_tolerance(force, 1.0))
    ee = scene.end_effector(q[shown])
    times = [sim_time(t[shown])]
    rec.send_columns(f"{base}/end_effector", indexes=times, columns=rr.Points3D.columns(positions=ee))
    marker = rr.Points3D.from_fields(colors=color, radii=[0.01 * scene.size])
    path = rr.LineStrips3D([ee], colors=color, radii=[0.002 * scene.size])
    rec.log(f"{base}/end_effector", marker, path, static=True)
    _log_pushes(rec, f"{base}/push", scene, t, q, shown)
    at_limit = trace.u[sample] != trace.sat_u[sample]
    _log_saturation(rec, f"{base}/saturated", scene, t, q, shown, at_limit)

    if wall is None:
        return
    # The arrow starts where the contact sphere meets the wall and shows the force on the robot.
    contact = ee - wall.sphere_radius * wall.normal
    vectors = force[shown, None] * scene.force_scale * wall.normal[None, :]
    rec.send_columns(
        f"{base}/contact_force", indexes=times,
        columns=rr.Arrows3D.columns(origins=contact, vectors=vectors),
    )
    rec.log(f"{base}/contact_force", rr.Arrows3D.from_fields(colors=color), static=True)


def _point_of(model: pin.Model, frame: int, point: np.ndarray, q: np.ndarray) -> np.ndarray:
    """`point` of frame `frame` in the base frame for each row of q: (n, 3) [m]."""
    data = model.createData()
    out = np.empty((len(q), 3))
    for k, qk in enumerate(q):
        pin.forwardKinematics(model, data, qk)
        placement = pin.updateFramePlacement(model, data, frame)
        out[k] = placement.translation + placement.rotation @ point
    return out


def push_scale(pushes: tuple[Push, ...], size: float) -> float:
    """[m/N]: the largest of `pushes` is drawn `PUSH_LENGTH` of the scene's `size` long."""
    largest = max((float(np.linalg.norm(p.force)) for p in pushes), default=0.0)
    return PUSH_LENGTH * size / largest if largest > 0 else 0.0


def _changes(flags: np.ndarray) -> np.ndarray:
    """The samples (rows of `flags`, (n, k)) where any of the k flags differs from the sample
    before (the first: where any is set): where something appears or vanishes."""
    changed = flags.any(axis=1)
    changed[1:] = (flags[1:] != flags[:-1]).any(axis=1)
    return changed


def _log_pushes(rec: rr.RecordingStream, entity: str, scene: SceneGeometry, t: np.ndarray, q: np.ndarray,
                shown: np.ndarray) -> None:
    """Each push as an arrow ending at its point of application, along its force, while it acts:
    at the view samples where it starts or ends, and where the arm was sent while it acts."""
    if not scene.pushes:
        return
    active = np.array([in_window(t, p.start, p.end) for p in scene.pushes]).T  # (samples, pushes)
    sent = np.flatnonzero((shown & active.any(axis=1)) | _changes(active))
    if not len(sent):
        return
    origins, vectors, labels = [], [], []
    for p, push in enumerate(scene.pushes):
        on = sent[active[sent, p]]
        at = scene.point_of(push.frame, push.point, q[on])
        vector = push.force * scene.push_scale
        origins.append(at - vector)
        vectors.append(np.broadcast_to(vector, at.shape))
        labels += [(k, push.label) for k in on]
    # rows in time order, pushes in scenario order within a row
    order = np.argsort([k for k, _ in labels], kind="stable")
    columns = rr.Arrows3D.columns(
        origins=np.concatenate(origins)[order], vectors=np.concatenate(vectors)[order],
        labels=[labels[i][1] for i in order],
    ).partition(active[sent].sum(axis=1))
    rec.send_columns(entity, indexes=[sim_time(t[sent])], columns=columns)
    rec.log(entity, rr.Arrows3D.from_fields(colors=rgba32([DISTURBANCE]),
                                            radii=[0.01 * scene.size]), static=True)


def _log_saturation(rec: rr.RecordingStream, entity: str, scene: SceneGeometry, t: np.ndarray,
                    q: np.ndarray, shown: np.ndarray, at_limit: np.ndarray) -> None:
    """A sphere at each joint whose actuator is at its limit, at the view samples where one
    appears or vanishes and where the arm was sent while one is shown. Nothing for a run that
    never saturates (the twin)."""
    if not at_limit.any():
        return
    sent = np.flatnonzero((shown & at_limit.any(axis=1)) | _changes(at_limit))
    origins = scene.joint_origins(q[sent])  # (sent, nv, 3)
    marked = at_limit[sent]
    columns = rr.Points3D.columns(positions=origins[marked]).partition(marked.sum(axis=1))
    rec.send_columns(entity, indexes=[sim_time(t[sent])], columns=columns)
    mark = rr.Points3D.from_fields(colors=rgba32([SATURATED]), radii=[SATURATED_RADIUS * scene.size])
    rec.log(entity, mark, static=True)


def _log_joints(rec: rr.RecordingStream, entity: str, tree: UrdfTree, names: list[str], t: np.ndarray,
                q: np.ndarray, moved: np.ndarray) -> None:
    """Every moving joint's transform over time, all in one entity (each names its child frame):
    joint j's at the view samples `moved[j]`, computed by the URDF tree in one batch."""
    joints, values, stamps = [], [], []
    for joint in tree.joints():
        if joint.joint_type not in _MOVING_JOINTS:
            continue
        if joint.name in names:
            j = names.index(joint.name)
            value = q[:, j]
        elif joint.mimic is not None and joint.mimic.joint in names:
            # Pinocchio may drop a mimic joint from the model; its URDF rule still places the link
            j = names.index(joint.mimic.joint)
            value = joint.mimic.multiplier * q[:, j] + joint.mimic.offset
        else:
            continue  # not simulated: the URDF loader's static transform (value 0) stays
        joints += [joint.name] * int(moved[j].sum())
        values.append(value[moved[j]])
        stamps.append(t[moved[j]])
    if not joints:
        return
    times = np.concatenate(stamps)
    order = np.argsort(times, kind="stable")  # time order, joints in URDF order
    one_each = pa.array(np.arange(len(joints) + 1, dtype=np.int32))  # a row per (joint, sample)
    batches = tree.compute_joint_transform_batches(
        pa.ListArray.from_arrays(one_each, pa.array(np.array(joints)[order])),
        pa.ListArray.from_arrays(one_each, pa.array(np.concatenate(values)[order])),
        clamp=False,
    )
    transforms = batches.flatten()
    columns = rr.Transform3D.columns(
        translation=np.asarray(transforms.field("translation").flatten()).reshape(-1, 3),
        quaternion=np.asarray(transforms.field("quaternion").flatten()).reshape(-1, 4),
        parent_frame=transforms.field("parent_frame"),
        child_frame=transforms.field("child_frame"),
    )
    stamps_sent = np.repeat(times[order], batches.value_lengths().to_numpy())
    rec.send_columns(entity, indexes=[sim_time(stamps_sent)], columns=columns)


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
