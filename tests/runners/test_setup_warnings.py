"""What a run says about its setup before it simulates: a warning per joint that no pose holds,
on stderr before the progress bar; the joints under condition (11) in the header."""

from pathlib import Path

import pytest

from dawr_mj.analysis.margins import margins
from dawr_mj.builders.experiment import build
from dawr_mj.runners.setup_warnings import hold_warnings, over_range_note
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import ROOT, SCENARIOS, paper_document, run_cli, run_cli_on_terminal, screen_lines

UR5_ELBOW = Path(__file__).resolve().parent / "scenarios" / "ur5_elbow.yaml"
ELBOW_WARNING = (
    "ur5_elbow: warning: elbow_joint cannot be held: d = 200 N m exceeds its effort limit, friction "
    "and gravity's most help anywhere in its range (150 + 2 + 15.86 = 167.9 N m) by 32.14 N m; it will "
    "saturate for the whole window and may run away"
)


def _slider(*overrides: str):
    return build(validate_scenario(paper_document(), file="t.yaml", overrides=list(overrides)))


def test_the_paper_setup_is_noted_under_condition_11_and_not_warned_about():
    slider = _slider()
    found = margins(slider)
    assert hold_warnings("paper_position", slider, found) == []
    assert over_range_note(slider, found) == (
        "condition (11) holds on slider (d_M 98 > margin 75 N): saturation expected, the case anti-windup "
        "is for")


def test_a_push_beyond_limit_and_friction_is_warned_about_in_its_direction_and_unit():
    pushed = _slider("robot.effort_limit=50.0", "disturbances.0.value=-98.0", "plant.joint_limits=true")
    assert hold_warnings("p", pushed, margins(pushed)) == [
        "p: warning: slider cannot be held: d = -98 N exceeds its effort limit, friction and gravity's most "
        "help anywhere in its range (50 + 25 + 0 = 75 N) by 23 N; it will saturate for the whole window and "
        "be driven to its stop"]


def test_a_negative_margin_is_said_to_come_from_gravity_and_friction_alone():
    weak = _slider("robot.effort_limit=20.0", "disturbances=[]")
    assert over_range_note(weak, margins(weak)) == (
        "condition (11) holds on slider (d_M 0 > margin -5 N: gravity and friction alone exceed the limit "
        "in part of the range): saturation expected, the case anti-windup is for")


def test_a_setup_whose_margins_exceed_the_disturbance_is_noted_as_such():
    held = _slider("robot.effort_limit=130.0")
    assert over_range_note(held, margins(held)) == (
        "condition (11) holds on no joint: every margin of eq. (10) exceeds the disturbance")


def test_the_ur5_elbow_cannot_be_held_and_only_the_elbow():
    ur5 = build(load_scenario(UR5_ELBOW))
    found = margins(ur5)
    assert found.unholdable.tolist() == [False, False, True, False, False, False]
    assert hold_warnings("ur5_elbow", ur5, found) == [ELBOW_WARNING]
    assert f"```text\n{ELBOW_WARNING}\n```" in (ROOT / "README.md").read_text()  # README quotes it as printed


@pytest.fixture(scope="module")
def ur5_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ur5_elbow")
    # one joint's figure panels: the figures of six would take longer than the run
    return out, run_cli("run", str(UR5_ELBOW), "--out", str(out), "--no-rerun", "--no-sensitivity",
                        "--joints", "elbow_joint")


@pytest.mark.slow
def test_the_ur5_run_warns_on_stderr_and_notes_condition_11_in_its_header(ur5_run):
    out, proc = ur5_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ELBOW_WARNING + "\n"  # piped: the warning, and no progress
    heading = proc.stdout.replace("\n  ", " ").splitlines()[:3]  # the heading's lines, unwrapped
    assert heading[2] == ("condition (11) holds on elbow_joint (d_M 200 > margin 132.1 N m): saturation "
                          "expected, the case anti-windup is for")
    assert max(map(len, proc.stdout.splitlines())) <= 100  # wrapped to the table's width
    assert (out / "metrics.json").is_file()  # a warning, not a refusal: the run is complete
    # what the warning foretold: the elbow is driven through turns, the table marks no row failed
    assert "failed" not in proc.stdout


@pytest.mark.slow
def test_on_a_terminal_the_warning_comes_after_the_build_and_before_the_bar(tmp_path):
    short = ["--set", "duration=0.5", "--set", "disturbances.0.end=0.45", "--joints", "elbow_joint"]
    proc = run_cli_on_terminal("run", str(UR5_ELBOW), "--out", str(tmp_path), "--no-rerun",
                               "--no-sensitivity", *short)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in screen_lines(proc.stderr) if line]
    assert lines[0].startswith("ur5_elbow: build ... ") and lines[0].endswith(" s")
    assert lines[1] == ELBOW_WARNING
    assert lines[2].startswith("ur5_elbow  0.5/0.5 s sim |")


@pytest.mark.slow
def test_check_warns_before_each_run_too(tmp_path):
    document = (SCENARIOS / "paper_position.yaml").read_text()
    for old, new in [("name: paper_position", "name: weak"), ("duration: 10.0", "duration: 1.5"),
                     ("effort_limit: 100.0", "effort_limit: 50.0"), ("end: 4.0", "end: 1.2")]:
        assert old in document
        document = document.replace(old, new)
    scenario = tmp_path / "weak.yaml"
    scenario.write_text(document)
    proc = run_cli("check", str(scenario))
    assert proc.stderr.splitlines()[0].startswith("weak: warning: slider cannot be held: d = 98 N exceeds")
    assert "weak (" in proc.stdout  # and then it ran, and its bounds were judged
