"""Eq. (10)'s saturation margins and condition (11), with hand-derived numbers for the slider."""

import numpy as np
import pytest

from dawr_mj.analysis.margins import disturbance_peak, margins
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, paper_document


def _slider(*overrides: str):
    return build(validate_scenario(paper_document(), file="t.yaml", overrides=list(overrides)))


@pytest.mark.parametrize(("overrides", "margin", "holds"), [
    ((), 100.0 - 25.0, True),                                  # the paper: 98 N > 75 N
    (("robot.effort_limit=130.0",), 130.0 - 25.0, False),      # 98 N < 105 N
    (("robot.effort_limit=123.5",), 98.5, False),              # just above the push
    (("robot.effort_limit=122.5",), 97.5, True),               # just below it
    (("plant.friction.coulomb=0.0", "robot.effort_limit=97.0"), 97.0, True),
])
def test_the_slider_margins_are_the_limit_less_friction(overrides, margin, holds):
    result = margins(_slider(*overrides))
    assert result.upper == pytest.approx([margin]) and result.lower == pytest.approx([margin])
    assert result.disturbance == pytest.approx([98.0])
    assert result.condition_11 is holds


def test_overlapping_windows_add_and_a_push_either_way_counts():
    exp = _slider("disturbances=[{kind: joint_force, joint: slider, value: 60.0, start: 1.0, end: 3.0},"
                  " {kind: joint_force, joint: slider, value: 30.0, start: 2.0, end: 4.0},"
                  " {kind: joint_force, joint: slider, value: -70.0, start: 4.5, end: 5.0}]")
    assert disturbance_peak(exp) == pytest.approx([90.0])  # 60 + 30 on [2, 3); |-70| is less
    assert margins(exp).condition_11  # 90 N > 75 N


def test_the_slider_has_no_gravity():
    result = margins(_slider())
    assert result.gravity_min == pytest.approx([0.0]) and result.gravity_max == pytest.approx([0.0])


@pytest.mark.parametrize(("overrides", "unholdable"), [
    ((), False),                                               # 98 N against 100 + 25 N: held
    (("robot.effort_limit=74.0",), False),                     # 98 N against 74 + 25 N: just held
    (("robot.effort_limit=72.0",), True),                      # 98 N against 72 + 25 N: not
    (("robot.effort_limit=72.0", "disturbances.0.value=-98.0"), True),  # the other way, the same
    (("plant.friction.coulomb=0.0", "robot.effort_limit=97.0"), True),  # 98 N against 97 N alone
])
def test_a_joint_is_unholdable_once_the_push_beats_its_limit_and_friction_together(overrides, unholdable):
    result = margins(_slider(*overrides))
    assert result.condition_11  # every case saturates under the push (eq. 11)
    assert result.unholdable.tolist() == [unholdable]
    assert result.hold_limits[0] == pytest.approx(result.effort_limit + result.coulomb)


def test_gravity_helps_hold_only_the_way_it_pulls():
    panda = build(load_scenario(SCENARIOS / "panda_push.yaml"))
    result = margins(panda)
    against_positive, against_negative = result.hold_limits
    assert against_positive == pytest.approx(result.effort_limit + result.coulomb - result.gravity_min)
    assert against_negative == pytest.approx(result.effort_limit + result.coulomb + result.gravity_max)
    assert not result.unholdable.any()  # the push saturates joint 6 (eq. 11), which still holds
    assert result.d_min[1] < 0 < result.d_max[5]  # the push's d: the shoulder one way, joint 6 the other


def test_a_push_counts_as_the_generalised_force_the_run_records_at_the_pose_held():
    panda = build(load_scenario(SCENARIOS / "panda_push.yaml"))
    trace = simulate(panda, ["none"]).traces["none"]
    k = int(round(1.0 / panda.timestep))  # the push's first step: the arm is still at q0
    assert disturbance_peak(panda) == pytest.approx(np.abs(trace.d[k]), rel=1e-3, abs=1e-6)
    result = margins(panda)
    assert result.condition_11 and result.disturbance[5] > result.upper[5]  # joint 6, as the file says
