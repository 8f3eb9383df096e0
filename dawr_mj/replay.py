"""`dawr-mj replay PATH`: open a recording in the rerun viewer, or say how to open it elsewhere.

PATH is a run folder holding `recording.rrd` (what `dawr-mj run` writes) or an `.rrd` file. The
viewer is a desktop window: where there is no display (Linux or BSD without DISPLAY or
WAYLAND_DISPLAY, e.g. over ssh or in CI) or no viewer binary, the command prints the one to run
on a machine that has both, and succeeds: the recording is fine, only this machine cannot show it.
"""

from __future__ import annotations

import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from dawr_mj.errors import DawrError
from dawr_mj.recording import RECORDING_FILE

RRD_MAGIC = b"RRF"  # every .rrd starts with it (then a format digit)


class RecordingNotFound(DawrError):
    """The path given to replay is not a recording, nor a folder holding one."""


def resolve_recording(path: Path) -> Path:
    """The `.rrd` file that `path` names: the file itself or `path/recording.rrd`."""
    path = Path(path)
    if path.is_dir():
        candidate = path / RECORDING_FILE
        if not candidate.is_file():
            raise RecordingNotFound(
                f"{path}: no {RECORDING_FILE} in this folder (was the run made with --no-rerun?); "
                f"give a run folder written by `dawr-mj run` or an .rrd file"
            )
        path = candidate
    elif not path.exists():
        raise RecordingNotFound(f"{path}: no such file or folder; give a run folder or an .rrd file")
    elif not path.is_file():  # reading a pipe or a device for the magic bytes could block forever
        raise RecordingNotFound(f"{path}: not a regular file; give a run folder or an .rrd file")
    with path.open("rb") as fh:
        if fh.read(len(RRD_MAGIC)) != RRD_MAGIC:
            raise RecordingNotFound(f"{path}: not a rerun recording (an .rrd file starts with {RRD_MAGIC!r})")
    return path


def display_problem() -> str | None:
    """Why no viewer window can open here, or None if it can."""
    has_display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    # macOS and Windows always have a window server; other systems show windows through X11/Wayland
    if sys.platform not in ("darwin", "win32") and not has_display:
        return "no display (DISPLAY and WAYLAND_DISPLAY are not set)"
    if viewer_command() is None:
        return "no rerun viewer found (pip install rerun-sdk provides it)"
    return None


def viewer_command() -> list[str] | None:
    """The command that starts the viewer: rerun-sdk's bundled binary, else `rerun` on PATH."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin and (Path(spec.origin).parent / "rerun").is_file():
        return [sys.executable, "-m", "rerun_cli"]
    found = shutil.which("rerun")
    return [found] if found else None


def replay(path: Path) -> int:
    """Open `path` in the viewer and wait for it; without a display, print the command instead."""
    rrd = resolve_recording(path).resolve()
    problem = display_problem()
    if problem is not None:
        print(f"cannot open the viewer here: {problem}.")
        print("Open the recording on a machine with a display and rerun-sdk installed:")
        print(f"  rerun {shlex.quote(str(rrd))}")
        return 0
    print(f"opening {rrd} in the rerun viewer")
    return subprocess.call([*viewer_command(), str(rrd)])
