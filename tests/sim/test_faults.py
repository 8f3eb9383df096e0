"""A run that diverges stops, says when and why, keeps what it recorded; runs are deterministic."""

import json

import numpy as np
import pytest

from dawr_mj.artifacts import json_ready
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.io.locked_versions import lock_status
from dawr_mj.runners.run import run_scenario, write_outputs
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import ARM_RUN, SCENARIOS, paper_document, run_cli, shipped_document
from tests.oracle_loop import simulate_oracle


def _unstable():
    # kd h = 3: semi-implicit Euler cannot follow eq. (18)'s own dynamics [[0, 1], [-kp, -kd]],
    # so DAW's state blows up (and the unclamped twin's torque passes 1e10); `none` stays finite.
    doc = paper_document()
    doc["duration"] = 4.5
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    return validate_scenario(doc, file="unstable.yaml")


@pytest.mark.parametrize("loop", [simulate, simulate_oracle], ids=["batched", "oracle"])
def test_diverging_row_is_marked_and_the_others_finish(loop):
    result = loop(build(_unstable()))
    daw = result.traces["daw"]
    assert daw.status == "diverged"
    assert 0 < daw.diverged_at < 4.5 and "unstable" in daw.reason
    assert 0 < daw.t.size < 4500 and np.all(np.isfinite(daw.x_aw))  # kept up to the failure
    none = result.traces["none"]
    assert none.status == "ok" and none.t.size == 4500


@pytest.mark.slow
def test_divergence_is_reported_in_metrics_json(tmp_path, write_scenario):
    doc = paper_document()
    doc["duration"] = 4.5
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    proc = run_cli("run", str(write_scenario(doc)), "--out", str(tmp_path / "o"), "--no-rerun")
    assert proc.returncode == 0, proc.stderr
    assert "daw: diverged at t =" in proc.stdout
    metrics = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert metrics["compensators"]["daw"]["status"] == "diverged"
    assert metrics["compensators"]["daw"]["diverged_at"] > 0 and metrics["compensators"]["daw"]["reason"]
    assert metrics["compensators"]["none"]["status"] == "ok"


@pytest.mark.slow
def test_same_scenario_gives_byte_identical_metrics(cli_run):
    outs = []
    for again in (0, 1):  # two runs (tests/sim/test_tables.py compares their traces.parquet)
        out, proc = cli_run("run", str(SCENARIOS / "paper_position.yaml"), "--no-rerun",
                            "--set", "duration=5.0", again=again)
        assert proc.returncode == 0, proc.stderr
        outs.append((out / "metrics.json").read_bytes())
    assert outs[0] == outs[1]


def test_in_process_runs_are_identical():
    doc = paper_document()
    doc["duration"] = 4.5
    a = run_scenario(validate_scenario(doc, file="t.yaml"))
    b = run_scenario(validate_scenario(doc, file="t.yaml"))
    assert json.dumps(json_ready(a.metrics_document())) == json.dumps(json_ready(b.metrics_document()))
    assert np.array_equal(a.result.traces["daw"].x_c, b.result.traces["daw"].x_c)


def _unstable_arm():
    # the slider's recipe on the Panda (kd h = 3): DAW's state and the twin's torque blow up,
    # `none` (clamped, no compensator state) stays finite
    doc = shipped_document("panda_push")
    doc["duration"] = 0.3
    doc["disturbances"] = []
    move = {"to": [0.5, 0.5, 0.0, 0.3, 0.0, 0.0, 0.0], "start": 0.05, "duration": 0.2}
    doc["reference"] = {"kind": "minimum_jerk", "moves": [move]}
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    return validate_scenario(doc, file="unstable_arm.yaml")


@pytest.mark.parametrize("loop", [simulate, simulate_oracle], ids=["batched", "oracle"])
def test_a_diverging_arm_row_is_marked_and_the_others_finish(loop):
    result = loop(build(_unstable_arm()))
    for trace in (result.traces["daw"], result.twin):
        assert trace.status == "diverged" and "unstable" in trace.reason
        assert 0 < trace.diverged_at < 0.3 and trace.t.size == round(trace.diverged_at / 1e-3)
        assert np.all(np.isfinite(trace.u)) and np.all(np.abs(trace.u) < 1e10)  # kept up to the failure
    none = result.traces["none"]
    assert none.status == "ok" and none.t.size == 300


@pytest.mark.slow
def test_a_diverged_arm_run_writes_metrics_figures_and_a_recording_up_to_the_divergence(tmp_path):
    from tests.io.recording.test_recording import assert_follows, read_entities

    outcome = run_scenario(_unstable_arm())
    written = write_outputs(outcome, tmp_path, recording=True)
    names = {"metrics.json", "traces.parquet", "overlay.png", "none.png", "daw.png", "recording.rrd",
             "report.html"}
    assert {p.name for p in written} == names
    for png in ("overlay.png", "daw.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["compensators"]["daw"]["status"] == "diverged"
    assert metrics["unsaturated"]["status"] == "diverged"
    assert metrics["compensators"]["none"]["status"] == "ok"
    entities = read_entities(tmp_path / "recording.rrd")
    for run, trace in [("daw", outcome.result.traces["daw"]), ("unsaturated", outcome.result.twin),
                       ("none", outcome.result.traces["none"])]:
        assert_follows(entities, f"{run}/panda_joint4/q", trace.t, trace.q[:, 3])  # up to its end


@pytest.mark.slow
def test_an_arm_scenario_gives_byte_identical_metrics_and_a_separate_run_info(cli_run):
    outs = []
    for again in (0, 1):
        out, proc = cli_run(*ARM_RUN, again=again)
        assert proc.returncode == 0, proc.stderr
        outs.append((out / "metrics.json").read_bytes())
        info = json.loads((out / "run_info.json").read_text())
        assert info["command"] == ["dawr-mj", *ARM_RUN, "--out", str(out)]
        assert info["versions"]["mujoco"] and info["versions"]["pin"] and info["started"] <= info["finished"]
        assert info["lock"] == lock_status().as_json()  # the same Python as this one
        assert len(info["source_sha256"]) == 64
    assert outs[0] == outs[1]
    assert max(json.loads(outs[0])["compensators"]["daw"]["saturated_fraction"].values()) > 0  # it saturated
    assert b"started" not in outs[0]
