"""Back-calculation (tracking) anti-windup: the integrator is pulled back by the excess command."""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, LoopFacts, StepSignals, per_output
from dawr_mj.compensators.declaration import BuiltIn, LawParams, PerOutputPositive
from dawr_mj.control.gains import PidGains


class BackCalculation(Compensator):
    """Eq. (8) with xi = -(excess) / (ki T_t), per output j:

        x_c,j' = e_j + [J_y M(q)^-1 (u - sat(u))]_j / (ki_j T_t,j)

    For one joint at force level this is K_I x_c' = K_I e + (u - sat(u)) / T_t: the textbook
    I' = K_I e_c + (sat(u) - u) / T_t for the integral term I = -K_I x_c that u contains (eq. 9)
    and the error e_c = -e. Dividing by M turns the force excess into the output acceleration
    the saturation withheld, `excess_accel`, and K_I into ki. While saturated x_c relaxes with
    time constant T_t towards the value at which u sits on the limit.

    T_t defaults to sqrt(T_i T_d) = sqrt(K_D / K_I) = sqrt(kd / ki) (Astrom and Hagglund's rule,
    ros2 control_toolbox's default for back-calculation).

    Discretised with the step-k values: x_c+ = x_c + h (e_k + excess_k / (ki T_t)). The tracking
    loop's multiplier per step is 1 - h / T_t, so T_t must exceed h / 2.
    """

    name = "backcalc"
    needs_excess_accel = True

    def __init__(self, gains: PidGains, rows: int, *, tracking_time: np.ndarray | float | None = None):
        super().__init__(gains, rows)
        if tracking_time is None:
            tracking_time = np.sqrt(gains.kd / gains.ki)
        self.tracking_time = per_output(tracking_time, gains, "tracking_time")
        """T_t per output [s], (m,)."""

    @classmethod
    def from_params(cls, facts: LoopFacts, rows: int, **params: np.ndarray) -> BackCalculation:
        law = cls(facts.gains, rows, **params)
        if np.any(law.tracking_time <= facts.timestep / 2):
            raise ValueError(
                f"tracking_time {law.tracking_time.tolist()} [s] must exceed h / 2 = "
                f"{facts.timestep / 2:g} s, or the discrete tracking loop diverges "
                "(its multiplier per step is 1 - h / T_t)"
            )
        return law

    def advance(self, s: StepSignals) -> np.ndarray:
        return s.x_c + s.h * (s.e + s.excess_accel / (self.gains.ki * self.tracking_time))


class BackcalcParams(LawParams):
    tracking_time: PerOutputPositive | None = None
    """T_t [s] per output; default sqrt(kd / ki) (= sqrt(T_i T_d))."""


LAW = BuiltIn(
    BackCalculation, rank=40, description="Back-calculation (tracking) anti-windup.", params=BackcalcParams,
    colour=(204, 121, 167),  # reddish purple (Okabe-Ito)
    line_style="--",
    marker="v",
)
