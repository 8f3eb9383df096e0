"""Making the rows of a batched simulation (`dawr_mj.sim.row_batch.RowBatch`), and running them.

`rows_of` makes one experiment's rows (a row per compensator and the twin); `stack_points` those of
several points with equal `batch_key`s: the scenario with the fields of `STACKABLE` blanked out,
the values a batch carries per row. `simulate` and `simulate_points` make the rows and step them
(`dawr_mj.sim.loop.run_rows`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import fields, is_dataclass

import mujoco
import numpy as np

from dawr_mj.builders.laws import make_compensator
from dawr_mj.compensators import COMPENSATORS, Compensator
from dawr_mj.control.actuation import DirectActuation
from dawr_mj.control.controller import NormalFormController
from dawr_mj.conventions import TWIN
from dawr_mj.plant.friction import stack_rows
from dawr_mj.robot.model import RobotModel, RowModels, inertial_signature
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.loop import run_rows
from dawr_mj.sim.progress import Progress
from dawr_mj.sim.row_batch import RowBatch
from dawr_mj.sim.trace import RunResult, require_memory

PLANT_FRICTION = tuple(f"plant.friction.{name}" for name in (
    "coulomb", "viscous", "stiction", "stribeck_velocity", "bristle_stiffness", "bristle_damping"))
ESTIMATE = ("controller.friction_estimate", "model.friction_scale")
GAINS = ("controller.gains",)
LIMITS = ("robot.effort_limit", "robot.effort_scale")
"""Per-row in MuJoCo's model; shared only where the loop itself saturates (`_loop_saturates`)."""
MODEL = ("model.mass_scale", "robot.payload.mass", "robot.payload.radius", "robot.payload.known")
"""Per-row in the controller's model (and a payload's in MuJoCo's); shared where the output reads
the model (`_output_reads_model`). Whether there is a payload is shared: it adds a body to MuJoCo's
model, and a batch's models must have one layout."""
DISTURBANCES = ("disturbances.*.value", "disturbances.*.force", "disturbances.*.torque")
"""Per-row in the plant's forces; their windows (and so the release) are shared."""
STACKABLE = PLANT_FRICTION + ESTIMATE + GAINS + LIMITS + MODEL + DISTURBANCES
"""Scenario fields whose values may differ between the points of one batch, each carried per row."""


def stackable(key: str) -> bool:
    """Whether a dotted scenario key is (or lies inside) a `STACKABLE` field: points that differ
    only there may share a batch (where the experiment allows: `batch_key` decides)."""
    parts = key.split(".")
    for field in STACKABLE:
        pattern = field.split(".")
        if len(parts) >= len(pattern) and all(p == "*" and q.isdigit() or p == q
                                              for p, q in zip(pattern, parts, strict=False)):
            return True
    return False


def _loop_saturates(experiment: Experiment) -> bool:
    """Whether the loop applies the effort limits itself (the scale policy, drive dynamics) rather
    than leaving the clamp to each row's MuJoCo model."""
    actuation = experiment.actuation
    return not (isinstance(actuation, DirectActuation) and actuation.saturation.policy == "clip")


def _output_reads_model(experiment: Experiment) -> bool:
    """Whether the output's own computations read the controller's model (task space: M)."""
    return not (experiment.output.is_joint_position or experiment.scenario.controller.output == "force")


def batch_key(experiment: Experiment) -> str:
    """16 hex digits naming what a point shares with the others of its batch: its scenario with
    the `STACKABLE` fields left out (those where the loop cannot carry them per row put back), and
    the kinds of its friction laws. Points with equal keys may be rows of one simulation."""
    document = experiment.scenario.model_dump(mode="json")
    shared = list(STACKABLE)
    if _loop_saturates(experiment):
        shared = [key for key in shared if key not in LIMITS]
    if _output_reads_model(experiment):
        shared = [key for key in shared if key not in MODEL]
    for key in shared:
        _drop(document, key.split("."))
    laws = (experiment.plant_friction, experiment.controller.friction)
    document["kinds"] = [type(law).__name__ for law in laws]
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def _drop(document, path: list[str]) -> None:
    """Remove the field at `path` (dotted keys; `*` for every item of a list) from `document`."""
    head, *rest = path
    if head == "*" and isinstance(document, list):
        for item in document:
            _drop(item, rest)
        return
    if not isinstance(document, dict) or head not in document:
        return
    if rest:
        _drop(document[head], rest)
    else:
        del document[head]


def rows_of(exp: Experiment, labels: list[str], saturated: list[bool], *,
       plant_models: list[mujoco.MjModel] | None = None) -> RowBatch:
    """One experiment's rows: labels (rows,) compensator names (rows of one law adjacent),
    saturated (rows,) False for a twin row; plant_models: a MuJoCo model per row for rows
    whose plants differ (`plant.compile_plant` of a variant of `exp.plant`), by default the
    experiment's own."""
    labels, saturated = list(labels), list(saturated)
    return make_rows(exp, [exp], labels, saturated, np.zeros(len(labels), dtype=int), plant_models)

def make_rows(base, points, labels, saturated, row_point, plant_models, *, signatures=None) -> RowBatch:
    """The rows `labels` (saturated ones first) of `points`, row r of point `row_point[r]`, with the
    laws, gains, controller models and friction of each row."""
    n_sat = sum(saturated)
    if saturated != [True] * n_sat + [False] * (len(labels) - n_sat):
        raise ValueError("saturated rows come before the twin rows (the plant orders them so)")
    row_exps = [points[p] for p in row_point]
    model, controller = _controller(base, points, row_point)
    gains = np.stack([np.stack([e.gains.kp, e.gains.kd, e.gains.ki]) for e in row_exps])
    return RowBatch(
        base=base, points=points, labels=labels, saturated=saturated, row_point=np.asarray(row_point),
        laws=_laws(points, labels, saturated, row_point, signatures if signatures is not None else {}),
        gains=gains, controller=controller,
        model=model, plant_friction=stack_rows([e.plant_friction for e in row_exps]),
        plant_models=plant_models,
        q0=np.stack([np.asarray(e.q0, dtype=float) for e in row_exps]),
    )


def stack_points(points: list[Experiment], compensators: list[str]) -> RowBatch:
    """The rows of several points with equal `batch_key`s, each point running `compensators` and
    its twin. Rows are ordered by law (the twins, which run `none`, last), then by the law's
    parameters, then by point, so that each law object works on adjacent rows."""
    keys = {batch_key(exp) for exp in points}
    if len(keys) > 1:
        raise ValueError("the points differ in more than the fields a batch carries per row (batch_key)")
    labels, saturated, row_point = [], [], []
    signatures: dict[tuple, object] = {}
    for name, is_saturated in [*((name, True) for name in compensators), ("none", False)]:
        by_law: dict[object, list[int]] = {}
        for p in range(len(points)):
            by_law.setdefault(_signature(signatures, points, p, name, is_saturated), []).append(p)
        for group in by_law.values():
            labels += [name if is_saturated else TWIN] * len(group)
            saturated += [is_saturated] * len(group)
            row_point += group
    plant_models = [points[p].compiled_plant[0 if is_saturated else 1]
                    for p, is_saturated in zip(row_point, saturated, strict=True)]
    if len(points) == 1:
        plant_models = None  # the experiment's own two models
    return make_rows(points[0], points, labels, saturated, np.asarray(row_point), plant_models,
                          signatures=signatures)


def _law(exp: Experiment, name: str, is_saturated: bool, rows: int = 1) -> Compensator:
    """The law object of `name` for `rows` rows of `exp` (twin rows run `none`); one row: a probe
    whose attributes say which points' rows may share one object (`_law_signature`)."""
    if is_saturated:
        return make_compensator(exp, name, rows)
    return COMPENSATORS["none"](exp.gains, rows)


def _signature(signatures: dict, points, p: int, name: str, is_saturated: bool) -> object:
    """`_law_signature` of law `name` for point p, computed once per (point, law) into `signatures`."""
    probe = (p, name, is_saturated)
    if probe not in signatures:
        signatures[probe] = _law_signature(_law(points[p], name, is_saturated))
    return signatures[probe]


def _laws(points, labels, saturated, row_point, signatures: dict) -> list[tuple[Compensator, slice]]:
    """One law object per run of adjacent rows with the same law and equal parameters (twin rows
    run `none`), each working on a slice of the rows (views, no copies). A law's rows must be
    adjacent. `signatures`: those already computed (`_signature`)."""
    runs: list[tuple[object, list[int]]] = []
    for r, (label, is_saturated) in enumerate(zip(labels, saturated, strict=True)):
        name = label if is_saturated else "none"
        key = (name, is_saturated, _signature(signatures, points, int(row_point[r]), name, is_saturated))
        if runs and runs[-1][0] == key:
            runs[-1][1].append(r)
        elif any(k == key for k, _ in runs):
            raise ValueError("rows of one compensator must be adjacent")
        else:
            runs.append((key, [r]))
    laws = []
    for (name, is_saturated, _), rows in runs:
        exp = points[row_point[rows[0]]]
        laws.append((_law(exp, name, is_saturated, len(rows)), slice(rows[0], rows[-1] + 1)))
    return laws


def _law_signature(law: Compensator) -> object:
    """What makes two fresh one-row law objects behave alike: their class and every attribute
    but the rows' count (arrays by value). An attribute it cannot compare makes the law unique."""
    return (type(law).__qualname__, _canonical({k: v for k, v in vars(law).items() if k != "rows"}))


_unique = itertools.count()
"""Tokens for values `_canonical` cannot compare: each is unequal to every other (an `id` could be
reused once its object is gone)."""


def _canonical(value):
    if isinstance(value, np.ndarray):
        return ("array", value.shape, str(value.dtype), value.tobytes())
    if isinstance(value, dict):
        return tuple(sorted((str(k), _canonical(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return tuple(_canonical(v) for v in value)
    if is_dataclass(value) and not isinstance(value, type):
        return (type(value).__qualname__, tuple(_canonical(getattr(value, f.name)) for f in fields(value)))
    if value is None or isinstance(value, (bool, int, float, str, np.generic)):
        return value
    return ("object", next(_unique))


def _controller(base: Experiment, points: list[Experiment], row_point: np.ndarray):
    """The controller's model per row (one `RobotModel` if every row's is alike) and eq. (9)'s
    controller with it and each row's friction estimate."""
    if len(points) == 1:
        return base.model, base.controller
    distinct: dict[bytes, int] = {}
    models: list[RobotModel] = []
    point_model = []
    for exp in points:
        signature = inertial_signature(exp.model)
        if signature not in distinct:
            distinct[signature] = len(models)
            models.append(exp.model)
        point_model.append(distinct[signature])
    row_model = np.asarray(point_model)[row_point]
    model = models[0] if len(models) == 1 else RowModels(models, row_model)
    estimate = stack_rows([points[p].controller.friction for p in row_point])
    return model, NormalFormController(model, base.output, base.gains, estimate)


def simulate(exp, compensators: list[str] | None = None, *, progress: Progress | None = None) -> RunResult:
    """Run the scenario's compensators (or `compensators`) and the twin; return all traces.
    `progress` (see `run_rows`) is told the simulated time as the run goes."""
    return simulate_points([exp], compensators, progress=progress)[0]


def simulate_points(experiments: list, compensators: list[str] | None = None, *,
                    progress: Progress | None = None) -> list[RunResult]:
    """Run several points (experiments with equal `row_batch.batch_key`s) as rows of one batch,
    each with its compensators (default the first's scenario's) and its twin; one `RunResult` per
    point, the same traces as each point run alone."""
    first = experiments[0]
    names = list(compensators or first.scenario.compensator_names)
    # `build` checked the scenario's own list; `compare` may ask for more rows
    require_memory(first.scenario, first.steps, rows=(len(names) + 1) * len(experiments), nv=first.model.nv,
                   m=len(first.output.names))
    batch = stack_points(list(experiments), names)
    return batch.results(run_rows(batch, progress=progress))
