"""Points as rows of one simulation (`dawr_mj.sim.row_batch`): a batch of points that differ in the
fields a batch carries per row gives every point the numbers it gets alone, to the bit."""

import math
from pathlib import Path

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import STACKABLE, batch_key, simulate, simulate_points, stack_points, stackable
from dawr_mj.runners.sweep.runner import run_points
from dawr_mj.runners.sweep.spec import load_sweep, prepare_job
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, paper_document

FIELDS = ("q", "qd", "y", "dy", "u", "sat_u", "x_c", "x_aw", "d", "f_wall")
LAWS = ["none", "daw", "conditional", "backcalc", "clamp"]

# one point per stackable field of the slider, each with a value unlike the paper's
VARIANTS = {
    "paper": [],
    "plant Coulomb": ["plant.friction.coulomb=12.5"],
    "plant viscous": ["plant.friction.viscous=70.0"],
    "effort limit": ["robot.effort_limit=115.0"],
    "effort scale": ["robot.effort_scale=0.9"],
    "model mass": ["model.mass_scale=1.5"],
    "model friction": ["model.friction_scale=0.5"],
    "gains": ["controller.gains={level: force, kp: 800.0, kd: 400.0, ki: 3000.0}"],
    "estimate": ["controller.friction_estimate={coulomb: 20.0, viscous: 40.0}"],
    "disturbance": ["disturbances.0.value=80.0"],
}


def _slider(overrides: list[str], duration: float = 5.0):
    doc = paper_document()
    doc["duration"] = duration
    doc["compensators"] = LAWS
    return build(validate_scenario(doc, file="t.yaml", overrides=overrides))


def _assert_same(together, alone) -> None:
    assert together.traces.keys() == alone.traces.keys()
    for label in [*alone.traces, None]:
        a = together.twin if label is None else together.traces[label]
        b = alone.twin if label is None else alone.traces[label]
        assert (a.status, a.diverged_at, a.reason) == (b.status, b.diverged_at, b.reason), label
        for field in FIELDS:
            assert np.array_equal(getattr(a, field), getattr(b, field)), (label, field)


@pytest.mark.slow
def test_a_batch_of_points_gives_each_the_numbers_it_gets_alone():
    experiments = [_slider(overrides) for overrides in VARIANTS.values()]
    assert len({batch_key(exp) for exp in experiments}) == 1
    together = simulate_points(experiments)
    for name, exp, result in zip(VARIANTS, experiments, together, strict=True):
        assert result.scenario is exp.scenario
        _assert_same(result, simulate(exp))
        assert np.any(result.traces["none"].u != result.traces["none"].sat_u), name  # each saturates
    # and they do differ: each variant's none row is its own
    finals = {float(result.traces["none"].q[-1, 0]) for result in together}
    assert len(finals) == len(VARIANTS)


@pytest.mark.slow
def test_payloads_of_other_masses_and_knowledge_share_a_batch():
    payloads = ["{mass: 1.0, known: false, body: carriage}", "{mass: 2.0, known: false, body: carriage}",
                "{mass: 2.0, known: true, body: carriage}",
                "{mass: 2.0, known: true, body: carriage, radius: 0.1}"]
    experiments = [_slider([f"robot.payload={payload}"]) for payload in payloads]
    assert len({batch_key(exp) for exp in experiments}) == 1
    for result, exp in zip(simulate_points(experiments), experiments, strict=True):
        _assert_same(result, simulate(exp))
    assert batch_key(_slider([])) != batch_key(experiments[0])  # a payload adds a body to MuJoCo's model


def test_equal_laws_share_one_object_and_unequal_ones_do_not():
    paper, limit, gains = (_slider(VARIANTS[name]) for name in ("paper", "effort limit", "gains"))
    batch = stack_points([paper, limit, gains], ["daw", "clamp"])

    def sizes(law_name: str) -> list[int]:
        return [rows.stop - rows.start for law, rows in batch.laws if law.name == law_name]

    assert sizes("daw") == [2, 1]  # daw reads the gains only: paper and limit share one object
    assert sizes("clamp") == [1, 1, 1]  # the clamp's limit follows the effort limit and the gains
    assert sizes("none") == [2, 1]  # the twins, by gains
    assert batch.rows == 3 * 3
    assert batch.labels[-3:] == ["unsaturated"] * 3 and not any(batch.saturated[-3:])
    assert sorted(batch.row_point[-3:]) == [0, 1, 2]


@pytest.mark.slow
def test_a_point_that_diverges_leaves_the_others_as_they_are_alone():
    wild = _slider(["controller.gains={level: acceleration, kp: 1.0e12, kd: 1.0e9, ki: 1.0e12}",
                    "robot.effort_limit=1.0e9"], duration=4.5)
    calm = _slider([], duration=4.5)
    together = simulate_points([calm, wild, calm])
    assert together[1].traces["none"].status == "diverged"
    _assert_same(together[1], simulate(wild))
    for result in (together[0], together[2]):
        _assert_same(result, simulate(calm))
        assert result.traces["none"].status == "ok"


@pytest.mark.parametrize("override", [
    "duration=4.0", "sensing.delay=2", "reference.step=0.05", "disturbances.0.end=3.0",
    "plant.friction.law=lugre", "actuation.rate_limit=5000.0", "plant.timestep=0.0005",
])
def test_points_that_differ_elsewhere_get_their_own_batch(override):
    paper, other = _slider([]), _slider([override])
    assert batch_key(paper) != batch_key(other)
    with pytest.raises(ValueError, match="batch_key"):
        stack_points([paper, other], ["daw"])


def test_limits_are_shared_where_the_loop_saturates_itself():
    """With the scale policy the loop, not MuJoCo, applies the limits: they join the key."""
    base = ["plant.saturation={policy: scale}"]
    assert batch_key(_slider(base)) != batch_key(_slider([*base, "robot.effort_limit=140.0"]))
    assert batch_key(_slider(base)) == batch_key(_slider([*base, "plant.friction.coulomb=12.5"]))


def test_model_fields_are_shared_where_the_output_reads_the_model():
    """A task-space output computes with the controller's M: its model fields join the key."""
    force_wall = load_scenario(SCENARIOS / "panda_force_wall.yaml")
    heavier = load_scenario(SCENARIOS / "panda_force_wall.yaml", ["model.mass_scale=1.2"])
    assert batch_key(build(force_wall)) != batch_key(build(heavier))
    push = load_scenario(SCENARIOS / "panda_push.yaml")
    pushed_heavier = load_scenario(SCENARIOS / "panda_push.yaml", ["model.mass_scale=1.2"])
    assert batch_key(build(push)) == batch_key(build(pushed_heavier))


def _schema_has(schema: dict, node: dict, path: list[str]) -> bool:
    """Whether the JSON schema `node` (refs resolved in `schema`) has a field at `path`."""
    if "$ref" in node:
        return _schema_has(schema, schema["$defs"][node["$ref"].split("/")[-1]], path)
    if not path:
        return True
    for key in ("anyOf", "oneOf", "allOf"):
        if any(_schema_has(schema, option, path) for option in node.get(key, [])):
            return True
    head, *rest = path
    if head == "*":
        return "items" in node and _schema_has(schema, node["items"], rest)
    return head in node.get("properties", {}) and _schema_has(schema, node["properties"][head], rest)


def test_a_key_is_stackable_when_it_is_or_lies_inside_a_stackable_field():
    for key in ("plant.friction.coulomb", "controller.gains", "controller.gains.kd", "disturbances.0.value",
                "robot.payload.mass", "model.mass_scale"):
        assert stackable(key), key
    for key in ("plant.friction", "plant.friction.law", "disturbances.0.end", "disturbances.x.value",
                "robot.payload", "sensing.delay", "duration", "controller"):
        assert not stackable(key), key


def test_every_stackable_field_is_a_field_of_the_scenario_schema():
    from dawr_mj.spec.schema import Scenario

    schema = Scenario.model_json_schema()
    for key in STACKABLE:
        assert _schema_has(schema, schema, key.split(".")), key
    assert not _schema_has(schema, schema, ["plant", "friction", "coulomb_typo"])


def _canonical(point_rows):
    return [[(row.compensator, row.status, row.error,
              None if row.metrics is None else
              {k: "nan" if isinstance(v, float) and math.isnan(v) else v for k, v in row.metrics.items()})
             for row in rows] for rows in point_rows]


SWEEPS = sorted((SCENARIOS / "sweeps").glob("*.yaml"))
ROBUSTNESS = [p for p in SWEEPS if p.stem.startswith("robustness")]
"""The sweeps over sensors and drives: every point a simulation of its own."""
STACKED = [p for p in SWEEPS if p not in ROBUSTNESS]
"""The sweeps over stackable fields (friction, masses, limits): their points batch."""


def _three_points(path: Path):
    """The sweep's job, three of its points (first, middle, last) and their batch keys."""
    spec = load_sweep(path)
    job = prepare_job(spec)
    points = spec.points()
    chosen = [points[0], points[len(points) // 2], points[-1]]
    return spec, job, chosen, [batch_key(build(job.scenario(point))) for point in chosen]


def _assert_together_is_alone(job, chosen) -> None:
    together = run_points(job, chosen)
    alone = [run_points(job, [point])[0] for point in chosen]
    assert _canonical(together) == _canonical(alone)
    assert all(row.status == "ok" for rows in together for row in rows[:2])


@pytest.mark.slow
@pytest.mark.parametrize("path", STACKED, ids=[p.stem for p in STACKED])
def test_every_shipped_sweep_over_stackable_fields_gives_the_same_rows_batched_as_point_by_point(path: Path):
    """Three points of each such sweep: one batch, whose rows equal their rows run one by one."""
    spec, job, chosen, keys = _three_points(path)
    assert all(stackable(key) for key in spec.axis_keys) and len(set(keys)) == 1
    _assert_together_is_alone(job, chosen)


@pytest.mark.parametrize("path", ROBUSTNESS, ids=[p.stem for p in ROBUSTNESS])
def test_the_robustness_sweeps_points_do_not_batch(path: Path):
    """Sensing and drives differ per point: three points, three batch keys (so each its own
    simulation, which `run_points` then runs alone: the test below)."""
    spec, _, _, keys = _three_points(path)
    assert not all(stackable(key) for key in spec.axis_keys) and len(set(keys)) == 3


@pytest.mark.slow
def test_points_of_their_own_run_together_give_the_rows_they_give_alone():
    """A robustness sweep's first and last points asked for together: two simulations, whose rows
    are those of each point run alone."""
    _, job, chosen, keys = _three_points(SCENARIOS / "sweeps" / "robustness_position_delay.yaml")
    assert len(set(keys)) == 3
    _assert_together_is_alone(job, chosen[::2])
