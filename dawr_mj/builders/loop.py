"""How long the loop runs: plant steps, the control period in plant steps, the traces' memory."""

from __future__ import annotations

from typing import NamedTuple

from dawr_mj.sim.trace import require_memory
from dawr_mj.spec.rules import control_steps
from dawr_mj.spec.schema import Scenario


class LoopSize(NamedTuple):
    steps: int
    """Plant steps of the run: duration / plant.timestep, rounded."""
    control_every: int
    """Plant steps per control step: controller.period / plant.timestep."""


def loop_size(scenario: Scenario, *, nv: int, m: int) -> LoopSize:
    """The run's steps, once its traces (every compensator's row and the twin's) are known to fit
    in memory; `consistency_problems` has checked that there are >= 2 and the period is whole."""
    steps = scenario.duration / scenario.plant.timestep
    # before int(): a duration of 1e300 steps is refused here, not by an OverflowError or by numpy
    require_memory(scenario, steps, rows=len(scenario.compensators) + 1, nv=nv, m=m)
    return LoopSize(int(round(steps)), control_steps(scenario.control_period, scenario.plant.timestep))
