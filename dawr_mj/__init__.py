"""dawr_mj: dynamic anti-windup experiments on robot arms, MuJoCo as the plant, Pinocchio as the model."""

from __future__ import annotations

from dawr_mj.build import Experiment, build
from dawr_mj.compensators import COMPENSATORS, Compensator, DynamicAntiWindup, NoCompensator
from dawr_mj.errors import DawrError, ModelParityError, Problem, ScenarioError, SimulationDiverged
from dawr_mj.gains import PidGains, check_assumptions
from dawr_mj.metrics import METRICS, compute_metrics
from dawr_mj.run import ScenarioOutcome, run_scenario
from dawr_mj.scenario import Scenario, load_scenario, validate_scenario
from dawr_mj.simulate import simulate
from dawr_mj.sweep import run_sweep
from dawr_mj.sweep_spec import SweepSpec, load_sweep
from dawr_mj.trace import RunResult, Trace

__version__ = "0.1.0"

__all__ = [
    "COMPENSATORS",
    "METRICS",
    "Compensator",
    "DawrError",
    "DynamicAntiWindup",
    "Experiment",
    "ModelParityError",
    "NoCompensator",
    "PidGains",
    "Problem",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "ScenarioOutcome",
    "SimulationDiverged",
    "SweepSpec",
    "Trace",
    "build",
    "check_assumptions",
    "compute_metrics",
    "load_scenario",
    "load_sweep",
    "run_scenario",
    "run_sweep",
    "simulate",
    "validate_scenario",
]
