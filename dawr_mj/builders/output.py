"""The controlled output y of `controller.output` (eqs. 5, 6), chosen by name from `OUTPUTS`.

Each builder makes one output class (dawr_mj.control.outputs, dawr_mj.control.task_space) from the
scenario and says where y starts: `y0`, the value the reference starts from. A constructor's refusal
(a `ValueError`) is a ScenarioError naming `controller.output`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np

from dawr_mj.builders.robot import Robot
from dawr_mj.control.outputs import JointPositions, Output, WallForce
from dawr_mj.control.task_space import TaskSpacePose, TaskSpaceWallForce, task_axes
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.robot.model import RobotModel
from dawr_mj.spec.schema import Scenario, TaskSpec


class BuiltOutput(NamedTuple):
    """An output and its value at the start."""

    output: Output
    y0: np.ndarray
    """(m,) y at q0: where the reference starts [m, rad or N]."""


OutputBuilder = Callable[[Scenario, Robot, RobotModel], BuiltOutput]
"""(scenario, robot, the controller's model) -> the output and its y0."""


def joint_positions(scenario: Scenario, robot: Robot, model: RobotModel) -> BuiltOutput:
    """`position`: y = q (eq. 6), starting at q0."""
    output = JointPositions(robot.names, joint_units(model))
    return BuiltOutput(output, output.initial(robot.q0))


def joint_units(model: RobotModel) -> list[str]:
    """Per joint, "m" for a prismatic joint and "rad" for a revolute one (`RobotModel.joint_units`)."""
    return list(model.joint_units)


def wall_force(scenario: Scenario, robot: Robot, model: RobotModel) -> BuiltOutput:
    """`force`: y = f_e, the wall's contact force on one joint (section 5.2), starting at 0.

    y0 = 0 whatever q0 is (`WallForce.initial`): the reference starts from no force. The
    consistency check has made sure there is a wall.
    """
    w = scenario.plant.wall
    with _refused(scenario):
        output = WallForce(
            model,
            body=w.end_effector.body,
            point=np.asarray(w.end_effector.point),
            normal=np.asarray(w.normal),
            stiffness=w.stiffness,
        )
    return BuiltOutput(output, output.initial(robot.q0))


def task_pose(scenario: Scenario, robot: Robot, model: RobotModel) -> BuiltOutput:
    """`task_pose`: a point's position (in the wall's frame n, t1, t2 if there is a wall, else
    world x, y, z) and the link's rotation error, starting at their values at q0."""
    wall, common = scenario.plant.wall, _task_common(scenario, robot)
    with _refused(scenario):
        if wall is not None:
            axes, origin = (
                task_axes(np.asarray(wall.normal, dtype=float)),
                np.asarray(wall.point, dtype=float),
            )
            names = ["n", "t1", "t2"]
        else:
            axes, origin, names = np.eye(3), np.zeros(3), ["x", "y", "z"]
        output = TaskSpacePose(model, axes=axes, origin=origin, names=[*names, "rx", "ry", "rz"], **common)
    return BuiltOutput(output, output.initial(robot.q0))


def task_force(scenario: Scenario, robot: Robot, model: RobotModel) -> BuiltOutput:
    """`task_force`: f_e, t1, t2, rx, ry, rz of the wall's contact sphere (section 5.2 in task
    space), starting at their values at q0."""
    wall, common = scenario.plant.wall, _task_common(scenario, robot)
    with _refused(scenario):
        output = TaskSpaceWallForce(
            model,
            stiffness=wall.stiffness,
            radius=wall.end_effector.radius,
            wall_point=np.asarray(wall.point, dtype=float),
            normal=np.asarray(wall.normal, dtype=float),
            names=["f_e", "t1", "t2", "rx", "ry", "rz"],
            **common,
        )
    return BuiltOutput(output, output.initial(robot.q0))


OUTPUTS: dict[str, OutputBuilder] = {
    "position": joint_positions,
    "force": wall_force,
    "task_pose": task_pose,
    "task_force": task_force,
}
"""`controller.output` -> its builder."""


def build_output(scenario: Scenario, robot: Robot, model: RobotModel) -> BuiltOutput:
    """The output `controller.output` names, on the controller's `model`."""
    return OUTPUTS[scenario.controller.output](scenario, robot, model)


def _task_common(scenario: Scenario, robot: Robot) -> dict:
    """The task-space outputs' shared arguments from `controller.task` (default `TaskSpec()`).

    The link defaults to the wall's contact-sphere body, else the robot's end effector; the point
    to the sphere's centre if the link carries it, else the link's origin.
    """
    task = scenario.controller.task or TaskSpec()
    wall, q0 = scenario.plant.wall, robot.q0
    if wall is not None:
        body = robot.link(task.body or wall.end_effector.body, "controller.task.body")
        default_point = wall.end_effector.point if body == wall.end_effector.body else [0.0, 0.0, 0.0]
    else:
        body = robot.link(task.body, "controller.task.body")
        default_point = [0.0, 0.0, 0.0]
    point = np.asarray(task.point if task.point is not None else default_point, dtype=float)
    posture = task.posture
    posture_q = q0.copy() if posture.q is None else robot.per_joint(posture.q, "controller.task.posture.q")
    return dict(
        timestep=scenario.plant.timestep if task.discrete else None,
        body=body,
        point=point,
        q0=q0,
        posture_kp=robot.per_joint(posture.kp, "controller.task.posture.kp"),
        posture_kd=robot.per_joint(posture.kd, "controller.task.posture.kd"),
        posture_q=posture_q,
    )


@contextmanager
def _refused(scenario: Scenario) -> Iterator[None]:
    """An output constructor's ValueError as a ScenarioError naming `controller.output`."""
    try:
        yield
    except ValueError as exc:
        kind = scenario.controller.output
        raise ScenarioError([Problem(scenario.source, "controller.output", kind, str(exc))]) from None
