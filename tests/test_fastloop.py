"""The batched loop gives the reference loop's numbers."""

import numpy as np
import pytest

from dawr_mj import fastloop
from dawr_mj.build import build
from dawr_mj.scenario import validate_scenario
from dawr_mj.simulate import simulate
from tests.conftest import paper_document

FIELDS = ("q", "qd", "y", "y_d", "x_c", "x_aw", "u", "sat_u", "d")


def _compare(exp, tolerance):
    fast = simulate(exp, fast=True)
    reference = simulate(exp, fast=False)
    assert fastloop.supports(exp)
    pairs = [(fast.traces[c], reference.traces[c]) for c in reference.traces] + [(fast.twin, reference.twin)]
    for a, b in pairs:
        assert a.t.shape == b.t.shape and a.status == b.status
        for field in FIELDS:
            x, y = getattr(a, field), getattr(b, field)
            assert x.shape == y.shape, field
            scale = max(1.0, float(np.max(np.abs(y))))
            assert np.max(np.abs(x - y)) <= tolerance * scale, (a.label, field)


def test_fast_loop_equals_reference_on_the_paper_position_experiment():
    doc = paper_document()
    doc["duration"] = 6.0
    doc["compensators"] = ["none", "daw", "conditional", "backcalc", "clamp"]
    _compare(build(validate_scenario(doc, file="t.yaml")), 1e-12)


@pytest.mark.parametrize("coulomb", [0.0, 25.0])
def test_fast_loop_equals_reference_with_other_friction_estimates(coulomb):
    doc = paper_document()
    doc["duration"] = 5.0
    doc["controller"]["friction_estimate"] = {"coulomb": coulomb, "viscous": 30.0}
    _compare(build(validate_scenario(doc, file="t.yaml")), 1e-12)


def test_wall_experiments_use_the_reference_loop():
    exp = build(validate_scenario(paper_document("paper_force"), file="t.yaml"))
    assert not fastloop.supports(exp)


def test_fast_loop_equals_reference_on_an_arm_pushed_at_the_hand():
    from dawr_mj.scenario import load_scenario
    from tests.conftest import SCENARIOS

    scenario = load_scenario(
        SCENARIOS / "panda_push.yaml", ["duration=2.0", "disturbances.0.start=0.5", "disturbances.0.end=1.5"]
    )
    _compare(build(scenario), 1e-9)


def test_fast_loop_reports_mujoco_warnings_like_the_reference():
    # A start beyond MuJoCo's bound on positions (1e10): MuJoCo warns and resets at the first
    # step, while gentle gains keep the control itself below the bound.
    doc = paper_document()
    doc["duration"] = 0.5
    doc["disturbances"] = []
    doc["robot"]["initial_q"] = 1.0e11
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 1.0e-6, "kd": 1.0e-2, "ki": 1.0e-9}
    exp = build(validate_scenario(doc, file="t.yaml"))
    fast, reference = simulate(exp, fast=True), simulate(exp, fast=False)
    pairs = [(fast.traces[c], reference.traces[c]) for c in ("none", "daw")] + [(fast.twin, reference.twin)]
    for a, b in pairs:
        assert a.status == b.status == "diverged"
        assert a.diverged_at == b.diverged_at and a.t.size == b.t.size == 1
        assert a.mujoco_warnings == b.mujoco_warnings == {"mjWARN_BADQPOS": 1}
        assert "BADQPOS" in a.reason and "BADQPOS" in b.reason


def test_batched_rows_equal_single_rows():
    # 5 DAW rows solve M^-1 (u - sat(u)) in one batched call; one DAW row alone does not
    from dawr_mj.scenario import load_scenario
    from tests.conftest import SCENARIOS

    exp = build(load_scenario(SCENARIOS / "bench_panda.yaml", ["duration=0.8"]))
    batch = fastloop.run_rows(exp, ["daw"] * 5 + ["unsaturated"], [True] * 5 + [False])
    single = fastloop.run_rows(exp, ["daw", "unsaturated"], [True, False])
    assert np.any(single[0].u != single[0].sat_u)  # it saturates
    for row in batch[:5]:
        for field in FIELDS:
            x, y = getattr(row, field), getattr(single[0], field)
            assert np.max(np.abs(x - y)) <= 1e-9 * max(1.0, float(np.max(np.abs(y)))), field
    assert np.array_equal(batch[5].x_c, single[1].x_c)
