"""Anti-windup compensators, one class each, selectable by name from a scenario."""

from __future__ import annotations

from dawr_mj.compensators.backcalc import BackCalculation
from dawr_mj.compensators.base import Compensator, LoopFacts, StepSignals
from dawr_mj.compensators.clamp import IntegratorClamp
from dawr_mj.compensators.conditional import ConditionalIntegration
from dawr_mj.compensators.daw import DynamicAntiWindup
from dawr_mj.compensators.mraw import ModelRecoveryAntiWindup
from dawr_mj.compensators.none import NoCompensator

COMPENSATORS: dict[str, type[Compensator]] = {
    cls.name: cls
    for cls in (
        NoCompensator,
        DynamicAntiWindup,
        ConditionalIntegration,
        BackCalculation,
        IntegratorClamp,
        ModelRecoveryAntiWindup,
    )
}

__all__ = [
    "COMPENSATORS",
    "BackCalculation",
    "Compensator",
    "ConditionalIntegration",
    "DynamicAntiWindup",
    "IntegratorClamp",
    "LoopFacts",
    "ModelRecoveryAntiWindup",
    "NoCompensator",
    "StepSignals",
]
