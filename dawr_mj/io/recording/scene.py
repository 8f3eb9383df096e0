"""The 3D view of a recording: one URDF arm per run, side by side, with its path, wall and force.

The scene is sampled every `VIEW_PERIOD` (or every step if steps are longer) and thinned: the
viewer holds a pose until its next sample, so each joint sends only the samples where it has
moved more than `JOINT_TOLERANCE` since the last one it sent (`dawr_mj.io.thinning.keep_held`); a
still arm costs a few samples, a moving one every view sample. The end effector, its path and the
contact force are computed where any joint sent a sample, so they always match the arm drawn.
Each arm is tinted with its run's colour (`RecordingLayout.tint`).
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
FIELD_OF_VIEW = np.radians(50.0)  # narrower than the viewer's, so the framing holds in a narrow panel

# The joint types whose value moves the child link; fixed joints stay as the URDF loader logs them.
_MOVING_JOINTS = ("revolute", "continuous", "prismatic")
_TOOL_NAME = re.compile(r"(^|_)(tcp|tool\d*|ee|ee_link|end_effector|flange)($|_)", re.IGNORECASE)
_VIEW_DIRECTION = np.array([1.0, 0.0, 0.55]) / np.linalg.norm([1.0, 0.0, 0.55])  # from the front, above


@dataclass(frozen=True)
class SceneGeometry:
    """What the 3D scenes of all runs share: the URDF, the end-effector point, sizes and scales.

    `ee_frame` and `ee_point` name the end effector: the wall's contact sphere centre when the
    scenario has a wall, else the origin of `end_effector_frame`'s choice. `low`, `high` bound
    where one arm's frames go [m], in its base frame.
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
    low: np.ndarray
    high: np.ndarray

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
        points = [np.zeros(3)]
        for trace in traces.values():
            if len(trace.q) == 0:
                continue
            spread = np.linspace(0, len(trace.q) - 1, min(SIZING_SAMPLES, len(trace.q))).astype(int)
            picks = np.unique(np.concatenate([spread, trace.q.argmin(axis=0), trace.q.argmax(axis=0)]))
            for q in trace.q[picks]:
                pin.framesForwardKinematics(model, data, q)
                points.extend(f.translation.copy() for f in data.oMf)  # pinocchio reuses its arrays
        points = np.array(points)
        low, high = points.min(axis=0), points.max(axis=0)
        extent = high - low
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
            low=low,
            high=high,
        )

    def offset(self, index: int, count: int) -> list[float]:
        """Where run `index` of `count` stands: side by side along y, centred on the origin."""
        return [0.0, (index - (count - 1) / 2) * self.spacing, 0.0]

    def camera(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(eye position, look target) [m] from which a pinhole of `FIELD_OF_VIEW` sees every one of
        `count` arms whole: the target is the centre of their box, the eye on `_VIEW_DIRECTION` just
        far enough that every corner of the box lies inside the view, plus a tenth."""
        half_row = (count - 1) / 2 * self.spacing
        low = self.low - [0.0, half_row, 0.0]
        high = self.high + [0.0, half_row, 0.0]
        target = (low + high) / 2
        back = _VIEW_DIRECTION
        right = np.cross([0.0, 0.0, 1.0], back)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                            for z in (low[2], high[2])]) - target
        reach = np.tan(FIELD_OF_VIEW / 2)
        # a corner c at depth D - c.back in front of the eye needs |c.right|, |c.up| <= depth * reach
        needed = corners @ back + np.maximum(np.abs(corners @ right), np.abs(corners @ up)) / reach
        distance = 1.1 * max(float(needed.max()), self.size)
        return target + distance * back, target

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """End-effector point in the robot's base frame for each row of q: (n, 3) [m]."""
        data = self.model.createData()
        out = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            pin.forwardKinematics(self.model, data, qk)
            placement = pin.updateFramePlacement(self.model, data, self.ee_frame)
            out[k] = placement.translation + placement.rotation @ self.ee_point
        return out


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
