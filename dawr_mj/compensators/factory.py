"""From a scenario's `compensators:` entry to a law object, with the loop facts it needs."""

from __future__ import annotations

import numpy as np

from dawr_mj.build import Experiment, per_joint
from dawr_mj.compensators import COMPENSATORS
from dawr_mj.compensators.base import Compensator, LoopFacts
from dawr_mj.errors import Problem, ScenarioError


def loop_facts(exp: Experiment) -> LoopFacts:
    """Limits, M(q0) J_y^-1 per output (one `joint_accel` per unit output acceleration) and the
    control period (the step the laws advance with)."""
    m = len(exp.output.names)
    inertia = exp.model.inertia(exp.q0)
    rows = [inertia @ np.atleast_1d(exp.output.joint_accel(exp.q0, unit)) for unit in np.eye(m)]
    return LoopFacts(exp.gains, exp.plant.effort_limit, np.array(rows), exp.control_period)


def make_compensator(exp: Experiment, name: str, rows: int) -> Compensator:
    """The law `name` with the scenario's parameters for it (its defaults if it is not listed).

    Per-output parameters (a number, or one per output) become (m,) arrays; a value the law
    refuses is a ScenarioError naming `compensators.INDEX`.
    """
    scenario = exp.scenario
    spec = scenario.compensator_spec(name)
    listed = scenario.compensator_names
    where = f"compensators.{listed.index(name)}" if name in listed else "compensators"
    m = len(exp.output.names)
    params = {
        key: per_joint(value, m, file=scenario.source, field=f"{where}.{key}")
        for key, value in spec.model_dump(exclude={"name"}).items()
        if value is not None
    }
    try:
        return COMPENSATORS[name].from_params(loop_facts(exp), rows, **params)
    except ValueError as exc:
        raise ScenarioError([Problem(scenario.source, where, spec.model_dump(), str(exc))]) from None
