"""From a scenario's `compensators:` entry to a law object, with the loop facts it needs."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from dawr_mj.compensators.base import Compensator, LoopFacts
from dawr_mj.compensators.registry import building, resolve_law
from dawr_mj.control.gains import PidGains
from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.robot.model import RobotModel
from dawr_mj.spec.schema import Scenario
from dawr_mj.spec.sizes import per_joint


class _Limits(Protocol):
    @property
    def effort_limit(self) -> np.ndarray:
        """(nu,) actuator limits [N or N m]."""


class LoopSource(Protocol):
    """What the factory reads of a built run; `dawr_mj.build.Experiment` is one."""

    @property
    def scenario(self) -> Scenario:
        """The scenario, for its `compensators:` entries."""

    @property
    def model(self) -> RobotModel:
        """The controller's model, for M(q0)."""

    @property
    def output(self) -> Any:
        """The controlled output: `names` (m of them) and `joint_accel(q, a_y)`."""

    @property
    def gains(self) -> PidGains:
        """The PID gains, (m,) each."""

    @property
    def q0(self) -> np.ndarray:
        """(nv,) initial joint positions [m or rad]."""

    @property
    def plant(self) -> _Limits:
        """The plant's description, for its effort limits."""

    @property
    def control_period(self) -> float:
        """[s] between control steps: the step the laws advance with."""


def accel_to_force(model: RobotModel, output: Any, q0: np.ndarray) -> np.ndarray:
    """(m, nv): row j = M(q0) J_y^-1 e_j, the actuator forces a unit acceleration of output j
    demands at q0 (one `joint_accel` per unit output acceleration; eq. 9's M J_y^-1 factor)."""
    m = len(output.names)
    inertia = model.inertia(q0)
    return np.array([inertia @ np.atleast_1d(output.joint_accel(q0, unit)) for unit in np.eye(m)])


def loop_facts(exp: LoopSource) -> LoopFacts:
    """Limits, M(q0) J_y^-1 per output (`accel_to_force`) and the control period (the step the
    laws advance with)."""
    rows = accel_to_force(exp.model, exp.output, exp.q0)
    return LoopFacts(exp.gains, exp.plant.effort_limit, rows, exp.control_period)


def make_compensator(exp: LoopSource, name: str, rows: int) -> Compensator:
    """The law `name` with the scenario's parameters for it (its defaults if it is not listed).

    Per-output parameters (a number, or one per output) become (m,) arrays; a value the law
    refuses (a ValueError, or a TypeError for a parameter it does not take) is a ScenarioError
    naming `compensators.INDEX`. A user law (compensators.registry) is found the same way in
    every process: by its `class:` path if the entry has one, else by name; anything else its
    `from_params` or `__init__` raises, `SystemExit` too, is that problem as well (`building`).
    """
    scenario = exp.scenario
    spec = scenario.compensator_spec(name)
    listed = scenario.compensator_names
    where = f"compensators.{listed.index(name)}" if name in listed else "compensators"
    m = len(exp.output.names)
    params = {
        key: per_joint(value, m, file=scenario.source, field=f"{where}.{key}")
        for key, value in spec.model_dump(exclude={"name", "law_class"}).items()
        if value is not None
    }
    try:
        law = resolve_law(name, getattr(spec, "law_class", None))
        facts = loop_facts(exp)
        with building(name, law):
            return law.from_params(facts, rows, **params)
    except (ValueError, TypeError) as exc:
        value = spec.model_dump(by_alias=True)
        raise ScenarioError([Problem(scenario.source, where, value, str(exc))]) from None
