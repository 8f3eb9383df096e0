"""Conditional integration: the integrator holds while integrating would deepen the saturation."""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, StepSignals
from dawr_mj.compensators.declaration import BuiltIn


class ConditionalIntegration(Compensator):
    """Eq. (8) with xi chosen to stop the integrator, per output j:

        x_c,j' = 0     if  a_j e_j < 0,       a = J_y M(q)^-1 (u - sat(u))  (excess_accel)
        x_c,j' = e_j   otherwise

    Why this sign: u contains -K_I x_c (eq. 9, C_c = -ki), so integrating e_j moves the commanded
    output acceleration by -ki_j e_j dt. The saturation withheld the output acceleration a_j
    (a_j > 0: the command asked for more than the actuator delivered). The integrator pushes the
    command further past the limit exactly when -ki_j e_j has the sign of a_j, i.e. a_j e_j < 0;
    unsaturated (a = 0) or with the error pulling back out of saturation it integrates as usual.
    For one joint a_j has the sign of u - sat(u), and the rule is ros2 control_toolbox's
    CONDITIONAL_INTEGRATION (freeze when saturated and error * command > 0, its error = -e).

    Discretised with the step-k values: x_c+ = x_c + h e_k where the rule lets it integrate.
    """

    name = "conditional"
    needs_excess_accel = True

    def advance(self, s: StepSignals) -> np.ndarray:
        integrate = s.excess_accel * s.e >= 0.0
        return s.x_c + s.h * np.where(integrate, s.e, 0.0)


LAW = BuiltIn(
    ConditionalIntegration, rank=30,
    description="Conditional integration: hold x_c while integrating e would deepen the saturation.",
    colour=(0, 158, 115),  # bluish green (Okabe-Ito)
    line_style="--",
    marker="^",
)
