"""The drives of a scenario (`actuation:`): the plain saturation of eq. (1), or `ActuatorDynamics`;
either saturates by `plant.saturation.policy`."""

from __future__ import annotations

from dawr_mj.builders.robot import Robot
from dawr_mj.control.actuation import Actuation, ActuatorDynamics, DirectActuation
from dawr_mj.spec.schema import Scenario


def build_actuation(scenario: Scenario, robot: Robot) -> Actuation:
    """`DirectActuation` unless `actuation.rate_limit` or `.bandwidth_hz` is set (then every number
    of a run is the same as without the section); else the drives, with their per-joint values
    sized to the robot's joints. Both get the robot's effort limits and the saturation policy."""
    spec, policy = scenario.actuation, scenario.plant.saturation.policy
    if not spec.has_dynamics:
        return DirectActuation(robot.effort_limit, saturation=policy)

    def per_joint(value, field):
        return None if value is None else robot.per_joint(value, f"actuation.{field}")

    return ActuatorDynamics(
        robot.effort_limit,
        scenario.plant.timestep,
        rate_limit=per_joint(spec.rate_limit, "rate_limit"),
        bandwidth_hz=per_joint(spec.bandwidth_hz, "bandwidth_hz"),
        compensator_input=spec.compensator_input,
        saturation=policy,
    )
