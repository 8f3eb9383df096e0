"""Turn a validated `Scenario` into the objects of one run: plant, model, controller, reference."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.friction import CoulombViscous, NoFriction
from dawr_mj.gains import PidGains, check_assumptions
from dawr_mj.model import RobotModel, parity, require_parity
from dawr_mj.outputs import JointPositions, WallForce
from dawr_mj.plant import PlantDescription, WallContact, compile_plant
from dawr_mj.reference import PrefilteredStep
from dawr_mj.disturbance import JointForce
from dawr_mj.controller import NormalFormController
from dawr_mj.robots import resolve_urdf
from dawr_mj.scenario import Scenario

PARITY_TOLERANCE = 1e-8


@dataclass
class Experiment:
    """Everything a run needs, built once from a scenario."""

    scenario: Scenario
    model: RobotModel
    plant: PlantDescription
    output: JointPositions | WallForce
    controller: NormalFormController
    gains: PidGains
    plant_friction: CoulombViscous | NoFriction
    reference: PrefilteredStep
    disturbances: list[JointForce]
    q0: np.ndarray
    steps: int
    release_time: float | None

    @property
    def timestep(self) -> float:
        return self.plant.timestep


def per_joint(value, n: int, *, file: str, field: str) -> np.ndarray:
    """A scalar (same for every joint) or a list of exactly n values -> (n,)."""
    array = np.array(value, dtype=float, ndmin=1)
    if array.size == 1:
        return np.full(n, float(array[0]))
    if array.size != n:
        raise ScenarioError([Problem(file, field, value, f"one value, or a list of {n} (one per joint)")])
    return array


def build(scenario: Scenario) -> Experiment:
    file = scenario.source
    urdf = resolve_urdf(name=scenario.robot.name, urdf=scenario.robot.urdf, base_dir=scenario.base_dir, file=file)
    model = RobotModel(urdf)
    nv = model.nv
    names = model.joint_names

    def pj(value, field):
        return per_joint(value, nv, file=file, field=field)

    if scenario.robot.effort_limit is not None:
        limit = pj(scenario.robot.effort_limit, "robot.effort_limit")
    else:
        limit = np.asarray(model.model.effortLimit, dtype=float).copy()
        if np.any(limit <= 0) or not np.all(np.isfinite(limit)):
            raise ScenarioError([Problem(file, "robot.effort_limit", None, "the URDF has no usable effort limits; give them here")])
    limit = limit * scenario.robot.effort_scale
    q0 = pj(scenario.robot.initial_q, "robot.initial_q") if scenario.robot.initial_q is not None else np.zeros(nv)

    plant_spec = scenario.plant
    wall = None
    if plant_spec.wall is not None:
        w = plant_spec.wall
        if w.end_effector.body not in [model.model.frames[i].name for i in range(model.model.nframes)]:
            bodies = sorted({model.model.frames[i].name for i in range(model.model.nframes)} - {"universe"})
            raise ScenarioError([Problem(file, "plant.wall.end_effector.body", w.end_effector.body, f"one of the robot's links: {', '.join(bodies)}")])
        normal = np.asarray(w.normal, dtype=float)
        wall = WallContact(
            point=np.asarray(w.point, dtype=float),
            normal=normal / np.linalg.norm(normal),
            stiffness=w.stiffness,
            damping=w.damping,
            body=w.end_effector.body,
            sphere_center=np.asarray(w.end_effector.point, dtype=float),
            sphere_radius=w.end_effector.radius,
        )
    description = PlantDescription(
        urdf=urdf,
        timestep=plant_spec.timestep,
        integrator=plant_spec.integrator,
        effort_limit=limit,
        joint_limits=plant_spec.joint_limits,
        wall=wall,
    )
    require_parity(parity(model, compile_plant(description, saturated=True)), PARITY_TOLERANCE, what=str(urdf))

    friction = plant_spec.friction
    if friction.law == "eq4":
        plant_friction = CoulombViscous(pj(friction.coulomb, "plant.friction.coulomb"), pj(friction.viscous, "plant.friction.viscous"))
    else:
        plant_friction = NoFriction()
    estimate = scenario.controller.friction_estimate
    if estimate is None:
        controller_friction = plant_friction
    else:
        controller_friction = CoulombViscous(
            pj(estimate.coulomb, "controller.friction_estimate.coulomb"),
            pj(estimate.viscous, "controller.friction_estimate.viscous"),
        )

    if scenario.controller.output == "force":
        w = plant_spec.wall
        try:
            output = WallForce(model, body=w.end_effector.body, point=np.asarray(w.end_effector.point), normal=np.asarray(w.normal), stiffness=w.stiffness)
        except ValueError as exc:
            raise ScenarioError([Problem(file, "controller.output", "force", str(exc))]) from None
        y0 = np.zeros(1)
    else:
        output = JointPositions(names)
        y0 = q0.copy()
    m = len(output.names)

    g = scenario.controller.gains
    def po(value, field):
        return per_joint(value, m, file=file, field=field)
    kp, kd, ki = po(g.kp, "controller.gains.kp"), po(g.kd, "controller.gains.kd"), po(g.ki, "controller.gains.ki")
    if g.level == "force":
        gains = PidGains.from_force_level(kp, kd, ki, output.inertia(model, q0))
    else:
        gains = PidGains(kp, kd, ki)
    violations = check_assumptions(gains)
    if violations:
        raise ScenarioError([
            Problem(file, "controller.gains", g.model_dump(), v.describe(output.names))
            for v in violations
        ])

    ref = scenario.reference
    reference = PrefilteredStep(initial=y0, step=po(ref.step, "reference.step"), a1=ref.prefilter.a1, a0=ref.prefilter.a0)

    disturbances = []
    for i, dist in enumerate(scenario.disturbances):
        if dist.joint not in names:
            raise ScenarioError([Problem(file, f"disturbances.{i}.joint", dist.joint, f"one of the robot's joints: {', '.join(names)}")])
        disturbances.append(JointForce(names.index(dist.joint), dist.value, dist.start, dist.end))

    release = scenario.metrics.release_time
    if release is None and scenario.disturbances:
        release = max(d.end for d in scenario.disturbances)

    steps = int(round(scenario.duration / plant_spec.timestep))
    controller = NormalFormController(model, output, gains, controller_friction)
    return Experiment(
        scenario=scenario,
        model=model,
        plant=description,
        output=output,
        controller=controller,
        gains=gains,
        plant_friction=plant_friction,
        reference=reference,
        disturbances=disturbances,
        q0=q0,
        steps=steps,
        release_time=release,
    )
