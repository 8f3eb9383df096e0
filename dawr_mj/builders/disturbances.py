"""The disturbances of `disturbances:`: generalised forces d on joints (eq. 1) and pushes on links."""

from __future__ import annotations

import numpy as np

from dawr_mj.builders.robot import Robot
from dawr_mj.errors import Problem, ScenarioError, did_you_mean
from dawr_mj.plant.disturbances import EndEffectorWrench, JointForce
from dawr_mj.spec.schema import Scenario
from dawr_mj.spec.signals import EndEffectorWrenchSpec


def build_disturbances(scenario: Scenario, robot: Robot) -> tuple[list[JointForce], list[EndEffectorWrench]]:
    """`joint_force` entries on the robot's joints, and `ee_wrench` entries on its links (default:
    the end effector), in the scenario's order; an unknown joint or link names its entry."""
    disturbances, wrenches = [], []
    names = robot.names
    for i, dist in enumerate(scenario.disturbances):
        if isinstance(dist, EndEffectorWrenchSpec):
            wrenches.append(
                EndEffectorWrench(
                    robot.link(dist.body, f"disturbances.{i}.body"),
                    np.asarray(dist.point),
                    np.asarray(dist.force),
                    np.asarray(dist.torque),
                    dist.start,
                    dist.end,
                )
            )
            continue
        if dist.joint not in names:
            raise ScenarioError(
                [
                    Problem(
                        scenario.source,
                        f"disturbances.{i}.joint",
                        dist.joint,
                        f"one of the robot's joints: {', '.join(names)}{did_you_mean(dist.joint, names)}",
                    )
                ]
            )
        disturbances.append(JointForce(names.index(dist.joint), dist.value, dist.start, dist.end))
    return disturbances, wrenches
