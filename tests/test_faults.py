"""A run that diverges stops, says when and why, keeps what it recorded; runs are deterministic."""

import json

import numpy as np
import pytest

from dawr_mj.artifacts import json_ready
from dawr_mj.build import build
from dawr_mj.run import run_scenario
from dawr_mj.scenario import validate_scenario
from dawr_mj.simulate import simulate
from tests.conftest import paper_document, run_cli


def _unstable():
    # kd h = 3: semi-implicit Euler cannot follow eq. (18)'s own dynamics [[0, 1], [-kp, -kd]],
    # so DAW's state blows up (and the unclamped twin's torque passes 1e10); `none` stays finite.
    doc = paper_document()
    doc["duration"] = 4.5
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    return validate_scenario(doc, file="unstable.yaml")


@pytest.mark.parametrize("fast", [True, False])
def test_diverging_row_is_marked_and_the_others_finish(fast):
    result = simulate(build(_unstable()), fast=fast)
    daw = result.traces["daw"]
    assert daw.status == "diverged"
    assert 0 < daw.diverged_at < 4.5 and "unstable" in daw.reason
    assert 0 < daw.t.size < 4500 and np.all(np.isfinite(daw.x_aw))  # kept up to the failure
    none = result.traces["none"]
    assert none.status == "ok" and none.t.size == 4500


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


def test_same_scenario_gives_byte_identical_metrics(tmp_path):
    outs = []
    for name in ("a", "b"):
        proc = run_cli(
            "run",
            "scenarios/paper_position.yaml",
            "--out",
            str(tmp_path / name),
            "--no-rerun",
            "--set",
            "duration=5.0",
        )
        assert proc.returncode == 0, proc.stderr
        outs.append((tmp_path / name / "metrics.json").read_bytes())
    assert outs[0] == outs[1]


def test_in_process_runs_are_identical():
    doc = paper_document()
    doc["duration"] = 4.5
    a = run_scenario(validate_scenario(doc, file="t.yaml"))
    b = run_scenario(validate_scenario(doc, file="t.yaml"))
    assert json.dumps(json_ready(a.metrics_document())) == json.dumps(json_ready(b.metrics_document()))
    assert np.array_equal(a.result.traces["daw"].x_c, b.result.traces["daw"].x_c)
