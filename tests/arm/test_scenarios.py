"""The shipped scenarios: every one runs clean, and in the arm scenarios DAW does what Remark 1 and
section 5 say: J bounded and far below no compensation, the post-release overshoot of every joint
at least halved, the integrator kept small."""

import json
import re

import numpy as np
import pytest

from dawr_mj.analysis.metrics import METRICS
from dawr_mj.builders.experiment import build
from dawr_mj.errors import ScenarioError
from dawr_mj.io.terminal_table import IN_BAND_NOTE, metrics_table, table_columns
from dawr_mj.plant.friction import CoulombViscous, LuGre
from dawr_mj.robot.model import RobotModel
from dawr_mj.robot.registry import MODELS_DIR
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import SCENARIOS, run_cli, shipped_document, shipped_outcome

ALL = sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
ARM = [name for name in ALL if not name.startswith("paper_")]
RELEASED = ["panda_push", "panda_push_real_arm", "panda_push_stops", "panda_push_uncertain", "panda_wall",
            "ur5_payload"]
PUSHED = ["panda_push", "panda_push_real_arm", "panda_push_stops", "panda_push_uncertain",
          "ur5_payload"]  # a push or a payload
SENSITIVE = ["panda_push_real_arm"]
"""Scenarios whose every row is sensitive (`dawr_mj.analysis.sensitivity`): no bound there is relative to
a row; `test_on_the_real_arm_...` bounds them physically instead."""


def test_the_arm_scenarios_are_shipped():
    assert {"panda_step", *RELEASED} <= set(ARM)


SLOW = {"paper_force", "panda_force_wall", "panda_push_real_arm", "panda_push_mraw", "panda_push_uncertain",
        "panda_push_scale", "panda_push", "panda_push_stops"}
"""The shipped scenarios that take 2 s or more to run (the fast lane runs the others)."""


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in ALL])
def test_every_shipped_scenario_runs_without_a_mujoco_warning(name):
    outcome = shipped_outcome(name)
    for label, trace in [*outcome.result.traces.items(), ("twin", outcome.result.twin)]:
        assert trace.status == "ok", (label, trace.reason)
        assert trace.mujoco_warnings == {}, (label, trace.mujoco_warnings)
        assert trace.t.size == outcome.experiment.steps


@pytest.mark.parametrize("name", [name for name in RELEASED if name not in SENSITIVE])
def test_daw_at_least_halves_the_post_release_overshoot_of_every_joint(name):
    outcome = shipped_outcome(name)
    none, daw = outcome.metrics["none"], outcome.metrics["daw"]
    assert outcome.result.release_time is not None
    assert none["saturated_fraction"].max() > 0.1  # the scenario does saturate
    assert np.all(daw["overshoot"] <= 0.5 * none["overshoot"]), (none["overshoot"], daw["overshoot"])
    assert daw["peak_abs_xc"].max() < 0.5 * none["peak_abs_xc"].max()


def test_without_a_release_daw_still_lowers_the_step_overshoot_of_every_joint():
    """panda_step has no disturbance to release; its classical step overshoot is lower with DAW."""
    outcome = shipped_outcome("panda_step")
    assert outcome.result.release_time is None
    assert np.all(outcome.metrics["daw"]["overshoot"] < outcome.metrics["none"]["overshoot"])


@pytest.mark.parametrize("name", [name for name in PUSHED if name not in SENSITIVE])
def test_daw_keeps_j_bounded_and_much_smaller(name):
    outcome = shipped_outcome(name)
    none, daw = outcome.metrics["none"]["J"], outcome.metrics["daw"]["J"]
    assert np.all(np.isfinite(daw))
    assert daw.sum() < 0.01 * none.sum(), (daw, none)


@pytest.mark.slow
def test_on_the_real_arm_daw_keeps_every_joint_near_the_pose_and_its_integrators_small():
    """The two tests above on panda_push_real_arm, whose rows are all sensitive: its quantised
    encoders make an initial state 1e-9 of each joint's range away a different run (none's J sums
    to 16.1 in one, 11.9 in the other). Each bound is physical and clears both runs' values by a
    factor of 1.5 or more; the values below are (run, perturbed run)."""
    outcome = shipped_outcome("panda_push_real_arm")
    none, daw = outcome.metrics["none"], outcome.metrics["daw"]
    assert outcome.result.release_time is not None
    assert none["saturated_fraction"].max() > 0.1  # the scenario does saturate
    # [rad]: none swings every joint 2.0 rad or more past the pose (least: joint 6, 2.03 and 2.17)
    assert np.all(none["peak_error_after_release"] > 1.0), none["peak_error_after_release"]
    # [rad]: DAW at most 0.33 and 0.29 (joint 6), for the overshoot and the two-sided peak alike
    assert np.all(daw["overshoot"] < 0.5) and np.all(daw["peak_error_after_release"] < 0.5)
    # [rad s]: peak |x_c| of the worst joint: none 3.75 and 2.28, DAW 0.035 and 0.036
    assert none["peak_abs_xc"].max() > 1.0 and daw["peak_abs_xc"].max() < 0.1
    # [rad^2 s^3]: J over the joints: none 16.1 and 11.9, DAW 6.0e-4 and 6.1e-4
    assert np.all(np.isfinite(daw["J"]))
    assert none["J"].sum() > 5.0 and daw["J"].sum() < 1e-3


def test_the_push_scenario_saturates_the_wrist_for_the_whole_push():
    outcome = shipped_outcome("panda_push")
    trace = outcome.result.traces["none"]
    window = (trace.t >= 1.0) & (trace.t < 4.0)
    clamped = np.abs(trace.u[:, 5] - trace.sat_u[:, 5]) > 1e-9
    assert clamped[window].mean() > 0.95 and not clamped[trace.t < 1.0].any()
    # the push is in d: -J^T f, nonzero only in the window
    assert np.abs(trace.d[~window]).max() == 0 and np.abs(trace.d[window, 5]).min() > 5.0


def test_the_wall_scenario_presses_and_only_daw_lets_go_when_the_reference_retracts():
    outcome = shipped_outcome("panda_wall")
    last_contact = {}
    for label, trace in [*outcome.result.traces.items(), ("twin", outcome.result.twin)]:
        assert trace.f_wall[(trace.t > 2.0) & (trace.t < 3.0)].min() > 20.0
        assert trace.f_wall[trace.t < 0.9].max() == 0.0
        last_contact[label] = trace.t[np.nonzero(trace.f_wall > 0)[0][-1]]
    # the retraction ends at 4 s; the wound-up integrator keeps the hand on the wall well after it
    assert last_contact["daw"] < 4.0 < 5.0 < last_contact["none"], last_contact
    # the wall (a disturbance that depends on q) makes J nonzero, but DAW still more than halves it
    assert outcome.metrics["daw"]["J"].sum() < 0.5 * outcome.metrics["none"]["J"].sum()


@pytest.mark.slow
def test_metrics_json_is_keyed_by_joint_and_the_table_reads_with_seven_joints(tmp_path):
    # one joint's figures: the seven's take longer than the run, and metrics.json has every joint
    result = run_cli("run", str(SCENARIOS / "panda_push.yaml"), "--out", str(tmp_path), "--no-rerun",
                     "--joints", "panda_joint6")
    assert result.returncode == 0, result.stderr
    assert re.search(
        r"model parity \(Pinocchio vs MuJoCo, 8 random states\): max \|dM\| = \d\.\de-1[4-7]", result.stdout
    )
    doc = json.loads((tmp_path / "metrics.json").read_text())
    joints = [f"panda_joint{i}" for i in range(1, 8)]
    assert doc["outputs"] == joints
    for comp in ("none", "daw"):
        for metric in METRICS:
            assert list(doc["compensators"][comp][metric]) == joints
    assert doc["units"] == dict.fromkeys(joints, "rad")
    assert set(doc["overshoot_side"]) == set(joints) and set(doc["overshoot_side"].values()) <= {-1, 1}
    outcome = shipped_outcome("panda_push")
    text = metrics_table(outcome.metrics, outcome.output_names, outcome.experiment.output.units)
    *table, note = text.splitlines()
    assert note == IN_BAND_NOTE  # the twin's unwinding time is 0 (its x_c is its own)
    assert len({len(line) for line in table}) == 1  # aligned
    assert len(table) == 2 + 3 * 7 + 2  # header, rule, 7 rows per block, a rule between blocks
    assert table[2].split()[:2] == ["none", "panda_joint1"] and table[3].startswith(" ")
    # the output column, then one column per metric; one unit for all joints: in the headers
    titles = re.split(r"  +", table[0])
    assert titles[:4] == ["compensator", "output", "overshoot [rad]", "peak |e| after t_r [rad]"]
    assert len(titles) == 2 + len(table_columns(outcome.metrics)) and "peak |x_c| [rad s]" in titles
    assert [line.split()[0 if i else 1] for i, line in enumerate(table[2:9])] == joints
    assert set(table[9]) == {"-", " "} and table[10].split()[:2] == ["daw", "panda_joint1"]


@pytest.mark.parametrize(
    ("change", "field", "message"),
    [
        ({"robot": {"name": "pandaa"}}, "robot.name", "one of the known robots: "),
        (
            {"robot": {"name": "panda", "locked": {"wrist": 0.0}}},
            "robot.locked",
            "movable joints: panda_joint1",
        ),
        ({"robot": {"name": "panda", "locked": {}}}, "robot.locked", "'panda_finger_joint2' mimics"),
        (
            {"robot": {"name": "panda", "initial_q": [0.0, 1.0]}},
            "robot.initial_q",
            "a list of 7 (one per joint)",
        ),
        (
            {
                "disturbances": [
                    {"kind": "ee_wrench", "body": "hand", "force": [0, 0, 1], "start": 1, "end": 2}
                ]
            },
            "disturbances.0.body",
            "one of the robot's links: ",
        ),
        (
            {"disturbances": [{"kind": "joint_force", "joint": "j9", "value": 1, "start": 1, "end": 2}]},
            "disturbances.0.joint",
            "one of the robot's joints: panda_joint1, panda_joint2",
        ),
        ({"robot": {"urdf": "nowhere.urdf"}}, "robot.urdf", "an existing URDF file"),
        (
            {"plant": {"timestep": 0.001, "friction": {"law": "lugre", "coulomb": 0.0}}},
            "plant.friction.coulomb",
            "LuGre needs",
        ),
        (
            {"controller": {"gains": {"level": "frequency", "wn": [1.0, 2.0]}}},
            "controller.gains.wn",
            "a list of 7",
        ),
        (
            {
                "robot": {
                    "urdf": str(MODELS_DIR / "slider" / "slider.urdf"),
                    "payload": {"mass": 1.0},
                }
            },
            "robot.payload.body",
            "this robot has no default end effector",
        ),
    ],
)
def test_bad_arm_input_names_file_field_value_and_choices(change, field, message):
    doc = {**shipped_document("panda_push"), **change}
    with pytest.raises(ScenarioError) as info:
        build(validate_scenario(doc, file="arm.yaml"))
    text = str(info.value)
    assert text.startswith(f"arm.yaml: field '{field}': got "), text
    assert message in text, text


def test_unknown_robot_lists_the_known_ones():
    doc = {**shipped_document("panda_push"), "robot": {"name": "pandaa"}}
    with pytest.raises(
        ScenarioError,
        match=r"got 'pandaa'; one of the known robots: "
        r"kinova, panda, slider, so100, so101, two_link, ur10, ur5, xarm7, z1",
    ):
        build(validate_scenario(doc, file="arm.yaml"))


def test_bad_gains_and_reference_kinds_are_schema_errors():
    doc = shipped_document("panda_push")
    with pytest.raises(
        ScenarioError,
        match=r"field 'controller.gains': .*level 'frequency' takes wn, zeta, integral_pole, not kp",
    ):
        validate_scenario(
            {**doc, "controller": {"gains": {"level": "frequency", "wn": 5.0, "kp": 1.0}}}, file="a.yaml"
        )
    with pytest.raises(
        ScenarioError,
        match=r"field 'reference.kind': got 'ramp'; unknown kind; "
        r"allowed: prefiltered_step, minimum_jerk, sinusoid",
    ):
        validate_scenario({**doc, "reference": {"kind": "ramp"}}, file="a.yaml")
    moves = [{"to": 1.0, "start": 0.0, "duration": 1.0}, {"to": 0.0, "start": 0.5, "duration": 1.0}]
    with pytest.raises(
        ScenarioError, match=r"field 'reference.moves': .*move 1 starts at 0.5 s, before move 0 ends at 1.0 s"
    ):
        validate_scenario({**doc, "reference": {"kind": "minimum_jerk", "moves": moves}}, file="a.yaml")
    with pytest.raises(
        ScenarioError,
        match=r"field 'disturbances.0.forse': got 1; unknown field \(did you mean 'force'\?\); "
        r"allowed: body, end, force, kind, point, start, torque",
    ):
        validate_scenario({**doc, "disturbances": [{"kind": "ee_wrench", "forse": 1}]}, file="a.yaml")


def test_any_urdf_by_path_with_its_locked_joints(tmp_path):
    panda = shipped_document("panda_push")
    urdf = str(build(validate_scenario(panda)).robot.path)
    robot = {key: value for key, value in panda["robot"].items() if key != "name"}
    doc = {**panda, "robot": {**robot, "urdf": urdf}}
    with pytest.raises(ScenarioError, match=r"field 'robot.locked': .*'panda_finger_joint2' mimics"):
        build(validate_scenario(doc, file="p.yaml"))  # no registered defaults for a path
    doc["robot"]["locked"] = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
    doc["disturbances"][0]["body"] = "panda_hand"
    exp = build(validate_scenario(doc, file="p.yaml"))
    assert exp.model.nv == 7 and exp.parity.worst < 1e-12


def test_a_urdf_mujoco_refuses_is_a_scenario_error(tmp_path):
    urdf = tmp_path / "massless.urdf"
    urdf.write_text(
        "<robot name='r'><link name='a'/><link name='b'/>"
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
        "<limit effort='1' lower='-1' upper='1' velocity='1'/></joint></robot>"
    )
    doc = {**shipped_document("panda_step"), "robot": {"urdf": str(urdf)}}
    with pytest.raises(
        ScenarioError,
        match=r"field 'robot.urdf': .*a URDF Pinocchio and MuJoCo both load "
        r"\(.*massless.urdf: MuJoCo: mass and inertia of moving bodies must be larger than mjMINVAL; "
        r"Element name 'b'",
    ) as info:
        build(validate_scenario(doc, file="m.yaml"))
    assert "\n" not in str(info.value)  # MuJoCo's two-line message, on one line
    urdf.write_text(
        urdf.read_text()
        .replace(
            "<link name='b'/>",
            "<link name='b'><inertial><mass value='1'/>"
            "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/>"
            "</inertial></link>",
        )
        .replace("effort='1'", "effort='0'")
    )
    with pytest.raises(
        ScenarioError, match=r"field 'robot.effort_limit': got \[0.0\]; the URDF has no usable"
    ):
        build(validate_scenario(doc, file="m.yaml"))


def test_lugre_bristles_too_stiff_for_the_step_are_refused():
    doc = shipped_document("panda_step")
    doc["plant"] = {**doc["plant"], "friction": {"law": "lugre", "coulomb": 0.5, "bristle_stiffness": 1e5}}
    with pytest.raises(
        ScenarioError,
        match=r"field 'plant.friction.bristle_stiffness': got \[100000.0, .*\]; "
        r"below \[.*\] per joint for the step h = 0.001 s \(or a smaller plant.timestep\)",
    ):
        build(validate_scenario(doc, file="l.yaml"))


def test_the_uncertain_push_is_not_exact_but_keeps_the_benefit():
    outcome = shipped_outcome("panda_push_uncertain")
    assert outcome.experiment.parity.worst < 1e-12  # the plant and the unperturbed model agree
    exp = outcome.experiment
    np.testing.assert_allclose(
        exp.model.inertia(exp.q0), 1.2 * RobotModel(exp.robot).inertia(exp.q0), rtol=1e-12
    )
    assert isinstance(exp.plant_friction, LuGre) and isinstance(exp.controller.friction, CoulombViscous)
    assert outcome.metrics["daw"]["J"].min() > 1e-12  # the identity is gone


def test_kind_defaults_keep_older_documents_valid():
    doc = shipped_document("panda_push")
    doc["reference"] = {"step": 0.1}
    doc["disturbances"] = [{"joint": "panda_joint1", "value": 5.0, "start": 1.0, "end": 2.0}]
    scenario = validate_scenario(doc)
    assert scenario.reference.kind == "prefiltered_step"
    assert scenario.disturbances[0].kind == "joint_force"


@pytest.mark.slow
def test_the_cli_reports_a_bad_arm_scenario_in_one_line_with_exit_code_2(write_scenario):
    path = write_scenario({**shipped_document("panda_push"), "robot": {"name": "panda", "locked": {"x": 0}}})
    result = run_cli("run", str(path), "--no-rerun")
    assert result.returncode == 2
    expected = f"error: {path}: field 'robot.locked': got {{'x': 0.0}}; cannot lock x: not a movable joint"
    assert result.stderr.startswith(expected)
    assert "Traceback" not in result.stderr
