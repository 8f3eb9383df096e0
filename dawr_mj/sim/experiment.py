"""What a run needs, built once from a scenario (`dawr_mj.builders.experiment.build`), as plain
data: the loop and the analysis read it, and nothing here builds anything from the scenario."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import mujoco
import numpy as np

from dawr_mj.control.actuation import Actuation, DirectActuation
from dawr_mj.control.controller import NormalFormController
from dawr_mj.control.gains import PidGains
from dawr_mj.control.outputs import Output
from dawr_mj.control.reference import MinimumJerk, PrefilteredStep, Sinusoid
from dawr_mj.control.sensing import PerfectSensing, Sensing
from dawr_mj.plant.disturbances import EndEffectorWrench, JointForce
from dawr_mj.plant.friction import FrictionLaw
from dawr_mj.plant.mujoco_plant import PlantDescription, compile_plant
from dawr_mj.robot.meshes import MeshFile
from dawr_mj.robot.model import ParityReport, RobotModel
from dawr_mj.robot.urdf import RobotDescription
from dawr_mj.spec.schema import Scenario


@dataclass
class Experiment:
    """Everything a run needs, built once from a scenario (`build`): the Pinocchio model, the
    plant's description, the output, controller, gains, reference and disturbances; `steps` plant
    steps of `scenario.plant.timestep` [s]; `simulate` / `run_rows` run it."""

    scenario: Scenario
    model: RobotModel
    plant: PlantDescription
    output: Output
    controller: NormalFormController
    gains: PidGains
    plant_friction: FrictionLaw
    reference: PrefilteredStep | MinimumJerk | Sinusoid
    disturbances: list[JointForce]
    q0: np.ndarray
    steps: int
    release_time: float | None
    wrenches: list[EndEffectorWrench] = field(default_factory=list)
    """End-effector pushes; each row's MuJoCo applies them (their d depends on the row's q)."""
    parity: ParityReport | None = None
    """Pinocchio (unperturbed) vs MuJoCo at load time."""
    robot: RobotDescription | None = None
    control_every: int = 1
    """Plant steps per control step: the controller runs every `control_every` steps and holds u."""
    sensing: Sensing = field(default_factory=PerfectSensing)
    """What the controller measures of the plant (the loop's sensing step)."""
    actuation: Actuation = field(default_factory=DirectActuation)
    """What the drives make of u before MuJoCo saturates it (the loop's actuation step); built
    from the scenario's `actuation:` section."""
    meshes: tuple[MeshFile, ...] | None = None
    """Every mesh the URDF names, resolved (`robot.mesh_dirs` included), for the recording; a
    missing one has no path. None: the recording resolves them itself, without `mesh_dirs`."""

    @functools.cached_property
    def compiled_plant(self) -> tuple[mujoco.MjModel, mujoco.MjModel]:
        """The plant's (saturated, twin) MuJoCo models, compiled once for every run of this
        experiment."""
        return compile_plant(self.plant, saturated=True), compile_plant(self.plant, saturated=False)

    @property
    def timestep(self) -> float:
        return self.plant.timestep

    @property
    def control_period(self) -> float:
        """[s] between control steps: `control_every` x the plant's step."""
        return self.control_every * self.plant.timestep
