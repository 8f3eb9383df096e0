"""The sensitivity measure (`dawr_mj.analysis.sensitivity`) on real MuJoCo runs: where the perturbed rows
start, that they leave the other rows' traces alone, which rows it calls sensitive, and what
metrics.json, the table and `check` make of it."""

import functools
import json

import numpy as np
import pytest

from dawr_mj.analysis.expectations import Measured, evaluate_expect
from dawr_mj.analysis.sensitivity import (
    HEADLINE,
    PERTURBATION,
    SENSITIVE_CHANGE,
    UNBOUNDED_RANGE,
    measure_sensitivity,
    perturbation,
    perturbed_point,
    relative_change,
)
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate, simulate_points
from dawr_mj.conventions import METRICS, TWIN
from dawr_mj.io.report import render_report
from dawr_mj.io.terminal_table import SENSITIVE_NOTE, outcome_table
from dawr_mj.plant.mujoco_plant import Plant
from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.bounds import Bound
from dawr_mj.spec.loading import load_scenario
from tests.conftest import SCENARIOS, run_cli, shipped_document

TRACE_ARRAYS = ("q", "qd", "y", "dy", "x_c", "x_aw", "u", "sat_u", "f_wall", "d")


@functools.cache
def _outcome(name: str, compensators: tuple[str, ...] | None = None):
    chosen = list(compensators) if compensators else None
    return run_scenario(load_scenario(SCENARIOS / f"{name}.yaml"), compensators=chosen, sensitivity=True)


def _joint_span(exp) -> np.ndarray:
    joint_range = np.array(exp.plant.robot_description().joint_range, dtype=float).reshape(-1, 2)
    return joint_range[:, 1] - joint_range[:, 0]


def test_the_perturbed_rows_start_1e9_of_the_range_away_and_the_others_are_bit_identical():
    exp = build(load_scenario(SCENARIOS / "paper_position.yaml"))
    span = _joint_span(exp)
    assert np.all(np.isfinite(span))  # the slider has a finite range: the fraction applies as stated
    alone = simulate(exp)
    plain, moved = simulate_points([exp, perturbed_point(exp)])
    for label in [*alone.traces, TWIN]:
        a = alone.twin if label == TWIN else alone.traces[label]
        b = plain.twin if label == TWIN else plain.traces[label]
        c = moved.twin if label == TWIN else moved.traces[label]
        for name in TRACE_ARRAYS:
            assert np.array_equal(getattr(a, name), getattr(b, name)), (label, name)
        assert np.array_equal(a.q[0], exp.q0)
        np.testing.assert_allclose(c.q[0] - exp.q0, PERTURBATION * span, rtol=1e-6)
        assert not np.array_equal(a.q[-1], c.q[-1])  # it ran from there, not from q0


def test_a_joint_at_its_upper_stop_is_perturbed_inwards_and_one_without_a_range_by_a_turn():
    exp = build(load_scenario(SCENARIOS / "paper_position.yaml"))
    lower, upper = np.array(exp.plant.robot_description().joint_range[0])
    exp.q0 = np.array([upper])
    assert perturbation(exp)[0] == pytest.approx(-PERTURBATION * (upper - lower))
    assert UNBOUNDED_RANGE["rad"] == pytest.approx(2 * np.pi) and UNBOUNDED_RANGE["m"] == 1.0


@pytest.mark.parametrize("stepping", ["rows", "batch"])
def test_the_plant_resets_every_row_to_its_own_pose_in_both_stepping_paths(stepping):
    exp = build(load_scenario(SCENARIOS / "paper_position.yaml"))
    plant = Plant(exp.plant, saturated_rows=2, twin_rows=1, compiled=exp.compiled_plant, stepping=stepping)
    poses = exp.q0 + np.array([[0.0], [1e-3], [-2e-3]])
    plant.reset(poses)
    q, qd, force = np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1))
    plant.step_rows([0, 1, 2], np.zeros((3, 1)), np.zeros((3, 1)), q, qd, force, 0, exp.timestep)
    # at rest with no force the slider keeps its pose to round-off over one step
    np.testing.assert_allclose(q, poses, atol=1e-9)
    assert len(set(q[:, 0].tolist())) == 3
    with pytest.raises(ValueError, match=r"q0 must be \(1,\) or \(3, 1\), got shape \(2,\)"):
        plant.reset(np.zeros(2))


def test_relative_change_floors_round_off_and_counts_never_against_a_number_as_infinite():
    floor = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-3])
    value = np.array([1.0, 1e-30, np.nan, np.nan, 0.0])
    moved = np.array([1.02, 3e-30, np.nan, 2.0, 0.0])
    expected = [0.02 / 1.02, 2e-30 / 1e-3, 0.0, np.inf, 0.0]
    np.testing.assert_allclose(relative_change(value, moved, floor), expected)


def test_every_row_of_paper_position_moves_below_1e6():
    outcome = _outcome("paper_position", ("none", "daw", "conditional", "backcalc", "clamp", "mraw"))
    sensitivity = outcome.sensitivity
    assert set(sensitivity.change) == {"none", "daw", "conditional", "backcalc", "clamp", "mraw", TWIN}
    for label, changes in sensitivity.change.items():
        worst = max(float(np.max(changes[metric])) for metric in METRICS)
        assert worst < 1e-6, (label, worst)
        assert not sensitivity.sensitive(label)
        # the perturbed run really ran: the measured metrics are not the run's own numbers
        run, perturbed = outcome.metrics[label], sensitivity.perturbed[label]
        assert any(not np.array_equal(run[m], perturbed[m]) for m in HEADLINE)
    assert outcome.sensitive_rows() == []
    assert "~" not in outcome_table(outcome)


@pytest.mark.slow
def test_the_uncompensated_arm_crashing_into_the_wall_is_sensitive_and_daw_is_not():
    outcome = _outcome("panda_force_wall", ("none", "daw"))
    sensitivity = outcome.sensitivity
    assert sensitivity.sensitive("none")
    assert sensitivity.moved("none", "overshoot", [0]) > 10 * SENSITIVE_CHANGE  # f_e: hundreds of N apart
    assert not sensitivity.sensitive("daw") and not sensitivity.sensitive(TWIN)
    assert outcome.sensitive_rows() == ["none"]
    lines = outcome_table(outcome).splitlines()
    assert any(line.startswith("none ~ ") for line in lines)
    assert not any(line.startswith(("daw ~", "unsaturated ~")) for line in lines)
    assert lines[-1] == SENSITIVE_NOTE
    page = render_report(outcome, files=[], info=None, out_dir=SCENARIOS)
    assert '<td class="name" rowspan="6">none ~</td>' in page
    assert '<td class="name" rowspan="6">daw</td>' in page
    assert "~: sensitive: a headline metric moves by more than 1 % when the initial state" in page


@pytest.mark.slow
def test_on_the_arm_in_contact_the_rows_traces_and_metrics_are_those_of_a_run_without_it():
    outcome = _outcome("panda_force_wall", ("none", "daw"))
    plain = run_scenario(load_scenario(SCENARIOS / "panda_force_wall.yaml"), compensators=["none", "daw"])
    for label in ("none", "daw", TWIN):
        measured, alone = outcome.trace(label), plain.trace(label)
        for name in TRACE_ARRAYS:
            assert np.array_equal(getattr(measured, name), getattr(alone, name)), (label, name)
        for metric in METRICS:
            values = outcome.metrics[label][metric], plain.metrics[label][metric]
            assert np.array_equal(*values, equal_nan=True), (label, metric)
    np.testing.assert_allclose(outcome.sensitivity.delta, PERTURBATION * _joint_span(outcome.experiment))


@pytest.mark.slow
def test_metrics_json_carries_each_rows_sensitivity_and_omits_it_when_not_measured():
    outcome = _outcome("panda_force_wall", ("none", "daw"))
    document = json.loads(json.dumps(outcome.metrics_dict(), allow_nan=False))
    none, daw = document["compensators"]["none"], document["compensators"]["daw"]
    assert none["sensitive"] is True and daw["sensitive"] is False
    assert document["unsaturated"]["sensitive"] is False
    assert set(none["sensitivity"]) == set(METRICS)
    assert set(none["sensitivity"]["overshoot"]) == set(document["outputs"])  # per output, by name
    assert none["sensitivity"]["overshoot"]["f_e"] == pytest.approx(
        float(outcome.sensitivity.change["none"]["overshoot"][0]))
    assert none["overshoot"]["f_e"] == float(outcome.metrics["none"]["overshoot"][0])  # the run's own
    top = document["sensitivity"]
    assert top["perturbation"] == PERTURBATION and top["sensitive_change"] == SENSITIVE_CHANGE
    assert top["sensitive_rows"] == ["none"] and top["headline"] == list(HEADLINE)
    exp = outcome.experiment
    np.testing.assert_allclose(list(top["delta"].values()), perturbation(exp))
    plain = run_scenario(load_scenario(SCENARIOS / "paper_position.yaml"), compensators=["daw"])
    plain = plain.metrics_dict()
    assert "sensitivity" not in plain and "sensitive" not in plain["compensators"]["daw"]


@pytest.mark.slow
def test_check_refuses_gates_on_a_sensitive_metric_and_says_what_moved(write_scenario):
    doc = shipped_document("panda_force_wall")
    doc["compensators"] = ["none", "daw"]
    doc["expect"] = {
        # 435 N here, 344 N perturbed: a min of 100 N clears both by a factor of 1.5, one of 300 N would not
        "none": {"overshoot": {"joints": {"f_e": {"min": 100.0}}}},
        "daw": {
            "overshoot": {"joints": {"f_e": {"relative_to": "none", "max_ratio": 0.5}}},
            "peak_error_after_release": {"joints": {"f_e": {"max": 10.0}}},
        },
        "unsaturated": {"overshoot": {"joints": {"f_e": {"relative_to": "daw", "max_ratio": 2.0}}}},
    }
    doc["expect"]["none"]["peak_abs_xc"] = {"joints": {"f_e": {"min": 9.0}}}
    result = run_cli("check", str(write_scenario(doc)))
    assert result.returncode == 1, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    rows = {tuple(line.split()[:2]): line for line in lines[3:8]}
    assert rows[("none", "overshoot")].endswith("PASS")
    assert rows[("daw", "peak_error_after_release")].endswith("PASS")
    assert rows[("unsaturated", "overshoot")].endswith("PASS")
    ratio = rows[("daw", "overshoot")]
    assert "REFUSED (overshoot of 'none' (f_e) is sensitive: 435.3 here, " in ratio
    assert "from an initial state 1e-9 of each joint's range away" in ratio
    assert ("a ratio to a sensitive number is not reproducible: bound it by a physical value, or relative "
            "to a row whose overshoot is not sensitive (e.g. unsaturated))") in ratio
    near = rows[("none", "peak_abs_xc")]
    assert "REFUSED (peak_abs_xc of 'none' (f_e) is sensitive: 9.768 here, " in near
    assert "a bound on it must clear both values by a factor of 1.5: gate a physical bound" in near
    assert lines[-1] == "3 of 5 expectations hold; 2 FAILED (2 refused: they read a sensitive metric)"


def test_a_gate_reads_only_its_outputs_and_a_bound_must_clear_both_values_by_1_5x():
    """Hand-made numbers: output a of none moves from 100 to 80 (20 %), output b not at all."""
    def metrics(a_none):
        rows = {"none": [a_none, 1.0], "daw": [2.0, 0.5], TWIN: [1.0, 0.25]}
        return {label: {m: np.array(v) for m in METRICS} for label, v in rows.items()}
    data = Measured("hand", metrics(100.0), ["a", "b"], {},
                    sensitivity=measure_sensitivity(metrics(100.0), metrics(80.0), np.zeros(2)))
    expect = {
        "none": {"overshoot": Bound(joints={"b": {"min": 0.9}}), "iae": Bound(joints={"a": {"min": 50.0}}),
                 "J": Bound(joints={"a": {"min": 60.0}})},
        "daw": {"overshoot": Bound(relative_to="none", max_ratio=0.1),
                "iae": Bound(joints={"b": {"relative_to": "none", "max_ratio": 0.6}}),
                "J": Bound(relative_to=TWIN, max_ratio=2.0)},
    }
    got = {(c.compensator, c.metric): c for c in evaluate_expect(expect, data)}
    assert got["none", "overshoot"].passed  # b does not move: the gate does not read a
    assert got["none", "iae"].passed  # 50 <= 80 / 1.5: a physical floor under both values
    assert got["none", "J"].refused.startswith("J of 'none' (a) is sensitive: 100 here, 80 from an ")
    assert "a bound on it must clear both values by a factor of 1.5" in got["none", "J"].refused
    assert got["daw", "overshoot"].refused.startswith("overshoot of 'none' (a) is sensitive: ")
    assert "a ratio to a sensitive number is not reproducible" in got["daw", "overshoot"].refused
    assert got["daw", "iae"].passed and got["daw", "J"].passed  # b of none; the twin is robust
    assert all(not c.passed for c in got.values() if c.refused)
