"""Runaway flags: a UR5 elbow pushed past its limit spins and is flagged; a stop's sink-in is not."""

import math

import numpy as np
import pytest

from dawr_mj.analysis.runaway import RANGE_TOLERANCE, TURN, runaways
from tests.conftest import shipped_outcome
from tests.runaway_case import runaway_outcome


def test_the_pushed_ur5_elbow_is_flagged_in_the_outcome_and_in_metrics_json():
    outcome = runaway_outcome()
    doc = outcome.metrics_dict()
    for label in ("none", "daw"):
        elbow = next(r for r in outcome.runaways(label) if r.joint == "elbow_joint")
        q = outcome.trace(label).q[:, 2]
        assert elbow.turns == pytest.approx(np.max(np.abs(q - outcome.experiment.q0[2])) / TURN)
        assert elbow.turns > 15  # about 148 rad: 19 turns
        flags = doc["compensators"][label]["flags"]["elbow_joint"]
        assert flags[0] == f"travelled {elbow.turns:.3g} turns"
        assert flags[1].startswith("left its range by ") and flags[1].endswith(" rad")
        # the two-sided peak error says so too: no runaway reads as a small error
        assert outcome.metrics[label]["peak_error_after_release"][2] > 100
    assert outcome.flags().keys() == {"none", "daw"}  # the twin has no limit: it holds the pose
    assert doc["unsaturated"]["flags"] == {}


def test_a_joint_at_a_working_stop_is_not_flagged_and_one_swung_past_a_missing_stop_is():
    stops, free = shipped_outcome("panda_push_stops"), shipped_outcome("panda_push")
    # the stop lets joint 6 sink in by 0.071 rad: below the tolerance, no flag
    assert stops.flags() == {}
    assert stops.metrics_dict()["compensators"]["none"]["flags"] == {}
    # without stops it swings 0.191 rad past where the stop would have held it
    (wrist,) = free.runaways("none")
    assert wrist.joint == "panda_joint6" and wrist.turns < 1
    assert wrist.flags == [f"left its range by {wrist.beyond:.3g} rad"]
    assert 0.19 < wrist.beyond < 0.2 and wrist.beyond > RANGE_TOLERANCE["rad"]
    assert free.flags() == {"none": {"panda_joint6": wrist.flags}}


def test_turns_count_net_displacement_and_ranges_only_where_a_joint_has_one():
    t = np.linspace(0.0, 1.0, 11)
    q = np.stack([3.0 * TURN * t, 1.5 * np.sin(40 * t), 0.04 * t], axis=1)  # spin; swing; slide out
    joint_range = np.array([[-math.inf, math.inf], [-1.0, 1.0], [0.0, 0.02]])
    found = runaways(q, np.zeros(3), joint_range, ["spin", "swing", "slide"], ["rad", "rad", "m"])
    assert [r.joint for r in found] == ["spin", "swing", "slide"]
    assert found[0].flags == ["travelled 3 turns"]  # a continuous joint: no range to leave
    assert found[1].flags == [f"left its range by {found[1].beyond:.3g} rad"]  # 1.5 rad at most: no turn
    assert found[2].flags == ["left its range by 0.02 m"]  # 2 cm past its upper end, prismatic: no turns
    # within a turn and within its range (by less than the tolerance): nothing
    calm = runaways(np.array([[0.0], [TURN - 0.01]]), np.zeros(1), np.array([[-1.0, TURN - 0.05]]),
                    ["j"], ["rad"])
    assert calm == []
