"""The batched loop against the plain oracle (`tests/oracle_loop.py`), on every kind of scenario.

Equal bit for bit wherever the arithmetic is the same. The one place it is not: from
`BATCH_SOLVE_ROWS` saturated rows on, M^-1 (u - sat(u)) is one batched Pinocchio solve, which
orders its floating-point operations differently (about 1e-14 relative per solve); those cases
are compared to a stated tolerance instead, and the chaotic closed loop lets the difference grow
over the run.
"""

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import rows_of, simulate
from dawr_mj.robot.model import BATCH_SOLVE_ROWS
from dawr_mj.sim.loop import run_rows
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, paper_document
from tests.oracle_loop import simulate_oracle

FIELDS = ("q", "qd", "y", "dy", "y_d", "x_c", "x_aw", "u", "sat_u", "f_wall", "d")

FORCE_SHORT = ["duration=2.5", "disturbances.0.end=2.0"]
"""Sec. 5.2 with the push cut to [1, 2) s: the wall, the saturation and the release in 25,000
steps of 0.1 ms (the oracle steps in Python: the paper's 6 s push takes a minute)."""

# (scenario, overrides): each covers a feature of the loop; the runs are cut short
CASES = {
    "joint output, eq. (4) friction, joint force": ("paper_position", ["duration=4.5"]),
    "control period 4 h (zero-order hold)": ("paper_position", ["duration=4.5", "controller.period=0.004"]),
    "wall contact, force output (sec. 5.2)": ("paper_force", FORCE_SHORT),
    "force output, period 5 h": ("paper_force", [*FORCE_SHORT, "controller.period=0.0005"]),
    "7-DOF arm, end-effector push": (
        "panda_push", ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2"]
    ),
    "LuGre plant friction, perturbed model": (
        "panda_push_uncertain", ["duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2"]
    ),
    "MuJoCo friction law": (
        "panda_push",
        ["duration=1.0", "disturbances.0.start=0.3", "disturbances.0.end=0.8", "plant.friction.law=mujoco"],
    ),
    "arm against a wall, joint output": ("panda_wall", ["duration=3.5"]),
    "task-space force output": (
        "panda_force_wall",
        ["duration=1.8", "disturbances.0.end=1.7", "compensators=[none, daw, conditional]"],
    ),
    "task-space pose output, exact discrete form": ("panda_step", ["duration=1.0",
        "controller.output=task_pose", "controller.task={discrete: true}",
        "controller.gains={level: frequency, wn: 20.0, zeta: 1.0, integral_pole: 0.5}",
        "reference={kind: prefiltered_step, step: [0.05, 0.0, -0.05, 0.0, 0.0, 0.0], "
        "prefilter: {a1: 40.0, a0: 400.0}}"]),
    "payload unknown to the model": ("ur5_payload", ["duration=2.0", "robot.payload.known=false"]),
    "sensing: encoder, noise, filtered velocity, delay": ("paper_position", ["duration=4.5",
        "sensing={encoder_counts: 20000, position_noise: 1.0e-4, delay: 2, "
        "velocity: {source: filtered_difference, cutoff_hz: 40.0}}"]),
    "sensing: noisy, delayed wall force, period 5 h": ("paper_force", [*FORCE_SHORT,
        "controller.period=0.0005",
        "sensing={wall_force: {noise: 0.5, delay: 1}, velocity: {noise: 1.0e-3}}"]),
    "a real arm: sensors, drives and stops together": ("panda_push_real_arm", ["duration=1.5",
        "disturbances.0.start=0.3", "disturbances.0.end=1.2", "compensators=[none, daw, conditional]"]),
    "sensing on the arm": ("panda_push", ["duration=1.5", "disturbances.0.start=0.3",
        "disturbances.0.end=1.2", "sensing={encoder_counts: 16384, position_noise: 2.0e-4, delay: 1}"]),
    "drives with a lag and a rate limit, period 4 h, laws fed the applied force": ("paper_position", [
        "duration=4.5", "controller.period=0.004", "actuation.bandwidth_hz=30.0",
        "actuation.rate_limit=2000.0", "actuation.compensator_input=applied"]),
    "7-DOF arm's drives, lag and rate limit per joint": ("panda_push", [
        "duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2",
        "actuation.bandwidth_hz=[30.0, 30.0, 30.0, 30.0, 50.0, 50.0, 50.0]", "actuation.rate_limit=1000.0"]),
}


def _rows(result):
    return [*result.traces.values(), result.twin]


def _assert_equal(batched, oracle, tolerance=0.0):
    for a, b in zip(_rows(batched), _rows(oracle), strict=True):
        assert a.label == b.label and a.status == b.status and a.reason == b.reason
        assert a.t.shape == b.t.shape and a.mujoco_warnings == b.mujoco_warnings
        for field in FIELDS:
            x, y = getattr(a, field), getattr(b, field)
            assert x.shape == y.shape, (a.label, field)
            if tolerance == 0.0:
                assert np.array_equal(x, y), (a.label, field, float(np.max(np.abs(x - y))))
            else:
                scale = max(1.0, float(np.max(np.abs(y))))
                assert np.max(np.abs(x - y)) <= tolerance * scale, (a.label, field)


SLOW_CASES = {
    "wall contact, force output (sec. 5.2)", "force output, period 5 h", "task-space force output",
    "task-space pose output, exact discrete form", "sensing: encoder, noise, filtered velocity, delay",
    "sensing: noisy, delayed wall force, period 5 h", "a real arm: sensors, drives and stops together",
    "sensing on the arm", "arm against a wall, joint output", "joint output, eq. (4) friction, joint force",
    "drives with a lag and a rate limit, period 4 h, laws fed the applied force",
}
"""The cases of 2 s or more (the fast lane keeps the others)."""


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in SLOW_CASES else c
                                  for c in CASES])
def test_the_batched_loop_equals_the_oracle_bit_for_bit(case):
    name, overrides = CASES[case]
    exp = build(load_scenario(SCENARIOS / f"{name}.yaml", overrides))
    assert len(exp.scenario.compensators) < BATCH_SOLVE_ROWS  # below it, no batched solve
    _assert_equal(simulate(exp), simulate_oracle(exp))


@pytest.mark.slow
def test_all_five_laws_on_the_paper_position_experiment():
    """Five saturated rows: the batched M^-1 solve runs; on the slider M is a scalar, so the
    numbers stay equal bit for bit."""
    doc = paper_document()
    doc["duration"] = 5.0
    doc["compensators"] = ["none", "daw", "conditional", "backcalc", "clamp"]
    exp = build(validate_scenario(doc, file="t.yaml"))
    _assert_equal(simulate(exp), simulate_oracle(exp))


@pytest.mark.slow
def test_all_laws_on_the_pushed_arm_equal_the_oracle_through_the_batched_solve():
    """Five saturated rows on a 7-DOF arm: the batched M^-1 solve runs, and since the oracle's
    one-row solve uses the same (world-frame) ABA, the numbers are equal to the bit."""
    exp = build(load_scenario(SCENARIOS / "panda_push.yaml", [
        "duration=1.5", "disturbances.0.start=0.3", "disturbances.0.end=1.2",
        "compensators=[none, daw, conditional, backcalc, clamp]",
    ]))
    assert len(exp.scenario.compensators) >= BATCH_SOLVE_ROWS
    _assert_equal(simulate(exp), simulate_oracle(exp))


@pytest.mark.parametrize("batch_from", [None, 2], ids=["one MjData per row", "mujoco.batch"])
def test_mujoco_warnings_end_a_row_as_in_the_oracle(batch_from, monkeypatch):
    # A start beyond MuJoCo's bound on positions (1e10): MuJoCo warns and resets at the first
    # step, while gentle gains keep the control itself below the bound.
    import dawr_mj.plant.mujoco_plant as plant_module

    if batch_from is not None:
        monkeypatch.setattr(plant_module, "BATCH_STEP_ROWS", batch_from)
    doc = paper_document()
    doc["duration"] = 0.5
    doc["disturbances"] = []
    doc["robot"]["initial_q"] = 1.0e11
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 1.0e-6, "kd": 1.0e-2, "ki": 1.0e-9}
    exp = build(validate_scenario(doc, file="t.yaml"))
    batched, oracle = simulate(exp), simulate_oracle(exp)
    for a, b in zip(_rows(batched), _rows(oracle), strict=True):
        assert a.status == b.status == "diverged"
        assert a.diverged_at == b.diverged_at and a.t.size == b.t.size == 1
        assert a.mujoco_warnings == b.mujoco_warnings == {"mjWARN_BADQPOS": 1}
        assert "BADQPOS" in a.reason and "BADQPOS" in b.reason


def test_batched_rows_equal_single_rows():
    # 5 DAW rows solve M^-1 (u - sat(u)) in one batched call, one DAW row alone one by one: both
    # with the world-frame ABA, so to the bit
    exp = build(load_scenario(SCENARIOS / "bench_panda.yaml", ["duration=0.8"]))
    batch = run_rows(rows_of(exp, ["daw"] * 5 + ["unsaturated"], [True] * 5 + [False]))
    single = run_rows(rows_of(exp, ["daw", "unsaturated"], [True, False]))
    assert np.any(single[0].u != single[0].sat_u)  # it saturates
    for row in batch[:5]:
        for field in FIELDS:
            assert np.array_equal(getattr(row, field), getattr(single[0], field)), field
    assert np.array_equal(batch[5].x_c, single[1].x_c)


def test_rows_must_put_the_saturated_ones_first():
    exp = build(load_scenario(SCENARIOS / "paper_position.yaml", ["duration=0.1", "disturbances=[]"]))
    with pytest.raises(ValueError, match="saturated rows come before"):
        run_rows(rows_of(exp, ["unsaturated", "daw"], [False, True]))


@pytest.mark.parametrize("name", ["bench_panda", pytest.param("paper_force", marks=pytest.mark.slow)])
def test_a_batch_of_simulations_steps_like_one_mjdata_per_row(name, monkeypatch):
    """From `BATCH_STEP_ROWS` rows on the plant steps with `mujoco.batch.Batch`: the same numbers,
    the wall's force included (read from the contact sensor either way)."""
    import dawr_mj.plant.mujoco_plant as plant_module

    overrides = ["duration=0.8"]
    if name == "paper_force":
        overrides = ["duration=1.6", "disturbances.0.start=0.5", "disturbances.0.end=1.2"]
    exp = build(load_scenario(SCENARIOS / f"{name}.yaml", overrides))
    labels, saturated = ["none", "daw", "daw", "unsaturated"], [True, True, True, False]
    per_row = run_rows(rows_of(exp, labels, saturated))
    monkeypatch.setattr(plant_module, "BATCH_STEP_ROWS", 2)
    batched = run_rows(rows_of(exp, labels, saturated))
    for a, b in zip(batched, per_row, strict=True):
        assert a.status == b.status == "ok" and a.mujoco_warnings == b.mujoco_warnings
        for field in FIELDS:
            assert np.array_equal(getattr(a, field), getattr(b, field)), (a.label, field)
    assert np.any(per_row[1].u != per_row[1].sat_u)  # DAW's row saturates


def test_rows_may_carry_plants_of_their_own():
    """Rows of one batch on different plants (here the second saturated row's slider is 50 %
    heavier than the model) give what each plant gives in a run of its own."""
    import mujoco

    from dawr_mj.plant.mujoco_plant import compile_plant

    doc = paper_document()
    doc["duration"] = 5.0
    exp = build(validate_scenario(doc, file="t.yaml"))
    nominal, heavier, twin = (compile_plant(exp.plant, saturated=s) for s in (True, True, False))
    heavier.body_mass[heavier.body("carriage").id] *= 1.5
    mujoco.mj_setConst(heavier, mujoco.MjData(heavier))  # MuJoCo 4 keeps derived inertias
    mixed = run_rows(rows_of(
        exp, ["daw", "daw", "unsaturated"], [True, True, False], plant_models=[nominal, heavier, twin]
    ))
    alone = run_rows(rows_of(exp, ["daw", "unsaturated"], [True, False]))
    alone_heavier = run_rows(rows_of(exp, ["daw", "unsaturated"], [True, False],
                                         plant_models=[heavier, twin]))
    for field in FIELDS:
        assert np.array_equal(getattr(mixed[0], field), getattr(alone[0], field)), field
        assert np.array_equal(getattr(mixed[1], field), getattr(alone_heavier[0], field)), field
        assert np.array_equal(getattr(mixed[2], field), getattr(alone[1], field)), field
    assert not np.allclose(mixed[0].q, mixed[1].q)  # the plants do differ
