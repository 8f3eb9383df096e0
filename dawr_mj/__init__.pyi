"""The public names of `dawr_mj`, each written once: here, as the import of its home module.

Type checkers and editors read this stub (`A as A` is how a stub says A is re-exported); at run
time `dawr_mj/__init__.py` reads the same lines (with `ast`) and imports a name's module the first
time the name is used (PEP 562).
"""

from dawr_mj.analysis.expectations import Check as Check
from dawr_mj.analysis.expectations import evaluate as evaluate
from dawr_mj.analysis.metrics import METRICS as METRICS
from dawr_mj.analysis.metrics import compute_metrics as compute_metrics
from dawr_mj.analysis.outcome import ScenarioOutcome as ScenarioOutcome
from dawr_mj.builders.experiment import build as build
from dawr_mj.builders.rows import batch_key as batch_key
from dawr_mj.builders.rows import rows_of as rows_of
from dawr_mj.builders.rows import simulate as simulate
from dawr_mj.builders.rows import simulate_points as simulate_points
from dawr_mj.compensators import COMPENSATORS as COMPENSATORS
from dawr_mj.compensators import BackCalculation as BackCalculation
from dawr_mj.compensators import Compensator as Compensator
from dawr_mj.compensators import ConditionalIntegration as ConditionalIntegration
from dawr_mj.compensators import DynamicAntiWindup as DynamicAntiWindup
from dawr_mj.compensators import IntegratorClamp as IntegratorClamp
from dawr_mj.compensators import NoCompensator as NoCompensator
from dawr_mj.compensators.registry import register_compensator as register_compensator
from dawr_mj.control.gains import PidGains as PidGains
from dawr_mj.control.gains import check_assumptions as check_assumptions
from dawr_mj.control.outputs import JointPositions as JointPositions
from dawr_mj.control.outputs import Output as Output
from dawr_mj.control.outputs import WallForce as WallForce
from dawr_mj.control.task_space import TaskSpacePose as TaskSpacePose
from dawr_mj.control.task_space import TaskSpaceWallForce as TaskSpaceWallForce
from dawr_mj.errors import DawrError as DawrError
from dawr_mj.errors import ModelParityError as ModelParityError
from dawr_mj.errors import Problem as Problem
from dawr_mj.errors import ScenarioError as ScenarioError
from dawr_mj.errors import SimulationDiverged as SimulationDiverged
from dawr_mj.plant.friction import CoulombViscous as CoulombViscous
from dawr_mj.plant.friction import LuGre as LuGre
from dawr_mj.plant.friction import MujocoJointFriction as MujocoJointFriction
from dawr_mj.plant.friction import NoFriction as NoFriction
from dawr_mj.robot.model import RobotModel as RobotModel
from dawr_mj.robot.payload import Payload as Payload
from dawr_mj.robot.registry import known_robots as known_robots
from dawr_mj.robot.urdf import RobotDescription as RobotDescription
from dawr_mj.robot.urdf import load_description as load_description
from dawr_mj.runners.run import run_scenario as run_scenario
from dawr_mj.runners.sweep.runner import plan_sweep as plan_sweep
from dawr_mj.runners.sweep.runner import run_sweep as run_sweep
from dawr_mj.runners.sweep.spec import SweepSpec as SweepSpec
from dawr_mj.runners.sweep.spec import load_sweep as load_sweep
from dawr_mj.sim.experiment import Experiment as Experiment
from dawr_mj.sim.loop import run_rows as run_rows
from dawr_mj.sim.row_batch import RowBatch as RowBatch
from dawr_mj.sim.tables import traces_long as traces_long
from dawr_mj.sim.tables import traces_table as traces_table
from dawr_mj.sim.trace import RunResult as RunResult
from dawr_mj.sim.trace import Trace as Trace
from dawr_mj.spec.loading import load_scenario as load_scenario
from dawr_mj.spec.loading import validate_scenario as validate_scenario
from dawr_mj.spec.schema import Scenario as Scenario

__version__: str
