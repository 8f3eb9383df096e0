"""dawr_mj: dynamic anti-windup experiments on robot arms, MuJoCo as the plant, Pinocchio as the model.

The public names load on first use (PEP 562): `import dawr_mj` and the command line's `--help`
stay fast, and MuJoCo, Pinocchio and numba are imported only by what needs them.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what type checkers and editors see; at run time `__getattr__` imports these
    from dawr_mj.build import Experiment, build
    from dawr_mj.compensators import (
        COMPENSATORS,
        BackCalculation,
        Compensator,
        ConditionalIntegration,
        DynamicAntiWindup,
        IntegratorClamp,
        NoCompensator,
    )
    from dawr_mj.compensators.registry import register_compensator
    from dawr_mj.errors import DawrError, ModelParityError, Problem, ScenarioError, SimulationDiverged
    from dawr_mj.expectations import Check, evaluate
    from dawr_mj.friction import CoulombViscous, LuGre, MujocoJointFriction, NoFriction
    from dawr_mj.gains import PidGains, check_assumptions
    from dawr_mj.loop import run_rows, simulate, simulate_points
    from dawr_mj.metrics import METRICS, compute_metrics
    from dawr_mj.model import RobotModel
    from dawr_mj.outcome import ScenarioOutcome
    from dawr_mj.outputs import JointPositions, Output, WallForce
    from dawr_mj.payload import Payload
    from dawr_mj.robots import known_robots
    from dawr_mj.row_batch import RowBatch, batch_key
    from dawr_mj.run import run_scenario
    from dawr_mj.scenario import Scenario, load_scenario, validate_scenario
    from dawr_mj.sweep import plan_sweep, run_sweep
    from dawr_mj.sweep_spec import SweepSpec, load_sweep
    from dawr_mj.tables import traces_long, traces_table
    from dawr_mj.task_space import TaskSpacePose, TaskSpaceWallForce
    from dawr_mj.trace import RunResult, Trace
    from dawr_mj.urdf import RobotDescription, load_description

__version__ = "0.1.0"

__all__ = [
    "COMPENSATORS",
    "METRICS",
    "BackCalculation",
    "Check",
    "Compensator",
    "ConditionalIntegration",
    "CoulombViscous",
    "DawrError",
    "DynamicAntiWindup",
    "Experiment",
    "IntegratorClamp",
    "JointPositions",
    "LuGre",
    "ModelParityError",
    "MujocoJointFriction",
    "NoCompensator",
    "NoFriction",
    "Output",
    "Payload",
    "PidGains",
    "Problem",
    "RobotDescription",
    "RobotModel",
    "RowBatch",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "ScenarioOutcome",
    "SimulationDiverged",
    "SweepSpec",
    "TaskSpacePose",
    "TaskSpaceWallForce",
    "Trace",
    "WallForce",
    "batch_key",
    "build",
    "check_assumptions",
    "compute_metrics",
    "evaluate",
    "known_robots",
    "load_description",
    "load_scenario",
    "load_sweep",
    "plan_sweep",
    "register_compensator",
    "run_rows",
    "run_scenario",
    "run_sweep",
    "simulate",
    "simulate_points",
    "traces_long",
    "traces_table",
    "validate_scenario",
]

_HOMES = {
    "build": ("Experiment", "build"),
    "compensators": (
        "COMPENSATORS", "BackCalculation", "Compensator", "ConditionalIntegration", "DynamicAntiWindup",
        "IntegratorClamp", "NoCompensator",
    ),
    "compensators.registry": ("register_compensator",),
    "errors": ("DawrError", "ModelParityError", "Problem", "ScenarioError", "SimulationDiverged"),
    "expectations": ("Check", "evaluate"),
    "friction": ("CoulombViscous", "LuGre", "MujocoJointFriction", "NoFriction"),
    "gains": ("PidGains", "check_assumptions"),
    "loop": ("run_rows", "simulate", "simulate_points"),
    "metrics": ("METRICS", "compute_metrics"),
    "model": ("RobotModel",),
    "outcome": ("ScenarioOutcome",),
    "outputs": ("JointPositions", "Output", "WallForce"),
    "payload": ("Payload",),
    "robots": ("known_robots",),
    "row_batch": ("RowBatch", "batch_key"),
    "run": ("run_scenario",),
    "scenario": ("Scenario", "load_scenario", "validate_scenario"),
    "sweep": ("plan_sweep", "run_sweep"),
    "sweep_spec": ("SweepSpec", "load_sweep"),
    "tables": ("traces_long", "traces_table"),
    "task_space": ("TaskSpacePose", "TaskSpaceWallForce"),
    "trace": ("RunResult", "Trace"),
    "urdf": ("RobotDescription", "load_description"),
}
_HOME = {name: f"{__name__}.{module}" for module, names in _HOMES.items() for name in names}
"""Each public name -> the module that defines it."""


def __getattr__(name: str):
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # found once; later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


class _Package(types.ModuleType):
    """The package's module type: importing the submodule `dawr_mj.build` must not replace the
    public function `dawr_mj.build` (the import system sets each submodule on its package)."""

    def __setattr__(self, name: str, value) -> None:
        if name in _HOME and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
