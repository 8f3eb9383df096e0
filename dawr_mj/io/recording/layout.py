"""What a recording holds and where: the entity names, the timeline, the runs' colours.

Shared by the signal logging, the 3D scene and the blueprint, so that a panel never names an
entity the logging does not write.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING
from xml.etree import ElementTree

import numpy as np
import rerun as rr

from dawr_mj.conventions import TWIN, effort_unit
from dawr_mj.io.figures.palette import colours
from dawr_mj.sim.trace import Trace, samples_at_limit

if TYPE_CHECKING:
    from dawr_mj.analysis.outcome import ScenarioOutcome

TIMELINE = "sim_time"
EVENTS = "events"
"""Entity of the timeline's events (disturbance windows, divergence), a text log."""

_TINT_WHITE = 0.45  # an arm's tint: its run's colour mixed this much with white, so shading still reads


@dataclass(frozen=True)
class Window:
    """A disturbance window [start, end) [s] and what it is, for the events log."""

    start: float
    end: float
    label: str


@dataclass(frozen=True)
class RecordingLayout:
    """Which entity holds what, for one outcome.

    `outputs` are the controlled outputs as entity groups (the joint names for joint-position
    control, `wall` for the wall-force output, the task-space coordinates); `y_name`, `yd_name`
    the leaves of the output and its reference (`q`/`q_d`, `y`/`y_d`); `robot` the URDF's robot
    name, under which rerun's URDF loader logs the geometry; `effort_limit` each joint's actuator
    limit [N or N m] (inf: none); `windows` the disturbance windows; `output_units`, `joint_units`
    each output's and joint's unit ("m", "rad", "N"; empty: not known), for the panels' titles;
    `release` the release time t_r [s] (None: no release).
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
    effort_limit: tuple[float, ...] = ()
    windows: tuple[Window, ...] = ()
    output_units: tuple[str, ...] = ()
    joint_units: tuple[str, ...] = ()
    release: float | None = None

    @classmethod
    def of(cls, outcome: ScenarioOutcome) -> RecordingLayout:
        exp = outcome.experiment
        joints = tuple(exp.model.joint_names)
        outputs, y_name, yd_name = exp.output.recording_groups(list(joints))
        windows = tuple(
            Window(float(d.start), float(d.end), _describe(d)) for d in exp.scenario.disturbances
        )
        return cls(
            runs=(*outcome.result.traces, TWIN),
            joints=joints,
            outputs=outputs,
            y_name=y_name,
            yd_name=yd_name,
            has_wall=exp.plant.wall is not None,
            robot=ElementTree.parse(exp.plant.urdf).getroot().get("name", "robot"),
            opening=most_saturated(outcome.result.traces, outputs) if outputs == joints else None,
            effort_limit=tuple(float(x) for x in np.broadcast_to(exp.plant.effort_limit, len(joints))),
            windows=windows,
            output_units=tuple(exp.output.units),
            joint_units=tuple(exp.model.joint_units),
            release=exp.release_time,
        )

    @property
    def outputs_are_joints(self) -> bool:
        return self.outputs == self.joints

    @property
    def task_space(self) -> bool:
        """Several outputs that are not joints (dawr_mj.control.task_space): the joints get a tab of
        their own."""
        return not self.outputs_are_joints and len(self.outputs) > 1

    @property
    def limited_joints(self) -> tuple[str, ...]:
        """The joints with a finite effort limit: their `JOINT/effort` also draws +-limit."""
        pairs = zip(self.joints, self.effort_limit, strict=False)
        return tuple(joint for joint, limit in pairs if np.isfinite(limit))

    def output_unit(self, output: str) -> str:
        """The unit of `output`'s y ("m", "rad", "N"), or "" if not known."""
        units = dict(zip(self.outputs, self.output_units, strict=False))
        return units.get(output, "")

    def effort_unit(self, joint: str) -> str:
        """The unit of `joint`'s u, sat(u) and d ("N m", "N"), or "" if not known."""
        units = dict(zip(self.joints, self.joint_units, strict=False))
        return effort_unit(units.get(joint, ""))

    def limit(self, joint: str) -> float:
        """`joint`'s effort limit u_max [N or N m] (inf: none)."""
        limits = dict(zip(self.joints, self.effort_limit, strict=False))
        return limits.get(joint, float("inf"))

    def path(self, *parts: str) -> str:
        """`GROUP/LEAF` or `RUN/scene/...` with each part escaped (joint names may hold any character)."""
        return "/".join(rr.escape_entity_path_part(p) for p in parts)

    def color(self, run: str) -> tuple[int, int, int]:
        """The run's colour (`dawr_mj.io.figures.palette`: the same as in the figures and sweep plots)."""
        return colours(self.runs)[run]

    def tint(self, run: str) -> tuple[int, int, int]:
        """The colour the run's arm is drawn in: its own colour, paled so the mesh's shading shows."""
        return tuple(int(round(c + (255 - c) * _TINT_WHITE)) for c in self.color(run))


def rgba32(colours) -> np.ndarray:
    """Colours (r, g, b) or (r, g, b, a) in 0..255 packed as rerun stores them, 0xRRGGBBAA: rerun
    takes packed colours as they are, and converts anything else on every call."""
    rgba = np.array([(*c, 255)[:4] for c in colours], dtype=np.uint32).reshape(-1, 4)
    return (rgba[:, 0] << 24) | (rgba[:, 1] << 16) | (rgba[:, 2] << 8) | rgba[:, 3]


def most_saturated(traces: dict[str, Trace], joints: tuple[str, ...]) -> str | None:
    """The joint whose actuator the saturated rows hold at the limit longest (u != sat(u)), or None
    if none saturates: a 7-joint recording should open where the windup is, not on joint 1."""
    held = samples_at_limit(traces.values(), len(joints))
    return joints[int(np.argmax(held))] if held.any() else None


def _describe(disturbance) -> str:
    """A disturbance in a few words: `ee_wrench on panda_hand`, `joint_force on slider`."""
    where = getattr(disturbance, "body", None) or getattr(disturbance, "joint", None)
    return f"{disturbance.kind} on {where}" if where else disturbance.kind
