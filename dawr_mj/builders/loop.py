"""How long the loop runs: plant steps, the control period in plant steps, the traces' memory."""

from __future__ import annotations

from typing import NamedTuple

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.scenario import Scenario, control_steps
from dawr_mj.trace import GIB, memory_budget, trace_bytes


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


def require_memory(scenario: Scenario, steps: float, *, rows: int, nv: int, m: int) -> None:
    """Refuse a run whose traces (`trace.trace_bytes`) would exceed `trace.memory_budget()`,
    before anything is allocated: a ScenarioError naming `duration`, the estimate and the remedies."""
    need, budget = trace_bytes(steps, rows, nv, m), memory_budget()
    if need <= budget:
        return
    timestep = scenario.plant.timestep
    longest = budget / trace_bytes(1, rows, nv, m) * timestep
    raise ScenarioError(
        [
            Problem(
                scenario.source,
                "duration",
                scenario.duration,
                f"the traces would need about {need / GIB:.3g} GiB "
                f"({steps:.3g} steps x {rows} rows x {nv} joints), "
                f"above the memory budget of {budget / GIB:.3g} GiB (min(8 GiB, 60 % of physical memory)); "
                f"shorten the duration (at most {longest:.4g} s at plant.timestep {timestep:g} s), "
                "lengthen plant.timestep or run fewer compensators",
            )
        ]
    )
