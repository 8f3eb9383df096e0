"""Anti-windup compensators, one class each, selectable by name from a scenario."""

from __future__ import annotations

from dawr_mj.compensators.base import Compensator, StepSignals
from dawr_mj.compensators.daw import DynamicAntiWindup
from dawr_mj.compensators.none import NoCompensator

COMPENSATORS: dict[str, type[Compensator]] = {
    cls.name: cls for cls in (NoCompensator, DynamicAntiWindup)
}

__all__ = ["COMPENSATORS", "Compensator", "DynamicAntiWindup", "NoCompensator", "StepSignals"]
