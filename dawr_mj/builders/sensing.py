"""The controller's sensors from `sensing:` (dawr_mj.control.sensing), sized to the robot's joints."""

from __future__ import annotations

import numpy as np

from dawr_mj.builders.output import joint_units
from dawr_mj.builders.robot import Robot
from dawr_mj.control.sensing import JointSensors, PerfectSensing, Sensing
from dawr_mj.robot.model import RobotModel
from dawr_mj.spec.schema import Scenario


def build_sensing(scenario: Scenario, robot: Robot, model: RobotModel) -> Sensing:
    """`PerfectSensing` for the default section (so that every number stays as it was), else
    `JointSensors` sampling at the controller's period."""
    spec = scenario.sensing
    if spec.is_exact:
        return PerfectSensing()
    pj = robot.per_joint
    if spec.encoder_counts is None:
        quantum = np.full(robot.nv, np.inf)
    else:
        counts = pj(spec.encoder_counts, "sensing.encoder_counts")
        per_unit = np.array([2.0 * np.pi if unit == "rad" else 1.0 for unit in joint_units(model)])
        quantum = per_unit / counts
    velocity = spec.velocity
    cutoff = velocity.cutoff_hz
    return JointSensors(
        quantum=quantum,
        position_noise=pj(spec.position_noise, "sensing.position_noise"),
        velocity=velocity.source,
        velocity_noise=pj(velocity.noise, "sensing.velocity.noise"),
        cutoff_hz=np.full(robot.nv, np.inf) if cutoff is None else pj(cutoff, "sensing.velocity.cutoff_hz"),
        delay=spec.delay,
        force_noise=spec.wall_force.noise,
        force_delay=spec.wall_force.delay,
        period=scenario.control_period,
        seed=spec.seed,
    )
