"""Anti-windup compensators, one module each, selectable by name from a scenario.

Each built-in law's module declares it (`LAW = BuiltIn(...)`, `dawr_mj.compensators.declaration`);
`COMPENSATORS` is every built-in's class by name, in their declared rank.
"""

from __future__ import annotations

from dawr_mj.compensators.backcalc import BackCalculation
from dawr_mj.compensators.base import Compensator, LoopFacts, StepSignals
from dawr_mj.compensators.clamp import IntegratorClamp
from dawr_mj.compensators.conditional import ConditionalIntegration
from dawr_mj.compensators.daw import DynamicAntiWindup
from dawr_mj.compensators.declaration import BuiltIn, LawParams, builtin_laws
from dawr_mj.compensators.mraw import ModelRecoveryAntiWindup
from dawr_mj.compensators.none import NoCompensator

COMPENSATORS: dict[str, type[Compensator]] = {name: law.law for name, law in builtin_laws().items()}

__all__ = [
    "COMPENSATORS",
    "BackCalculation",
    "BuiltIn",
    "Compensator",
    "ConditionalIntegration",
    "DynamicAntiWindup",
    "IntegratorClamp",
    "LawParams",
    "LoopFacts",
    "ModelRecoveryAntiWindup",
    "NoCompensator",
    "StepSignals",
    "builtin_laws",
]
