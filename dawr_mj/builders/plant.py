"""The plant and the controller's model of one scenario: wall, MuJoCo description, parity, model.

The plant (MuJoCo) and the model (Pinocchio) come from one URDF; a load-time parity check compares
the unperturbed model with the plant, and the scenario's deliberate perturbations (`model:`) are
applied to the controller's copy afterwards.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import NamedTuple

import mujoco
import numpy as np

from dawr_mj.builders.friction import (
    check_lugre_step,
    controller_friction,
    joint_friction,
    plant_friction,
)
from dawr_mj.builders.robot import Robot
from dawr_mj.errors import ModelParityError, Problem, ScenarioError
from dawr_mj.plant.friction import FrictionLaw, LuGre, MujocoJointFriction
from dawr_mj.plant.mujoco_plant import PlantDescription, WallContact, compile_plant
from dawr_mj.robot.model import ParityReport, RobotModel, parity, require_parity
from dawr_mj.spec.schema import Scenario


class PlantAndModel(NamedTuple):
    """The plant's side and the controller's side of one run."""

    description: PlantDescription
    """What MuJoCo compiles: URDF, step, integrator, effort limits, wall, joint friction, payload."""
    friction: FrictionLaw
    """The plant's friction law (`plant.friction`)."""
    parity: ParityReport
    """The unperturbed model (payload included) against MuJoCo at load time."""
    model: RobotModel
    """The controller's model: `model.mass_scale` applied, an unknown payload left out."""
    friction_estimate: FrictionLaw
    """The controller's F_hat (eq. 9)."""


def build_plant(scenario: Scenario, robot: Robot) -> PlantAndModel:
    """The plant's description and friction, checked against Pinocchio, and the controller's model."""
    plant_spec = scenario.plant
    wall = _wall(scenario, robot)
    params = joint_friction(scenario, robot)
    friction = plant_friction(scenario, robot, params)
    mujoco_friction = isinstance(friction, MujocoJointFriction)
    description = PlantDescription(
        urdf=robot.urdf,
        timestep=plant_spec.timestep,
        integrator=plant_spec.integrator,
        effort_limit=robot.effort_limit,
        joint_limits=plant_spec.joint_limits,
        wall=wall,
        robot=robot.description,
        joint_damping=params.viscous if mujoco_friction else None,
        joint_frictionloss=params.coulomb if mujoco_friction else None,
        payload=robot.payload,
        balance_inertia=scenario.robot.balance_inertia,
    )
    nominal, mj_model = _compile(description, robot)
    if isinstance(friction, LuGre):
        check_lugre_step(friction, np.diag(nominal.inertia(robot.q0)), plant_spec.timestep, robot.file)
    report = parity(nominal, mj_model)
    hint = _balanced_hint(mj_model, robot, report) if description.balance_inertia else None
    require_parity(report, scenario.model.parity_tolerance, what=str(robot.urdf), hint=hint)
    return PlantAndModel(
        description=description,
        friction=friction,
        parity=report,
        model=_controller_model(scenario, robot, nominal),
        friction_estimate=controller_friction(scenario, robot, params),
    )


def _wall(scenario: Scenario, robot: Robot) -> WallContact | None:
    """`plant.wall` with a unit normal, on a link of the robot; None without a wall."""
    w = scenario.plant.wall
    if w is None:
        return None
    normal = np.asarray(w.normal, dtype=float)
    normal = normal / np.abs(normal).max()  # first: the norm of (1e300, 1e300, 0) overflows
    return WallContact(
        point=np.asarray(w.point, dtype=float),
        normal=normal / np.linalg.norm(normal),
        stiffness=w.stiffness,
        damping=w.damping,
        body=robot.link(w.end_effector.body, "plant.wall.end_effector.body"),
        sphere_center=np.asarray(w.end_effector.point, dtype=float),
        sphere_radius=w.end_effector.radius,
    )


def _compile(description: PlantDescription, robot: Robot):
    """The unperturbed Pinocchio model (payload included) and the MuJoCo model, same joint order."""
    urdf, names = robot.urdf, robot.names
    try:
        nominal = RobotModel(robot.description, payload=robot.payload)
        mj_model = compile_plant(description, saturated=True)
    except ValueError as exc:  # Pinocchio's or MuJoCo's own refusal of the description
        reason = "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
        allowed = _unbalanced(robot, reason) or f"a URDF Pinocchio and MuJoCo both load ({reason})"
        raise ScenarioError([Problem(robot.file, robot.source, str(urdf), allowed)]) from None
    mj_names = [mj_model.joint(i).name for i in range(mj_model.njnt)]
    if nominal.joint_names != names or mj_names != names:
        raise ModelParityError(
            f"{urdf}: joint order differs: URDF {names}, Pinocchio {nominal.joint_names}, MuJoCo {mj_names}"
        )
    return nominal, mj_model


def _unbalanced(robot: Robot, reason: str) -> str | None:
    """What to say when MuJoCo refuses a link's inertia for breaking A + B >= C (its principal
    moments), which `robot.balance_inertia` lets it fix; None for any other refusal."""
    if "balanceinertia" not in reason:
        return None
    named = re.search(r"Element name '([^']*)'", reason)
    link = named.group(1) if named else None
    moments = _principal_moments(robot).get(link) if link else None
    which = f"link '{link}'" if link else "a link"
    if moments is not None:
        which += f" (principal moments {', '.join(f'{m:.3g}' for m in moments)} kg m^2)"
    return (
        f"{which} breaks the triangle inequality of inertia (A + B >= C), which MuJoCo refuses; "
        "set robot.balance_inertia: true to let MuJoCo adjust it (the parity check will then report "
        "the difference from Pinocchio's model, which keeps the URDF's inertia)"
    )


def _principal_moments(robot: Robot) -> dict[str, np.ndarray]:
    """Link name -> the principal moments [kg m^2] (ascending) of its URDF inertia tensor."""
    moments = {}
    for link in ET.fromstring(robot.description.xml).iter("link"):
        inertia = link.find("inertial/inertia")
        if inertia is None:
            continue
        i = {k: float(inertia.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array(
            [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
        )
        moments[link.get("name", "")] = np.linalg.eigvalsh(tensor)
    return moments


def _balanced_hint(mj_model: mujoco.MjModel, robot: Robot, report: ParityReport) -> str | None:
    """The parity refusal's advice when MuJoCo balanced some links' inertia (`robot.balance_inertia`):
    which links, from what to what, and the tolerance that would let the run go on."""
    urdf = _principal_moments(robot)
    changed = []
    for b in range(1, mj_model.nbody):
        name = mj_model.body(b).name
        if name not in urdf:
            continue
        plant = np.sort(mj_model.body_inertia[b])
        if np.abs(plant - urdf[name]).max() > 1e-9 * np.abs(urdf[name]).max():  # not round-off
            moments = ", ".join(f"{m:.3g}" for m in urdf[name])
            changed.append(f"'{name}' ({moments} -> {plant.mean():.3g} kg m^2)")
    if not changed:
        return None
    suggested = float(f"{report.worst * 1.1:.2g}")  # >= worst: 2-digit rounding moves it < 5 %
    links = "link" if len(changed) == 1 else "links"
    return (
        f"robot.balance_inertia made MuJoCo replace the principal moments of {links} {', '.join(changed)} "
        "by their mean, while Pinocchio keeps the URDF's; to run with plant and model differing that "
        f"much set model.parity_tolerance: {suggested:g} (or more), or correct the URDF's inertias"
    )


def _controller_model(scenario: Scenario, robot: Robot, nominal: RobotModel) -> RobotModel:
    """The model the controller uses: the nominal one unless `model.mass_scale` != 1 or the
    payload is unknown to the controller (then a copy, scaled and with the known payload only)."""
    payload = robot.payload
    perturbed = scenario.model.mass_scale != 1.0 or (payload is not None and not payload.known)
    if not perturbed:
        return nominal
    known_payload = payload if payload is not None and payload.known else None
    return RobotModel(robot.description, mass_scale=scenario.model.mass_scale, payload=known_payload)
