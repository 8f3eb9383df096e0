"""Laws that fail mid-run, and runs whose every row ends at once, through the real CLI.

- A plugin law (a module on PYTHONPATH, named by `class:`) that raises, returns the wrong shape,
  None, a complex or NaN, or calls `sys.exit`, part-way through a run: its row ends `failed` with a
  reason naming the law, the call, the step and the time; every other row runs to the end with
  the numbers it has without that law; every file is written; exit 3 with one line on stderr.
- Every row (the twin too) diverging at the first step: each marked diverged, its metrics null
  with the reason, the files written, exit 0 as for any diverged run.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pyarrow.parquet as pq
import pytest
import yaml

from dawr_mj.analysis.metrics import METRICS
from tests.conftest import ROOT, SCENARIOS

FAILING = '''
import sys

import numpy as np

from dawr_mj.compensators.base import Compensator

FAIL_AT = 100
"""The step (0.1 s at 1 ms) whose advance fails; before it, none's update."""


class _Failing(Compensator):
    name = "failing"

    def __init__(self, gains, rows):
        super().__init__(gains, rows)
        self.step = 0

    def advance(self, s):
        x_c = s.x_c + s.h * s.e
        self.step += 1
        return self.bad(x_c) if self.step > FAIL_AT else x_c


class Raises(_Failing):
    def bad(self, x_c):
        return 1 / 0


class WrongShape(_Failing):
    def bad(self, x_c):
        return np.zeros((2, 3))


class ReturnsNone(_Failing):
    def bad(self, x_c):
        return None


class ReturnsComplex(_Failing):
    def bad(self, x_c):
        return x_c + 1j


class ReturnsNaN(_Failing):
    def bad(self, x_c):
        return x_c * np.nan


class Exits(_Failing):
    def bad(self, x_c):
        sys.exit(0)


class Pushed(Compensator):
    """none's update, raising once the error passes PUSHED [m]: a point's values decide."""

    name = "pushed"

    def advance(self, s):
        if np.any(np.abs(s.e) > PUSHED):
            raise ValueError("pushed too far")
        return s.x_c + s.h * s.e


PUSHED = 0.01
'''

SHORT = ["--set", "duration=0.3", "--set", "disturbances.0.start=0.05", "--set", "disturbances.0.end=0.2"]
"""0.3 s of sec. 5.1, pushed on [0.05, 0.2) s: 300 steps, the law failing at step 100."""

CASES = {
    "Raises": "raised ZeroDivisionError('division by zero') in advance at step 100 (t = 0.1 s)",
    "WrongShape": "returned an array of shape (2, 3), expected (2, 1) in advance at step 100",
    "ReturnsNone": "returned None, expected an array of shape (2, 1) in advance at step 100",
    "ReturnsComplex": "returned an array of complex128, expected real numbers (float or int)",
    "ReturnsNaN": "produced a non-finite x_c ([nan]) in advance at step 100",
    "Exits": "raised SystemExit(0) in advance at step 100 (t = 0.1 s)",
}
"""Each plugin class and what its row's reason says (the law runs the row and its perturbed copy
for the sensitivity measure: (2, 1))."""


def _cli(*args: str, path, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(path), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "dawr_mj", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


def _scenario(folder, compensators):
    doc = yaml.safe_load((SCENARIOS / "paper_position.yaml").read_text())
    doc.update(compensators=compensators, expect={})
    path = folder / f"{len(compensators)}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _run(folder, compensators, *options):
    """`dawr-mj run` of the scenario with `compensators` into folder/out, the plugin importable."""
    (folder / "failing_laws.py").write_text(FAILING)
    scenario = _scenario(folder, compensators)
    return _cli("run", str(scenario), *SHORT, "--out", str(folder / "out"), "-q", *options, path=folder,
                cwd=folder)


def _assert_failed(proc, folder, failing: dict[str, str]):
    """The run's laws named in `failing` (label: plugin class) ended their rows at 0.1 s with
    their class's reason, one stderr line each; every other row ran to the end."""
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == len(failing) and "Traceback" not in proc.stderr, proc.stderr
    for line, (label, cls) in zip(lines, failing.items(), strict=True):
        assert line.startswith(f"error: law '{label}' ") and CASES[cls] in line, line
    doc = json.loads((folder / "out" / "metrics.json").read_text())
    rows = dict(doc["compensators"])
    for label, cls in failing.items():
        row = rows.pop(label)
        assert row["status"] == "failed" and CASES[cls] in row["reason"]
        assert row["failed_at"] == pytest.approx(0.1) and "diverged_at" not in row
        assert row["undefined"]["J"] == f"'{label}' failed at t = 0.1 s"
        assert re.search(rf"^{label} .*  failed", proc.stdout, re.MULTILINE), proc.stdout  # its status
    assert {row["status"] for row in [*rows.values(), doc["unsaturated"]]} == {"ok"}
    table = pq.read_table(folder / "out" / "traces.parquet")
    labels = table["row"].to_pylist()
    samples = {label: labels.count(label) for label in [*rows, *failing, "unsaturated"]}
    assert samples == {**dict.fromkeys(rows, 300), **dict.fromkeys(failing, 100), "unsaturated": 300}
    meta = {row["row"]: row for row in json.loads(table.schema.metadata[b"rows"])}
    for label, cls in failing.items():
        assert meta[label]["status"] == "failed" and CASES[cls] in meta[label]["reason"]
    assert "failed: the row's law" in proc.stdout
    return doc


@pytest.mark.slow
def test_a_law_that_raises_ends_its_row_and_every_other_row_and_file_is_the_same_as_without_it(tmp_path):
    """The recording, the figures and the report too; none's, daw's and the twin's metrics are
    those of the run without the law, to the bit."""
    failing = {"name": "failing", "class": "failing_laws:Raises"}
    proc = _run(tmp_path, ["none", "daw", failing])
    doc = _assert_failed(proc, tmp_path, {"failing": "Raises"})
    written = {line.rsplit("/", 1)[-1] for line in proc.stdout.splitlines() if line.startswith("wrote ")}
    assert {"metrics.json", "traces.parquet", "overlay.png", "failing.png", "recording.rrd",
            "report.html", "run_info.json"} <= written
    report = (tmp_path / "out" / "report.html").read_text()
    assert "failed: law &#x27;failing&#x27; raised ZeroDivisionError" in report
    alone = tmp_path / "alone"
    alone.mkdir()
    plain = _run(alone, ["none", "daw"], "--no-rerun")
    assert plain.returncode == 0, plain.stderr
    without = json.loads((alone / "out" / "metrics.json").read_text())
    for label in ("none", "daw"):
        assert doc["compensators"][label] == without["compensators"][label]
    assert doc["unsaturated"] == without["unsaturated"]


@pytest.mark.slow
def test_laws_that_give_back_what_is_not_x_c_or_exit_end_only_their_own_rows(tmp_path):
    """Five such laws in one batch beside daw: each fails in its own way and ends its own row."""
    failing = {cls.lower(): cls for cls in CASES if cls != "Raises"}
    laws = [{"name": label, "class": f"failing_laws:{cls}"} for label, cls in failing.items()]
    proc = _run(tmp_path, [*laws, "daw"], "--no-rerun")
    doc = _assert_failed(proc, tmp_path, failing)
    assert doc["compensators"]["daw"]["overshoot"] is not None


@pytest.mark.slow
def test_compare_with_a_failing_law_exits_3_with_every_built_in_row(tmp_path):
    (tmp_path / "failing_laws.py").write_text(FAILING)
    scenario = _scenario(tmp_path, ["none", {"name": "failing", "class": "failing_laws:Raises"}])
    proc = _cli("compare", str(scenario), *SHORT, "--out", str(tmp_path / "out"), "-q", "--no-rerun",
                "--no-sensitivity", path=tmp_path, cwd=tmp_path)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and CASES["Raises"] in lines[0], proc.stderr
    rows = json.loads((tmp_path / "out" / "metrics.json").read_text())["compensators"]
    assert rows.pop("failing")["status"] == "failed"
    assert len(rows) >= 6 and {row["status"] for row in rows.values()} == {"ok"}


@pytest.mark.slow
def test_every_row_diverging_at_the_first_step_is_a_diverged_run_with_every_metric_undefined(tmp_path):
    """A 1e9 m step: y_d'' at t = 0 alone asks for a force past 1e10 N, in every row and the twin."""
    out = tmp_path / "out"
    proc = _cli("run", str(SCENARIOS / "paper_position.yaml"), *SHORT, "--set", "reference.step=1e9",
                "--out", str(out), "-q", path=tmp_path, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    for label in ("none", "daw", "unsaturated"):
        assert f"{label}: diverged at t = 0 s: " in proc.stdout
    doc = json.loads((out / "metrics.json").read_text())
    for label, row in [*doc["compensators"].items(), ("unsaturated", doc["unsaturated"])]:
        assert row["status"] == "diverged" and row["diverged_at"] == 0.0
        assert [row[metric] for metric in METRICS] == [None] * len(METRICS)
        why = f"'{label}' diverged at t = 0 s, before its first sample"
        assert row["undefined"] == dict.fromkeys(METRICS, why)
    files = {p.name for p in out.iterdir()}
    assert {"traces.parquet", "overlay.png", "recording.rrd", "report.html"} <= files
    assert pq.read_table(out / "traces.parquet").num_rows == 0


@pytest.mark.slow
def test_in_a_sweep_a_failing_law_is_its_own_error_row_at_the_points_it_fails_at(tmp_path):
    """Two points of one batch: pushed by 98 N the law fails, unpushed it does not; the point's
    other rows stay ok, and the unpushed point's law row is ok (as it is alone)."""
    (tmp_path / "failing_laws.py").write_text(FAILING)
    scenario = _scenario(tmp_path, ["none", {"name": "pushed", "class": "failing_laws:Pushed"}])
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"scenario": str(scenario), "set": {
        "duration": 0.3, "disturbances.0.start": 0.05, "disturbances.0.end": 0.2},
        "grid": {"disturbances.0.value": [0.0, 98.0]}}, sort_keys=False))
    proc = _cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", path=tmp_path,
                cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = {(r["disturbances.0.value"], r["compensator"]): r
            for r in pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()}
    assert len(rows) == 6
    failed = rows.pop((98.0, "pushed"))
    assert failed["status"] == "error" and failed["overshoot"] is None
    assert failed["error"].startswith("law 'pushed' raised ValueError('pushed too far') in advance at step ")
    assert {key: row["status"] for key, row in rows.items()} == dict.fromkeys(rows, "ok")
