"""Scenario validation: every problem names the file, the field, the value and what is allowed."""

import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.documents import apply_overrides
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, paper_document


def _problems(doc, file="s.yaml"):
    with pytest.raises(ScenarioError) as info:
        build(validate_scenario(doc, file=file))
    return info.value.problems


def test_shipped_paper_scenarios_load():
    for name in ("paper_position", "paper_force"):
        s = load_scenario(SCENARIOS / f"{name}.yaml")
        assert s.name == name


def test_unknown_key_is_named_with_a_suggestion():
    doc = paper_document()
    doc["controller"]["gains"]["kpp"] = 3
    (p,) = _problems(doc)
    assert p.field == "controller.gains.kpp"
    assert "did you mean 'kp'" in p.allowed and p.file == "s.yaml"


def test_wrong_type_is_named():
    doc = paper_document()
    doc["plant"]["timestep"] = "fast"
    (p,) = _problems(doc)
    assert p.field == "plant.timestep" and p.value == "fast"


def test_non_positive_values_are_refused():
    doc = paper_document()
    doc["duration"] = -1
    doc["robot"]["effort_limit"] = 0
    fields = {p.field for p in _problems(doc)}
    assert {"duration", "robot.effort_limit"} <= fields


def test_nan_is_refused():
    doc = paper_document()
    doc["reference"]["step"] = float("nan")
    (p,) = _problems(doc)
    assert p.field == "reference.step" and "finite" in p.allowed


def test_missing_urdf_file_is_named():
    doc = paper_document()
    doc["robot"]["urdf"] = "no/such.urdf"
    (p,) = _problems(doc)
    assert p.field == "robot.urdf" and "no/such.urdf" in str(p)


def test_non_hurwitz_gains_are_refused_with_eigenvalues():
    doc = paper_document()
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 1.0, "kd": 1.0, "ki": 5.0}
    (p,) = _problems(doc)
    assert p.field == "controller.gains" and "Assumption 2" in p.allowed and "eigenvalues" in p.allowed


def test_unknown_joint_lists_the_joints():
    doc = paper_document()
    doc["disturbances"][0]["joint"] = "elbow"
    (p,) = _problems(doc)
    assert p.field == "disturbances.0.joint" and "slider" in p.allowed


def test_disturbance_window_outside_the_run():
    doc = paper_document()
    doc["disturbances"].append({"joint": "slider", "value": 1.0, "start": 2.0, "end": 99.0})
    (p,) = _problems(doc)
    # the field to change, not the document (a whole-model validator could not say which)
    assert p.field == "disturbances.1.end" and p.value == 99.0 and "duration 10.0" in p.allowed


def test_overrides_set_nested_fields_and_list_items():
    doc = apply_overrides(paper_document(), ["plant.timestep=0.002", "disturbances.0.value=50"])
    assert doc["plant"]["timestep"] == 0.002 and doc["disturbances"][0]["value"] == 50


def test_override_of_a_bad_index_is_named():
    with pytest.raises(ScenarioError, match=r"disturbances.5"):
        apply_overrides(paper_document(), ["disturbances.5.value=1"])


def test_yaml_alias_bombs_are_refused(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 12):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines))
    # the expansion passes 100 000 nodes at a4 (10^5 x's and the lists), long before the 65th alias
    with pytest.raises(ScenarioError, match="line 5, column 5.*expands to more than 100000 nodes"):
        load_scenario(path)


def test_python_tags_are_not_executed(tmp_path):
    path = tmp_path / "evil.yaml"
    marker = tmp_path / "ran"
    path.write_text(f"name: !!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(ScenarioError, match=r"valid YAML \(Python tags \(!!python/...\) are refused"):
        load_scenario(path)
    assert not marker.exists()


def test_a_friction_estimate_keeps_the_plants_value_for_what_it_leaves_out():
    doc = paper_document()
    doc["controller"]["friction_estimate"] = {"coulomb": 20.0}
    friction = build(validate_scenario(doc, file="s.yaml")).controller.friction
    assert list(friction.coulomb) == [20.0] and list(friction.viscous) == [48.54]


def test_the_release_time_defaults_to_the_last_disturbance_then_to_the_last_move():
    doc = paper_document()
    assert validate_scenario(doc, file="t.yaml").release_time == 4.0  # the push ends
    doc["disturbances"] = []
    assert validate_scenario(doc, file="t.yaml").release_time is None  # a step: classical overshoot
    doc["reference"] = {"kind": "minimum_jerk", "moves": [
        {"to": 0.1, "start": 0.5, "duration": 1.0}, {"to": 0.0, "start": 2.0, "duration": 0.75}]}
    # an out-and-back move is judged after it comes back, not over the whole run (where the
    # final target equals the start and the classical overshoot would be 0)
    assert validate_scenario(doc, file="t.yaml").release_time == 2.75
    doc["metrics"]["release_time"] = 1.5
    assert validate_scenario(doc, file="t.yaml").release_time == 1.5
