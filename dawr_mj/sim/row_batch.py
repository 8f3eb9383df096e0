"""The rows of one batched simulation, as plain data: which law and which point each row runs,
and the parameters that may differ between rows.

The loop (`dawr_mj.sim.loop.run_rows`) steps a `RowBatch`; `dawr_mj.builders.rows` makes them. One
scenario's run is a batch of one point: a row per compensator and the unsaturated twin
(`rows_of`). A sweep's points that share everything but a few parameters are one batch too
(`stack_points`): every point's rows, each with its own values of

    the plant's MuJoCo model        a payload's mass, effort limits, MuJoCo's joint friction
    the plant's friction law        eq. (4) or LuGre parameters, (rows, nv)
    the controller's model          Pinocchio, grouped by distinct model (`model.RowModels`)
    the friction estimate           eq. (4) parameters, (rows, nv)
    the PID gains                   (rows, 3, m)
    each law's parameters           one law object per group of rows whose laws are equal

and the rest (robot, step, duration, output, reference, disturbances, sensing, drives) shared.
Everything a row computes depends only on its own values, so a point's traces are the same to
the bit in a batch of many points as alone (tested on every shipped sweep).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dawr_mj.compensators import Compensator
from dawr_mj.control.controller import NormalFormController
from dawr_mj.plant.disturbances import EndEffectorWrench, JointForce
from dawr_mj.plant.friction import FrictionLaw
from dawr_mj.robot.model import RobotModel, RowModels
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.trace import RunResult, Trace


@dataclass
class RowBatch:
    """The rows of one simulation (see the module docstring). Row r runs `labels[r]` (saturated
    rows first, then the twins) for point `row_point[r]`, whose experiment is `points[...]`."""

    base: Experiment
    """What every row shares: robot, step, duration, output, reference, disturbances, sensing,
    drives (the first point's)."""
    points: list[Experiment]
    labels: list[str]
    saturated: list[bool]
    row_point: np.ndarray
    laws: list[tuple[Compensator, slice]]
    """One law object per run of adjacent rows that run the same law with equal parameters."""
    gains: np.ndarray
    """(rows, 3, m): kp, kd, ki of every row."""
    controller: NormalFormController
    """Eq. (9) with each row's model and friction estimate."""
    model: RobotModel | RowModels
    """The controller's model of each row (M^-1 of eq. 18's input)."""
    plant_friction: FrictionLaw
    """The plant's friction law, each row's parameters."""
    plant_models: list[mujoco.MjModel] | None
    """Each row's MuJoCo model; None: the base experiment's (saturated rows, twin rows)."""
    q0: np.ndarray
    """(rows, nv): each row's initial joint positions [rad or m], its point's `q0` (the plant
    starts there at rest; a perturbed copy of a point starts elsewhere, `dawr_mj.analysis.sensitivity`)."""

    @property
    def row_disturbances(self) -> list[list[JointForce]]:
        """Each row's joint-force windows (its point's)."""
        return [self.points[p].disturbances for p in self.row_point]

    @property
    def row_wrenches(self) -> list[list[EndEffectorWrench]]:
        """Each row's end-effector pushes (its point's)."""
        return [self.points[p].wrenches for p in self.row_point]

    @property
    def rows(self) -> int:
        return len(self.labels)

    def results(self, traces: list[Trace]) -> list[RunResult]:
        """The traces of `run_rows` (row order) as one `RunResult` per point, in point order."""
        results = []
        for p, exp in enumerate(self.points):
            rows = [r for r in range(self.rows) if self.row_point[r] == p]
            twin = next(traces[r] for r in rows if not self.saturated[r])
            results.append(RunResult(
                scenario=exp.scenario,
                traces={traces[r].label: traces[r] for r in rows if self.saturated[r]},
                twin=twin,
                release_time=exp.release_time,
                timestep=exp.timestep,
            ))
        return results
