"""Gravity's extremes over the joint ranges: closed forms on the two-link arm, and on the Panda
never below what sampling finds, in well under the half second a run may spend on them."""

import time

import mujoco
import numpy as np
import pytest

from dawr_mj.analysis.gravity_extremes import SAMPLES, gravity_extremes, joint_box
from dawr_mj.builders.experiment import build
from dawr_mj.robot.model import RobotModel
from dawr_mj.robot.payload import Payload
from dawr_mj.robot.registry import MODELS_DIR
from dawr_mj.robot.urdf import load_description
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS


def _two_link(payload: Payload | None = None) -> tuple[RobotModel, float]:
    model = RobotModel(load_description(MODELS_DIR / "two_link" / "two_link.urdf"), payload=payload)
    return model, -float(model.model.gravity.linear[2])


def _two_link_gravity(g, q1, q2, distal=0.12, proximal=0.63):
    """G of the shipped two-link arm (upright at q = 0, both axes along y): from V = g (proximal
    cos q1 + distal cos(q1 + q2)), the first moments [kg m] of what each joint carries."""
    return np.array([-g * (proximal * np.sin(q1) + distal * np.sin(q1 + q2)), -g * distal * np.sin(q1 + q2)])


def test_the_two_link_arm_reaches_its_closed_form_extremes_inside_its_ranges():
    model, g = _two_link()
    low, high = gravity_extremes(model, [(-3.0, 3.0), (-3.0, 3.0)])
    # both links level: G_1 = +-(2 kg 0.15 m + 1.1 kg 0.3 m + 1 kg 0.1 m + 0.1 kg 0.2 m) g
    assert high == pytest.approx([0.75 * g, 0.12 * g], abs=1e-9)
    assert low == pytest.approx([-0.75 * g, -0.12 * g], abs=1e-9)
    assert model.gravity(np.array([-np.pi / 2, 0.0])) == pytest.approx(_two_link_gravity(g, -np.pi / 2, 0.0))


def test_on_a_box_that_cuts_the_humps_off_the_extremes_sit_on_its_corners():
    model, g = _two_link()
    low, high = gravity_extremes(model, [(0.2, 1.0), (-0.5, 0.3)])
    assert high == pytest.approx(_two_link_gravity(g, 0.2, -0.5), abs=1e-9)
    assert low == pytest.approx(_two_link_gravity(g, 1.0, 0.3), abs=1e-9)


def test_the_payload_counts_as_the_plant_carries_it():
    model, g = _two_link(Payload("tool", 0.5, np.array([0.0, 0.0, 0.1])))  # 0.3 m past the elbow
    low, high = gravity_extremes(model, [(-3.0, 3.0), (-3.0, 3.0)])
    distal = 0.12 + 0.5 * 0.3
    assert high == pytest.approx([(0.63 + 0.5 * 0.3 + distal) * g, distal * g], abs=1e-9)
    assert low == pytest.approx(-high, abs=1e-9)


@pytest.fixture(scope="module")
def panda():
    experiment = build(load_scenario(SCENARIOS / "panda_push.yaml"))
    description = experiment.plant.robot_description()
    return experiment, RobotModel(description), description.joint_range


def _mujoco_gravity(plant: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """The plant's bias force at rest, (n, nv), at every row of q."""
    data = mujoco.MjData(plant)
    gravity = np.empty_like(q)
    for i, row in enumerate(q):
        data.qpos[:], data.qvel[:] = row, 0.0
        mujoco.mj_forward(plant, data)
        gravity[i] = data.qfrc_bias
    return gravity


def test_on_the_panda_no_sample_of_the_plant_goes_beyond_the_optimised_extremes(panda):
    experiment, model, ranges = panda
    low, high = gravity_extremes(model, ranges)
    box = joint_box(ranges)
    for seed, count in [(11, SAMPLES), (2026, 20_000)]:  # the former estimate's draw, and a large one
        q = np.random.default_rng(seed).uniform(*box, (count, 7))
        sampled = _mujoco_gravity(experiment.compiled_plant[0], q)
        assert np.all(sampled.max(axis=0) <= high + 1e-9) and np.all(sampled.min(axis=0) >= low - 1e-9)
        if count == SAMPLES:  # the samples alone fall short on the shoulder and the upper arm
            assert high[1] - sampled.max(axis=0)[1] > 1.0 and sampled.min(axis=0)[2] - low[2] > 0.5


def test_the_extremes_take_well_under_half_a_second_and_are_then_cached(panda):
    _, model, ranges = panda
    fresh = np.array(ranges) * 0.999  # a box no other test asked for: not cached yet
    started = time.process_time()  # this process's CPU: other processes' load does not count
    first = gravity_extremes(model, fresh)
    spent = time.process_time() - started
    assert spent < 0.3, f"{spent:.3f} s"
    started = time.process_time()
    again = gravity_extremes(model, fresh)
    assert time.process_time() - started < 0.01
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    again[0][:] = 0.0  # a copy: the cache is not the caller's to change
    assert np.array_equal(gravity_extremes(model, fresh)[0], first[0])
