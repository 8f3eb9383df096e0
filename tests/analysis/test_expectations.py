"""`expect:` blocks: their schema and messages, their evaluation, and finding scenarios to check."""

import dataclasses
from typing import get_args

import numpy as np
import pytest
import yaml

from dawr_mj.analysis.expectations import (
    Measured,
    checks_table,
    evaluate,
    evaluate_expect,
    joint_problems,
    prepare,
    scenario_files,
)
from dawr_mj.analysis.metrics import METRICS
from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.compensators import COMPENSATORS
from dawr_mj.conventions import TWIN
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.bounds import MetricName
from dawr_mj.spec.loading import validate_scenario
from dawr_mj.spec.rules import TWIN_NAME
from tests.conftest import paper_document, paper_outcome

BUILT_INS = ", ".join(COMPENSATORS)
"""The built-in laws as the messages list them: none, daw, conditional, ..."""


def _expect(block: dict) -> dict:
    """A validated `expect:` block (through the real scenario schema)."""
    doc = paper_document()
    doc["compensators"] = ["none", "daw", "clamp"]
    doc["expect"] = block
    return validate_scenario(doc).expect


def _metrics(**per_comp) -> dict:
    """{comp: {metric: array}} with every metric zero but those given."""
    out = {}
    for comp, given in per_comp.items():
        out[comp] = {m: np.zeros(2) for m in METRICS}
        out[comp].update({m: np.array(v, dtype=float) for m, v in given.items()})
    return out


def _data(failures=None, **per_comp) -> Measured:
    return Measured("arm", _metrics(**per_comp), ["shoulder", "elbow"], failures or {})


def test_schema_names_agree_with_metrics_and_simulate():
    assert list(get_args(MetricName)) == list(METRICS)
    assert TWIN_NAME == TWIN


# ---- schema


@pytest.mark.parametrize(("block", "message"), [
    ({"pid": {"J": {"max": 1.0}}},
     f"field 'expect.pid': got 'pid'; one of the known compensators ({BUILT_INS}) or 'unsaturated' "
     "(the twin)"),
    ({"daw": {"overshot": {"max": 1.0}}},
     "field 'expect.daw.overshot': got 'overshot'; input should be 'overshoot', "
     "'peak_error_after_release', 'peak_abs_xc', 'xc_at_release', 'error_at_release', 'iae', "
     "'settling_time', 'saturated_fraction', 'J', 'tracking_deviation', 'l2_gain', 'unwinding_time', "
     "'peak_torque_rate' or 'time_at_joint_limit' (did you mean 'overshoot'?)"),
    ({"daw": {"J": {"maximum": 1.0}}},
     "field 'expect.daw.J.maximum': got 1.0; unknown field (did you mean 'max'?); allowed: joints, "
     "max, max_ratio, min, min_ratio, relative_to"),
    ({"daw": {"J": {}}},
     "field 'expect.daw.J': got {}; give at least one of max, min, max_ratio, min_ratio (with "
     "relative_to, or joints: {NAME: {...}})"),
    ({"daw": {"J": {"max_ratio": 0.1}}},
     "field 'expect.daw.J': got {'max_ratio': 0.1}; 'relative_to' and 'max_ratio'/'min_ratio' go together"),
    ({"daw": {"J": {"min": 2.0, "max": 1.0}}},
     "field 'expect.daw.J': got {'min': 2.0, 'max': 1.0}; min (2.0) must not exceed max (1.0)"),
    ({"daw": {"J": {"relative_to": "daw", "max_ratio": 1.0}}},
     f"field 'expect.daw.J.relative_to': got 'daw'; another of the known compensators ({BUILT_INS}) or "
     "'unsaturated' (the twin)"),
    ({"daw": {"J": {"joints": {"slider": {"relative_to": "nne", "max_ratio": 1.0}}}}},
     "field 'expect.daw.J.joints.slider.relative_to': got 'nne'; another of the known compensators "
     f"({BUILT_INS}) or 'unsaturated' (the twin) (did you mean 'none'?)"),
    ({"daw": {"J": {"joints": {"slider": {"mx": 1.0}}}}},
     "field 'expect.daw.J.joints.slider.mx': got 1.0; unknown field (did you mean 'max'?); allowed: "
     "max, max_ratio, min, min_ratio, relative_to"),
    ({"daw": {"J": {"max_ratio": -1.0, "relative_to": "none"}}},
     "field 'expect.daw.J.max_ratio': got -1.0; input should be greater than or equal to 0"),
])
def test_bad_expect_blocks_name_the_field_value_and_what_is_allowed(block, message):
    doc = paper_document()
    doc["expect"] = block
    with pytest.raises(ScenarioError) as info:
        validate_scenario(doc, file="s.yaml")
    assert str(info.value).splitlines() == [f"s.yaml: {message}"]


def test_expect_on_a_known_but_unlisted_compensator_loads_so_that_run_with_set_works():
    doc = paper_document()
    doc["expect"] = {"clamp": {"overshoot": {"max": 0.1}}}
    scenario = validate_scenario(doc, file="s.yaml", overrides=["compensators=[none]"])
    assert scenario.compensator_names == ["none"]


# ---- evaluation on plain numbers (two outputs)


def test_a_bound_without_joints_holds_for_every_output_and_reports_the_worst():
    expect = {"daw": {"overshoot": dict(max=0.2, min=0.05)}}
    checks = evaluate_expect(_expect(expect), _data(daw={"overshoot": [0.1, 0.3]}))
    assert [(c.kind, c.output, c.measured, c.passed, c.every_output) for c in checks] == [
        ("max", "elbow", 0.3, False, True),  # the largest against the upper bound
        ("min", "shoulder", 0.1, True, True),  # the smallest against the lower one
    ]


def test_joints_bound_single_outputs():
    expect = {"daw": {"overshoot": {"joints": {"shoulder": {"max": 0.2}, "elbow": {"min": 0.25}}}}}
    checks = evaluate_expect(_expect(expect), _data(daw={"overshoot": [0.1, 0.3]}))
    assert [(c.output, c.kind, c.measured, c.passed, c.every_output) for c in checks] == [
        ("shoulder", "max", 0.1, True, False),
        ("elbow", "min", 0.3, True, False),
    ]


def test_ratio_bounds_compare_output_by_output():
    expect = {"daw": {"overshoot": {"relative_to": "none", "max_ratio": 0.3, "min_ratio": 0.05}}}
    data = _data(none={"overshoot": [1.0, 0.5]}, daw={"overshoot": [0.125, 0.25]})
    high, low = evaluate_expect(_expect(expect), data)
    assert (high.output, high.measured, high.passed) == ("elbow", 0.5, False)
    assert (high.value, high.reference_value) == (0.25, 0.5)
    assert high.measured_text() == "0.5 (0.25 / 0.5)"
    assert high.bound_text() == "<= 0.3 x none"
    assert (low.output, low.measured, low.passed) == ("shoulder", 0.125, True)
    assert low.bound_text() == ">= 0.05 x none"


def test_zero_over_zero_is_equal_and_x_over_zero_is_infinite():
    expect = {"daw": {"J": {"relative_to": "none", "max_ratio": 1.0, "min_ratio": 1.0}}}
    both_zero = evaluate_expect(_expect(expect), _data(none={"J": [0.0, 0.0]}, daw={"J": [0.0, 0.0]}))
    assert [c.passed for c in both_zero] == [True, True]
    one_zero = evaluate_expect(_expect(expect), _data(none={"J": [0.0, 0.0]}, daw={"J": [0.0, 1e-30]}))
    assert one_zero[0].measured == np.inf and not one_zero[0].passed


def test_never_settling_is_slower_than_any_bound():
    expect = {"none": {"settling_time": {"max": 100.0}}, "daw": {"settling_time": {"min": 100.0}}}
    data = _data(none={"settling_time": [1.0, np.nan]}, daw={"settling_time": [np.nan, np.nan]})
    never, slow = evaluate_expect(_expect(expect), data)
    assert (never.output, never.measured, never.passed) == ("elbow", np.inf, False)
    assert never.measured_text() == "inf"
    assert slow.passed


def test_a_diverged_run_fails_its_checks_and_the_checks_relative_to_it():
    expect = {
        "daw": {"overshoot": {"max": 1.0}},
        "clamp": {"overshoot": {"relative_to": "daw", "max_ratio": 9.0}},
    }
    note = "daw diverged at t = 2.5 s"
    checks = evaluate_expect(_expect(expect), _data({"daw": note}, daw={}, clamp={}))
    assert [(c.passed, c.note) for c in checks] == [(False, note), (False, note)]
    assert f"FAIL ({note})" in checks_table(checks)


def test_checks_table_has_one_row_per_check():
    expect = {"daw": {"overshoot": {"max": 0.2, "relative_to": "none", "max_ratio": 0.5}}}
    data = _data(none={"overshoot": [0.4, 0.4]}, daw={"overshoot": [0.1, 0.3]})
    lines = checks_table(evaluate_expect(_expect(expect), data)).splitlines()
    assert lines[0].split() == ["compensator", "metric", "output", "measured", "bound", "result"]
    assert lines[2].split() == ["daw", "overshoot", "elbow", "(worst)", "0.3", "<=", "0.2", "FAIL"]
    assert lines[3].split() == ["daw", "overshoot", "elbow", "(worst)", "0.75", "(0.3", "/", "0.4)",
                                "<=", "0.5", "x", "none", "FAIL"]
    assert len(lines) == 4


# ---- evaluation of a real run


def _with_expect(outcome: ScenarioOutcome, block: dict) -> ScenarioOutcome:
    doc = paper_document()
    doc["expect"] = block
    experiment = dataclasses.replace(outcome.experiment, scenario=validate_scenario(doc))
    return ScenarioOutcome(experiment, outcome.result, outcome.metrics, outcome.judging)


def test_the_shipped_position_expectations_hold_with_the_measured_values():
    outcome = paper_outcome("paper_position")
    checks = evaluate(outcome)
    assert checks and all(c.passed for c in checks)
    claims = {(c.compensator, c.metric) for c in checks}
    assert claims >= {("none", "overshoot"), ("daw", "overshoot"), ("daw", "J")}
    for c in checks:
        assert c.value == outcome.metrics[c.compensator][c.metric][0]
        assert c.output == "slider" and not c.every_output


def test_a_false_expectation_on_a_real_run_fails():
    outcome = _with_expect(paper_outcome("paper_position"), {
        "daw": {"overshoot": {"max": 0.01}},  # measured 0.0305 m
        TWIN_NAME: {"saturated_fraction": {"max": 0.0}},  # the twin never clamps
    })
    daw, twin = evaluate(outcome)
    assert not daw.passed and daw.measured == pytest.approx(0.0305, abs=5e-4)
    assert twin.passed and twin.measured == 0.0


def test_joint_names_are_checked_against_the_outputs():
    doc = paper_document()
    doc["expect"] = {"daw": {"overshoot": {"joints": {"elbow": {"max": 1.0}}}}}
    scenario = validate_scenario(doc, file="s.yaml")
    problems = joint_problems(scenario, ["slider"])
    assert [str(p) for p in problems] == [
        "s.yaml: field 'expect.daw.overshoot.joints.elbow': got 'elbow'; "
        "one of the scenario's outputs: slider"
    ]


# ---- finding and preparing scenarios


def _plain() -> dict:
    """The shipped scenario without its expect: block."""
    doc = paper_document()
    del doc["expect"]
    return doc


def _write(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def test_folders_yield_the_scenarios_with_an_expect_block(tmp_path):
    doc = _plain()
    with_expect = dict(doc, expect={"daw": {"J": {"max": 1.0}}})
    a = _write(tmp_path / "a.yaml", with_expect)
    _write(tmp_path / "b.yaml", doc)
    c = _write(tmp_path / "sub" / "c.yml", with_expect)
    (tmp_path / "notes.txt").write_text("expect: nothing")
    assert scenario_files([tmp_path]) == [a, c]
    assert scenario_files([tmp_path / "b.yaml"]) == [tmp_path / "b.yaml"]  # named files as given


def test_missing_paths_and_folders_without_expectations_are_bad_input(tmp_path):
    with pytest.raises(ScenarioError) as info:
        scenario_files([tmp_path / "nope"])
    assert str(info.value) == f"{tmp_path / 'nope'}: no such scenario file or folder"
    _write(tmp_path / "b.yaml", _plain())
    with pytest.raises(ScenarioError) as info:
        scenario_files([tmp_path / "bb.yaml"])
    assert str(info.value) == (
        f"{tmp_path / 'bb.yaml'}: no such scenario file or folder (did you mean '{tmp_path / 'b.yaml'}'?)"
    )
    with pytest.raises(ScenarioError, match="a folder holding at least one scenario with an expect: block"):
        scenario_files([tmp_path])


def test_prepare_reports_every_bad_file_before_anything_runs(tmp_path):
    doc = _plain()
    plain = _write(tmp_path / "plain.yaml", doc)
    ratio = {"relative_to": "backcalc", "max_ratio": 1.0}
    unlisted = _write(tmp_path / "unlisted.yaml", dict(doc, expect={"clamp": {"J": ratio}}))
    per_joint = {"joints": {"elbow": {"max": 1.0}}}
    elbow = _write(tmp_path / "elbow.yaml", dict(doc, expect={"daw": {"J": per_joint}}))
    with pytest.raises(ScenarioError) as info:
        prepare([plain, unlisted, elbow])
    assert str(info.value).splitlines() == [
        f"{plain}: field 'expect': got {{}}; an expect: block with at least one bound; nothing to check",
        f"{unlisted}: field 'expect.clamp': got 'clamp'; one of the scenario's compensators (none, daw) or "
        "'unsaturated' (the twin)",
        f"{elbow}: field 'expect.daw.J.joints.elbow': got 'elbow'; one of the scenario's outputs: slider",
    ]
