"""`dawr-mj run` writes recording.rrd (or not, with --no-rerun); `dawr-mj replay` opens it."""

import json
import os
import subprocess

import numpy as np
import pytest
from rerun.chunk import RrdReader

from dawr_mj.replay import viewer_command
from tests.conftest import SCENARIOS, SHORT, run_cli


@pytest.fixture(scope="module")
def run_folders(tmp_path_factory):
    """One run with the recording and one without, through the real command line."""
    base = tmp_path_factory.mktemp("runs")
    scenario = str(SCENARIOS / "paper_position.yaml")
    with_rrd = run_cli("run", scenario, "--out", str(base / "with"), *SHORT)
    without = run_cli("run", scenario, "--out", str(base / "without"), "--no-rerun", *SHORT)
    return base, with_rrd, without


@pytest.fixture
def no_display(monkeypatch):
    """The environment of a headless machine: run_cli passes os.environ on to the subprocess."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_run_writes_the_recording(run_folders):
    base, proc, _ = run_folders
    assert proc.returncode == 0, proc.stderr
    rrd = base / "with" / "recording.rrd"
    assert f"wrote {rrd}" in proc.stdout
    assert {"metrics.json", "recording.rrd"} <= {p.name for p in (base / "with").iterdir()}
    # 2 s at 1 ms: DAW's x_c thinned from 2000 samples (its peak is one of those kept, exactly)
    rows = [c for c in RrdReader(rrd).stream() if c.entity_path == "/daw/slider/x_c" and not c.is_static]
    values = np.concatenate([c.to_record_batch().column("Scalars:scalars").flatten() for c in rows])
    assert 10 < values.shape[0] < 2000
    peak = json.loads((base / "with" / "metrics.json").read_text())["compensators"]["daw"]["peak_abs_xc"]
    assert np.abs(values).max() == pytest.approx(peak, rel=1e-12)


def test_rerun_verifies_the_recording(run_folders):
    """The rerun CLI's own check: every chunk decodes and is interpreted (blueprint included)."""
    base, _, _ = run_folders
    proc = subprocess.run(
        [*viewer_command(), "rrd", "verify", str(base / "with" / "recording.rrd")],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "1 file verified without error" in proc.stdout + proc.stderr


def test_no_rerun_writes_no_recording(run_folders):
    base, _, proc = run_folders
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in (base / "without").iterdir()}
    assert "metrics.json" in names and "recording.rrd" not in names
    assert "recording.rrd" not in proc.stdout


def test_replay_without_display_fails_with_the_command_to_run_elsewhere(run_folders, no_display):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base / "with"))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == (
        "error: cannot open the viewer here: no display (DISPLAY and WAYLAND_DISPLAY are not set); "
        f"open it where there is one: rerun {base / 'with' / 'recording.rrd'}\n"
    )


def test_replay_accepts_the_rrd_file_itself(run_folders, no_display):
    base, _, _ = run_folders
    rrd = base / "with" / "recording.rrd"
    proc = run_cli("replay", str(rrd))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.rstrip().endswith(f"open it where there is one: rerun {rrd}")


def test_replay_missing_path_is_bad_input(tmp_path):
    missing = tmp_path / "nothing_here"
    proc = run_cli("replay", str(missing))
    assert proc.returncode == 2
    expected = f"error: {missing}: no such file or folder; give a run folder or an .rrd file"
    assert proc.stderr.strip() == expected
    assert "Traceback" not in proc.stderr


def test_replay_folder_without_recording_is_bad_input(run_folders):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base / "without"))
    assert proc.returncode == 2
    folder = base / "without"
    assert f"error: {folder}: no recording.rrd in this folder (was the run made with --no-rerun?)" in (
        proc.stderr
    )


def test_replay_of_a_file_that_is_no_recording_is_bad_input(run_folders):
    base, _, _ = run_folders
    metrics = base / "with" / "metrics.json"
    proc = run_cli("replay", str(metrics))
    assert proc.returncode == 2
    assert f"error: {metrics}: not a rerun recording" in proc.stderr


def test_a_pipe_is_refused_without_blocking(tmp_path):
    """Reading a FIFO for the magic bytes would wait for a writer forever."""
    fifo = tmp_path / "recording.rrd"
    os.mkfifo(fifo)
    proc = run_cli("replay", str(fifo), timeout=60)
    assert proc.returncode == 2 and "not a regular file" in proc.stderr and "Traceback" not in proc.stderr
