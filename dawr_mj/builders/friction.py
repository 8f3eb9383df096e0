"""Friction from `plant.friction`: the plant's law, and the controller's estimate F_hat (eq. 9)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dawr_mj.builders.robot import Robot
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.plant.friction import CoulombViscous, FrictionLaw, LuGre, MujocoJointFriction, NoFriction
from dawr_mj.spec.schema import DEFAULT_SMOOTHING_VELOCITY, FrictionEstimate, Scenario


class JointFriction(NamedTuple):
    """Eq. (4)'s parameters of `plant.friction`, per joint."""

    coulomb: np.ndarray
    """f_c, (nv,) [N or N m]."""
    viscous: np.ndarray
    """sigma_2, (nv,) [N s/m or N m s/rad]."""


def joint_friction(scenario: Scenario, robot: Robot) -> JointFriction:
    """`plant.friction.coulomb` and `.viscous` sized to the robot's joints."""
    friction = scenario.plant.friction
    return JointFriction(
        robot.per_joint(friction.coulomb, "plant.friction.coulomb"),
        robot.per_joint(friction.viscous, "plant.friction.viscous"),
    )


def plant_friction(scenario: Scenario, robot: Robot, params: JointFriction) -> FrictionLaw:
    """The plant's friction law from `plant.friction` (f_c, sigma_2 already per joint)."""
    friction, (coulomb, viscous) = scenario.plant.friction, params
    if friction.law == "eq4":
        return CoulombViscous(coulomb, viscous)
    if friction.law == "mujoco":
        return MujocoJointFriction(coulomb, viscous)
    if friction.law == "lugre":
        pj = robot.per_joint
        stiction = coulomb if friction.stiction is None else pj(friction.stiction, "plant.friction.stiction")
        if np.any(coulomb + stiction <= 0):
            allowed = "LuGre needs coulomb > 0 or stiction > 0 on every joint (eq. 3)"
            problem = Problem(scenario.source, "plant.friction.coulomb", friction.coulomb, allowed)
            raise ScenarioError([problem])
        return LuGre(
            coulomb,
            stiction,
            pj(friction.stribeck_velocity, "plant.friction.stribeck_velocity"),
            pj(friction.bristle_stiffness, "plant.friction.bristle_stiffness"),
            pj(friction.bristle_damping, "plant.friction.bristle_damping"),
            viscous,
        )
    return NoFriction()


def controller_friction(scenario: Scenario, robot: Robot, params: JointFriction) -> FrictionLaw:
    """F_hat of eq. (9): `controller.friction_estimate`, else eq. (4) with the plant's f_c and
    sigma_2 (exact for `eq4`; for LuGre its steady state without the Stribeck bump; the same
    numbers MuJoCo's frictionloss / damping use); times `model.friction_scale`."""
    estimate, (coulomb, viscous) = scenario.controller.friction_estimate, params
    if estimate is not None:
        # a parameter the estimate leaves out is the plant's, not zero
        field = "controller.friction_estimate."
        law = CoulombViscous(
            coulomb if estimate.coulomb is None else robot.per_joint(estimate.coulomb, field + "coulomb"),
            viscous if estimate.viscous is None else robot.per_joint(estimate.viscous, field + "viscous"),
            _smoothing_velocity(estimate, robot),
        )
    elif scenario.plant.friction.law == "none":
        return NoFriction()
    else:
        law = CoulombViscous(coulomb, viscous)
    return law.scaled(scenario.model.friction_scale) if scenario.model.friction_scale != 1.0 else law


def _smoothing_velocity(estimate: FrictionEstimate, robot: Robot) -> np.ndarray | None:
    """v_s per joint for `shape: tanh`; None (eq. 4's exact sgn) for `shape: sign`."""
    if estimate.shape == "sign":
        return None
    v_s = DEFAULT_SMOOTHING_VELOCITY if estimate.smoothing_velocity is None else estimate.smoothing_velocity
    return robot.per_joint(v_s, "controller.friction_estimate.smoothing_velocity")


def check_lugre_step(law: LuGre, inertia: np.ndarray, h: float, file: str) -> None:
    """Refuse bristles too stiff or too damped for the step: the bristle spring against the joint's
    inertia M_jj(q0) rings at sqrt(sigma_0 / M_jj), and its damping is applied explicitly, so
    h sqrt(sigma_0 / M_jj) < 1 and h sigma_1 / M_jj < 1 (conservative bounds for stability)."""
    problems = []
    for name, value, bound in (
        ("bristle_stiffness", law.stiffness, inertia / h**2),
        ("bristle_damping", law.damping, inertia / h),
    ):
        if np.any(value >= bound):
            problems.append(
                Problem(
                    file,
                    f"plant.friction.{name}",
                    [float(v) for v in value],
                    f"below {[float(f'{b:.3g}') for b in bound]} per joint for the step h = {h} s "
                    "(or a smaller plant.timestep)",
                )
            )
    if problems:
        raise ScenarioError(problems)
