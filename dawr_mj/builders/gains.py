"""The PID gains of section 5 from `controller.gains`, per output, checked against Assumptions 1, 2."""

from __future__ import annotations

import numpy as np

from dawr_mj.control.gains import PidGains, check_assumptions
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.robot.model import RobotModel
from dawr_mj.spec.schema import GainsSpec, Scenario
from dawr_mj.spec.sizes import per_joint


def build_gains(scenario: Scenario, output, model: RobotModel, q0: np.ndarray) -> PidGains:
    """Acceleration-level kp, kd, ki, (m,) each, for the m outputs of `output`.

    `level: frequency` places the poles (`PidGains.from_poles`); `level: force` divides the
    paper's K_P, K_D, K_I by the output's inertia at q0 (eqs. 35, 42); `level: acceleration`
    takes them as they are. Gains that overflow or break an assumption are a ScenarioError.
    """
    g = scenario.controller.gains
    gains = _gains(g, output, model, q0, file=scenario.source)
    acceleration_gains = np.concatenate([gains.kp, gains.kd, gains.ki])
    if not np.all(np.isfinite(acceleration_gains)):  # e.g. wn = 1e300: wn^3 overflows
        raise ScenarioError(
            [
                Problem(
                    scenario.source,
                    "controller.gains",
                    g.model_dump(exclude_none=True),
                    "gains whose acceleration-level kp, kd, ki are finite numbers; these overflow",
                )
            ]
        )
    violations = check_assumptions(gains)
    if violations:
        raise ScenarioError(
            [Problem(scenario.source, "controller.gains", g.model_dump(), v.describe(output.names))
             for v in violations]
        )
    return gains


def _gains(g: GainsSpec, output, model: RobotModel, q0: np.ndarray, *, file: str) -> PidGains:
    m = len(output.names)

    def po(value, field):
        return per_joint(value, m, file=file, field=field)

    if g.level == "frequency":
        return PidGains.from_poles(
            po(g.wn, "controller.gains.wn"),
            po(g.zeta, "controller.gains.zeta"),
            po(g.integral_pole, "controller.gains.integral_pole"),
        )
    kp, kd, ki = (
        po(g.kp, "controller.gains.kp"),
        po(g.kd, "controller.gains.kd"),
        po(g.ki, "controller.gains.ki"),
    )
    if g.level == "force":
        return PidGains.from_force_level(kp, kd, ki, output.inertia(model, q0))
    return PidGains(kp, kd, ki)
