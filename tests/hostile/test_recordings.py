"""Recordings given to `dawr-mj replay` that are not whole ones, and paths that are no recording.

A file with a recording's name and first bytes but garbage behind them, or a real recording cut
short (a copy interrupted, a disk that filled up), is refused at once in one line naming the file
(exit 2), before any viewer starts: natively, with `--web` (which would otherwise serve it) and
with `--screenshot` (which would otherwise wait minutes for the viewer to load it). A path that
is no recording is refused before rerun is even imported.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.hostile.test_outputs import PAPER, TINY

MODES = {"native": [], "web": ["--web"], "screenshot": ["--screenshot", "0.1", "--out"]}
"""replay's three ways to show a recording (--out's FILE.png is added by the test)."""


@pytest.fixture(scope="module")
def whole(cli_run):
    """The bytes of a real recording (0.3 s of sec. 5.1)."""
    folder, proc = cli_run("run", PAPER, *TINY)
    assert proc.returncode == 0, proc.stderr
    return (folder / "recording.rrd").read_bytes()


def _args(mode: str, tmp_path) -> list[str]:
    return [*MODES[mode], *([str(tmp_path / "shot.png")] if mode == "screenshot" else [])]


def _replay(rrd, mode: str, tmp_path) -> subprocess.CompletedProcess:
    """`dawr-mj replay RRD` in `mode`, on a machine without a display; a viewer that started
    would make it wait far longer than the timeout."""
    env = {key: value for key, value in os.environ.items() if key not in ("DISPLAY", "WAYLAND_DISPLAY")}
    command = [sys.executable, "-m", "dawr_mj", "replay", str(rrd), *_args(mode, tmp_path)]
    return subprocess.run(command, cwd=ROOT, env={**env, "PYTHONPATH": str(ROOT)}, capture_output=True,
                          text=True, timeout=90)


def _assert_refused(proc: subprocess.CompletedProcess, rrd, says: str, tmp_path) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stdout == "" and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {rrd}: {says}"), proc.stderr
    assert not (tmp_path / "shot.png").exists()


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
def test_garbage_behind_a_recordings_first_bytes_is_refused_before_any_viewer_starts(tmp_path, mode):
    rrd = tmp_path / "recording.rrd"
    rrd.write_bytes(b"RRF2" + os.urandom(4096))
    _assert_refused(_replay(rrd, mode, tmp_path), rrd, "not a whole rerun recording", tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("cut", ["half", "the last byte"])
def test_a_recording_cut_short_is_refused_before_any_viewer_starts(whole, tmp_path, mode, cut):
    """Cut in a message, rerun cannot decode the file; without its last byte, every message still
    decodes but the footer is gone."""
    rrd = tmp_path / "run" / "recording.rrd"
    rrd.parent.mkdir()
    rrd.write_bytes(whole[: len(whole) // 2] if cut == "half" else whole[:-1])
    _assert_refused(_replay(rrd.parent, mode, tmp_path), rrd, "not a whole rerun recording", tmp_path)


WHAT_IS_IMPORTED = """\
import json, sys
from dawr_mj.runners.cli import main
code = main(sys.argv[1:])
print(json.dumps(sorted({name.split(".")[0] for name in sys.modules} & {"rerun", "numpy", "mujoco"})))
sys.exit(code)
"""
"""dawr-mj's `main` on the command line's arguments, then the heavy packages it imported."""


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize(("name", "says"), [
    ("missing.rrd", "no such file or folder"),
    ("metrics.json", "not a rerun recording (its name does not end in .rrd)"),
    ("folder", "no recording.rrd in this folder"),
])
def test_a_path_that_is_no_recording_is_refused_before_rerun_is_imported(tmp_path, mode, name, says):
    (tmp_path / "metrics.json").write_text("{}")
    (tmp_path / "folder").mkdir()
    path = tmp_path / name
    command = [sys.executable, "-c", WHAT_IS_IMPORTED, "replay", str(path), *_args(mode, tmp_path)]
    proc = subprocess.run(command, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and json.loads(proc.stdout) == []
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith(f"error: {path}: {says}")
