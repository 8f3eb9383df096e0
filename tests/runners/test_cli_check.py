"""`dawr-mj check` as CI runs it: a real subprocess, its rows and its exit codes 1 and 2 (CI's own
`dawr-mj check scenarios/` is the shipped scenarios' exit 0)."""

from pathlib import Path

import yaml

from tests.conftest import paper_document, run_cli


def _scenario(write_scenario, expect, name="scenario.yaml"):
    doc = paper_document()
    doc["expect"] = expect
    return write_scenario(doc, name)


def test_without_a_path_check_runs_the_scenarios_folder_of_the_working_folder_and_exits_0(tmp_path):
    doc = paper_document()
    doc.update(duration=2.0, expect={"daw": {"overshoot": {"max": 0.04}}})
    doc["disturbances"][0]["end"] = 1.5
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "short.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    result = run_cli("check", cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == f"paper_position ({Path('scenarios') / 'short.yaml'}): 1 of 1 hold"
    assert lines[-1] == "1 of 1 expectations hold" and result.stderr == ""


def test_a_false_expectation_exits_1_and_shows_the_measured_value(write_scenario):
    path = _scenario(write_scenario, {
        "none": {"overshoot": {"min": 0.2}},  # true: 0.239 m
        "daw": {"overshoot": {"max": 0.01}},  # false: 0.0305 m
    })
    result = run_cli("check", str(path))
    assert result.returncode == 1, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == f"paper_position ({path}): 1 of 2 hold"
    # rows in the file's order (write_scenario's yaml.safe_dump sorts the keys)
    assert lines[3].split() == ["daw", "overshoot", "slider", "0.03052", "<=", "0.01", "FAIL"]
    assert lines[4].split() == ["none", "overshoot", "slider", "0.2391", ">=", "0.2", "PASS"]
    assert lines[-1] == "1 of 2 expectations hold; 1 FAILED"
    assert result.stderr == ""


def test_a_bad_expect_block_exits_2_with_the_field_and_runs_nothing(write_scenario):
    good = _scenario(write_scenario, {"daw": {"overshoot": {"max": 0.04}}}, "good.yaml")
    bad = _scenario(write_scenario, {"daw": {"overshot": {"max": 0.04}}}, "bad.yaml")
    result = run_cli("check", str(good), str(bad))
    assert result.returncode == 2
    assert result.stdout == ""  # the good scenario was not run either
    wanted = f"error: {bad}: field 'expect.daw.overshot': got 'overshot'; input should be 'overshoot', "
    assert result.stderr.startswith(wanted)
    assert "Traceback" not in result.stderr


def test_an_expectation_on_a_compensator_the_scenario_does_not_run_exits_2(write_scenario):
    path = _scenario(write_scenario, {"clamp": {"overshoot": {"max": 0.1}}})
    result = run_cli("check", str(path))
    assert result.returncode == 2
    assert result.stderr == (
        f"error: {path}: field 'expect.clamp': got 'clamp'; one of the scenario's compensators "
        "(none, daw) or 'unsaturated' (the twin)\n"
    )


def test_a_missing_path_exits_2(tmp_path):
    result = run_cli("check", str(tmp_path / "missing"))
    assert result.returncode == 2
    assert result.stderr == f"error: {tmp_path / 'missing'}: no such scenario file or folder\n"
