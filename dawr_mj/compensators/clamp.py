"""Integrator clamping: the controller state is kept inside a fixed box."""

from __future__ import annotations

import numpy as np

from dawr_mj.compensators.base import Compensator, LoopFacts, StepSignals, per_output
from dawr_mj.compensators.declaration import BuiltIn, LawParams, PerOutputPositive
from dawr_mj.control.gains import PidGains


class IntegratorClamp(Compensator):
    """Eq. (8) with xi that keeps x_c in [-L, L], per output j:

        x_c,j+ = clip(x_c,j + h e_j, -L_j, L_j)

    (the integrator runs as without compensation, eq. 33, inside the box). Discretised with the
    step-k error like the other laws; the clip acts on the advanced state.

    Default L: see `default_limit`.
    """

    name = "clamp"

    def __init__(self, gains: PidGains, rows: int, *, limit: np.ndarray | float):
        super().__init__(gains, rows)
        self.limit = per_output(limit, gains, "limit")
        """L per output [output units x s], (m,)."""

    @classmethod
    def from_params(cls, facts: LoopFacts, rows: int, **params: np.ndarray) -> IntegratorClamp:
        limit = params.pop("limit", None)
        return cls(facts.gains, rows, limit=default_limit(facts) if limit is None else limit, **params)

    def advance(self, s: StepSignals) -> np.ndarray:
        return np.clip(s.x_c + s.h * s.e, -self.limit, self.limit)


class ClampParams(LawParams):
    limit: PerOutputPositive | None = None
    """[output units x s]; default: the x_c whose integral term alone demands the actuator limit."""


LAW = BuiltIn(
    IntegratorClamp, rank=50, description="The integrator state clamped to [-limit, limit] per output.",
    params=ClampParams,
    colour=(230, 159, 0),  # orange (Okabe-Ito)
    marker="D",
)


def default_limit(facts: LoopFacts) -> np.ndarray:
    """L_j = min over actuators i of effort_i / (ki_j |F_ji|), F = facts.accel_to_force: (m,).

    The integral term of eq. (9) is -ki_j x_c,j times F_j (one output acceleration unit costs F_j
    in actuator force). At |x_c,j| = L_j that term alone demands some actuator's whole limit, so
    any further integration is pure windup, while every constant disturbance the actuator can
    hold (|d| <= effort) stays within reach of the integrator. For the slider, L = effort / (M ki)
    (position) and effort k_e / (M ki) (force); on an arm F is taken at the initial configuration.
    """
    gains = facts.gains
    coupling = np.abs(facts.accel_to_force) * gains.ki[:, None]
    with np.errstate(divide="ignore"):
        per_actuator = np.where(coupling > 0.0, facts.effort_limit[None, :] / coupling, np.inf)
    limit = per_actuator.min(axis=1)
    if not np.all(np.isfinite(limit)):
        raise ValueError("an output moves no actuator (accel_to_force has a zero row); give the limit")
    return limit
