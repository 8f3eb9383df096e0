"""Turn a validated `Scenario` into the objects of one run: plant, model, controller, reference.

`build` calls one builder per part (dawr_mj.builders), in the order their fields depend on:
the robot, the plant and the controller's model, the drives, the output, the gains, the
reference, the disturbances, the loop's size and the controller's sensors. The rules that need
no URDF come first, from `dawr_mj.spec.rules.consistency_problems`. `load_check` loads a
registered robot the same way, for `dawr-mj models`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from dawr_mj.builders.actuation import build_actuation
from dawr_mj.builders.disturbances import build_disturbances
from dawr_mj.builders.gains import build_gains
from dawr_mj.builders.output import build_output
from dawr_mj.builders.plant import build_plant
from dawr_mj.builders.reference import build_reference
from dawr_mj.builders.robot import build_robot
from dawr_mj.builders.sensing import build_sensing
from dawr_mj.control.controller import NormalFormController
from dawr_mj.errors import ScenarioError
from dawr_mj.plant.mujoco_plant import PlantDescription, compile_plant
from dawr_mj.robot.model import RobotModel, parity
from dawr_mj.robot.registry import JointLimits, RobotEntry, joint_limits
from dawr_mj.robot.urdf import load_description
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.trace import require_memory
from dawr_mj.spec.rules import consistency_problems, control_steps
from dawr_mj.spec.schema import Scenario

__all__ = ["LoadCheck", "build", "load_check"]


class LoopSize(NamedTuple):
    steps: int
    """Plant steps of the run: duration / plant.timestep, rounded."""
    control_every: int
    """Plant steps per control step: controller.period / plant.timestep."""


def loop_size(scenario: Scenario, *, nv: int, m: int) -> LoopSize:
    """The run's steps, once its traces (every compensator's row and the twin's) are known to fit
    in memory; `consistency_problems` has checked that there are >= 2 and the period is whole."""
    steps = scenario.duration / scenario.plant.timestep
    # before int(): a duration of 1e300 steps is refused here, not by an OverflowError or by numpy
    require_memory(scenario, steps, rows=len(scenario.compensators) + 1, nv=nv, m=m)
    return LoopSize(int(round(steps)), control_steps(scenario.control_period, scenario.plant.timestep))


def build(scenario: Scenario) -> Experiment:
    """Check what needs the robot (joint and link names, per-joint sizes, parity) and build.

    The rules that need no URDF (`scenario.consistency_problems`) come first: `validate_scenario`
    has run them, a `Scenario` made otherwise may not have. Each part's refusals are a
    `ScenarioError` naming the field; the parts are built in the order their fields depend on.
    """
    problems = consistency_problems(scenario)
    if problems:
        raise ScenarioError(problems)
    robot = build_robot(scenario)
    plant = build_plant(scenario, robot)
    actuation = build_actuation(scenario, robot)
    output, y0 = build_output(scenario, robot, plant.model)
    m = len(output.names)
    gains = build_gains(scenario, output, plant.model, robot.q0)
    reference = build_reference(scenario, y0, outputs=m)
    disturbances, wrenches = build_disturbances(scenario, robot)
    loop = loop_size(scenario, nv=robot.nv, m=m)
    return Experiment(
        scenario=scenario,
        model=plant.model,
        plant=plant.description,
        output=output,
        controller=NormalFormController(plant.model, output, gains, plant.friction_estimate),
        gains=gains,
        plant_friction=plant.friction,
        reference=reference,
        disturbances=disturbances,
        q0=robot.q0,
        steps=loop.steps,
        release_time=scenario.release_time,
        wrenches=wrenches,
        parity=plant.parity,
        robot=robot.description,
        control_every=loop.control_every,
        sensing=build_sensing(scenario, robot, plant.model),
        actuation=actuation,
        meshes=robot.meshes,
    )


@dataclass(frozen=True)
class LoadCheck:
    """Whether a robot loads: its DOF, the URDF's effort limits, the parity of Pinocchio with MuJoCo."""

    ok: bool
    dof: int = 0
    effort: tuple[float, ...] = ()
    parity: float = float("nan")
    """Largest |difference| of M, C qd, G at random states [N m] (`model.parity`)."""
    error: str = ""
    joints: tuple[JointLimits, ...] = ()
    """Each controlled joint's range and effort limit, in tree order."""


def load_check(entry: RobotEntry) -> LoadCheck:
    """Load `entry` as a scenario would (locked joints, MuJoCo plant, Pinocchio model) and compare."""
    try:
        robot = load_description(entry.urdf, locked=entry.locked)
        model = RobotModel(robot)
        plant = PlantDescription(
            urdf=entry.urdf,
            timestep=1e-3,
            integrator="euler",
            effort_limit=np.ones(model.nv),
            joint_limits=False,
            wall=None,
            robot=robot,
        )
        report = parity(model, compile_plant(plant, saturated=True))
    except Exception as exc:  # noqa: BLE001 - the listing reports any failure to load
        return LoadCheck(False, error=f"{type(exc).__name__}: {exc}")
    joints = joint_limits(robot, model.joint_units)
    return LoadCheck(True, model.nv, robot.effort, report.worst, joints=joints)
