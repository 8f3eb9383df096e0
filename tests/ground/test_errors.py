"""Problems and their suggestions: `did_you_mean` for every name a scenario may misspell."""

import pytest

from dawr_mj.analysis.expectations import joint_problems
from dawr_mj.builders.experiment import build
from dawr_mj.compensators.declaration import builtin_laws
from dawr_mj.errors import Problem, ScenarioError, did_you_mean, did_you_mean_file
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import paper_document, shipped_document


def test_did_you_mean_names_the_closest_choice_or_nothing():
    assert did_you_mean("slidr", ["base", "slider"]) == " (did you mean 'slider'?)"
    assert did_you_mean("panda_joint8", ["panda_joint1", "panda_joint7"]) == " (did you mean 'panda_joint7'?)"
    assert did_you_mean("optimus", ["panda", "ur5"]) == ""  # nothing close: no guess
    assert did_you_mean(3, ["3"]) == ""  # only a name can be misspelt
    assert did_you_mean("daw", []) == ""


def test_did_you_mean_file_looks_beside_the_missing_file(tmp_path):
    (tmp_path / "paper_position.yaml").write_text("")
    (tmp_path / "paper_position.png").write_text("")  # not a YAML file: never suggested
    (tmp_path / "sweeps").mkdir()
    meant = f" (did you mean '{tmp_path / 'paper_position.yaml'}'?)"
    assert did_you_mean_file(tmp_path / "paper_postion.yaml") == meant
    assert did_you_mean_file(tmp_path / "paper_position.pgn") == meant
    assert did_you_mean_file(tmp_path / "sweps") == ""
    assert did_you_mean_file(tmp_path / "sweps", folders=True) == f" (did you mean '{tmp_path / 'sweeps'}'?)"
    # spelt the way the user wrote it: relative to a spec, say
    assert did_you_mean_file(tmp_path / "paper_postion.yaml", written="../paper_postion.yaml") == (
        " (did you mean '../paper_position.yaml'?)"
    )
    assert did_you_mean_file(tmp_path / "missing" / "paper_position.yaml") == ""  # no folder: no guess


def test_a_problem_with_the_whole_file_reads_file_then_reason():
    assert str(Problem("a.yaml", "", "a.yaml", "no such scenario file")) == "a.yaml: no such scenario file"
    # a field, or a value that is not the file itself, keeps the full form
    assert str(Problem("a.yaml", "", "binary data", "a UTF-8 YAML file")) == (
        "a.yaml: field '(document)': got 'binary data'; a UTF-8 YAML file"
    )
    assert str(Problem("a.yaml", "robot.urdf", "a.yaml", "a URDF")) == (
        "a.yaml: field 'robot.urdf': got 'a.yaml'; a URDF"
    )


def _set(doc: dict, path: str, value) -> dict:
    node = doc
    *parents, last = path.split(".")
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[last] = value
    return doc


WRENCH = {"kind": "ee_wrench", "body": "carriag", "force": [1.0, 0.0, 0.0], "start": 1.0, "end": 2.0}
COMPENSATORS = ", ".join(builtin_laws())  # none, daw, conditional, ...: the built-ins in rank order
KNOWN = f"one of the known compensators ({COMPENSATORS}) or 'unsaturated' (the twin)"


@pytest.mark.parametrize(("document", "path", "value", "message"), [
    ("paper_position", "robot", {"name": "slidr", "effort_limit": 100.0},
     "field 'robot.name': got 'slidr'; one of the known robots: kinova, panda, slider, so100, so101, "
     "two_link, ur10, ur5, xarm7, z1 (did you mean 'slider'?)"),
    ("paper_position", "compensators", ["none", "dqw"],
     f"field 'compensators.1': got 'dqw'; a compensator name, one of: {COMPENSATORS} (did you mean 'daw'?), "
     "or a mapping {name: NAME, class: MODULE:ATTRIBUTE} for a law of your own"),
    ("paper_position", "expect", {"dqw": {"J": {"max": 1.0}}},
     f"field 'expect.dqw': got 'dqw'; {KNOWN} (did you mean 'daw'?)"),
    ("paper_position", "expect", {"daw": {"J": {"relative_to": "unsaturatd", "max_ratio": 1.0}}},
     f"field 'expect.daw.J.relative_to': got 'unsaturatd'; another{KNOWN[3:]} (did you mean 'unsaturated'?)"),
    ("paper_position", "disturbances.0.joint", "slidr",
     "field 'disturbances.0.joint': got 'slidr'; one of the robot's joints: slider (did you mean 'slider'?)"),
    ("paper_position", "robot.locked", {"slidr": 0.0},
     "field 'robot.locked': got {'slidr': 0.0}; cannot lock slidr (did you mean 'slider'?): not a movable "
     "joint; movable joints: slider"),
    ("paper_position", "robot.payload", {"mass": 1.0, "body": "carriag"},
     "field 'robot.payload.body': got 'carriag'; one of the robot's links: base, carriage "
     "(did you mean 'carriage'?)"),
    ("paper_position", "disturbances", [WRENCH],
     "field 'disturbances.0.body': got 'carriag'; one of the robot's links: base, carriage "
     "(did you mean 'carriage'?)"),
    ("paper_force", "plant.wall.end_effector.body", "carriag",
     "field 'plant.wall.end_effector.body': got 'carriag'; one of the robot's links: base, carriage "
     "(did you mean 'carriage'?)"),
    ("paper_position", "plant.integrator", "eulr",
     "field 'plant.integrator': got 'eulr'; input should be 'euler', 'implicitfast' or 'rk4' "
     "(did you mean 'euler'?)"),
])
def test_a_misspelt_name_is_answered_with_the_closest_one(document, path, value, message):
    doc = _set(shipped_document(document), path, value)
    with pytest.raises(ScenarioError) as info:
        build(validate_scenario(doc, file="s.yaml"))
    assert str(info.value) == f"s.yaml: {message}"


def test_a_misspelt_task_link_is_answered_with_the_closest_one():
    doc = shipped_document("panda_step")
    doc["controller"].update(output="task_pose", task={"body": "panda_hnd"})
    doc["reference"] = {"step": 0.0}
    links = ("panda_link0, panda_link1, panda_link2, panda_link3, panda_link4, panda_link5, panda_link6, "
             "panda_link7, panda_link8, panda_hand, panda_hand_tcp, panda_leftfinger, panda_rightfinger")
    with pytest.raises(ScenarioError) as info:
        build(validate_scenario(doc, file="s.yaml"))
    assert str(info.value) == (
        f"s.yaml: field 'controller.task.body': got 'panda_hnd'; one of the robot's links: {links} "
        "(did you mean 'panda_hand'?)"
    )


def test_a_misspelt_output_in_expect_joints_is_answered_with_the_closest_one():
    doc = paper_document()
    doc["expect"] = {"daw": {"J": {"joints": {"slidr": {"max": 1.0}}}}}
    (problem,) = joint_problems(validate_scenario(doc, file="s.yaml"), ["slider"])
    assert str(problem) == (
        "s.yaml: field 'expect.daw.J.joints.slidr': got 'slidr'; one of the scenario's outputs: slider "
        "(did you mean 'slider'?)"
    )
