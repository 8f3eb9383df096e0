"""`dawr-mj replay PATH`: open a recording in the rerun viewer, or say why it cannot open here.

PATH is a run folder holding `recording.rrd` (what `dawr-mj run` writes) or an `.rrd` file. The
viewer is a desktop window. Where it cannot open (Linux or BSD without DISPLAY or WAYLAND_DISPLAY,
e.g. over ssh or in CI; no viewer binary; a viewer that exits with an error) the command fails
with one line saying why and giving the command to run on a machine that can (exit 2).

The viewer also serves its recordings to other viewers over gRPC, by default on every network
interface of the machine: replay binds it to 127.0.0.1 (`VIEWER_BIND`).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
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


class ViewerUnavailable(DawrError):
    """The viewer cannot open here: no display, no viewer binary, or the viewer failed."""


VIEWER_BIND = ("--bind", "127.0.0.1")
"""rerun's option for the address its server listens on: this machine only."""
ANSI_COLOURS = re.compile(r"\x1b\[[0-9;]*m")  # the colours of rerun's log lines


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
    """The command that starts the viewer: `rerun` on PATH (what a user would type), else the
    binary bundled with rerun-sdk. The binary itself, not `python -m rerun_cli`, whose exit code is
    always 0 (rerun-sdk 0.41), so that a viewer that fails is seen to."""
    found = shutil.which("rerun")
    if found:
        return [found]
    bundled = bundled_viewer()
    return [str(bundled)] if bundled else None


def bundled_viewer() -> Path | None:
    """The viewer binary rerun-sdk ships (`rerun_cli/rerun`), or None. `rerun` on PATH is often a
    wrapper (a pip console script, a pyenv shim) that runs it as a child: stopping the wrapper
    would leave the viewer running."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin and (Path(spec.origin).parent / "rerun").is_file():
        return Path(spec.origin).parent / "rerun"
    return None


def replay(path: Path) -> int:
    """Open `path` in the viewer (listening on 127.0.0.1 only) and wait for it to close. Raises
    `RecordingNotFound` for a path that holds no recording and `ViewerUnavailable`, with the
    command to run elsewhere, when no viewer can open here or it exits with an error."""
    rrd = resolve_recording(path).resolve()
    elsewhere = f"open it where there is one: rerun {shlex.quote(str(rrd))}"
    problem = display_problem()
    if problem is not None:
        raise ViewerUnavailable(f"cannot open the viewer here: {problem}; {elsewhere}")
    command = [*viewer_command(), *VIEWER_BIND, str(rrd)]
    print(f"opening {rrd} in the rerun viewer")
    with tempfile.TemporaryFile() as log:  # a file, not a pipe: a long session never fills it up
        try:
            code = subprocess.call(command, stdin=subprocess.DEVNULL, stderr=log)
        except OSError as exc:
            raise ViewerUnavailable(
                f"cannot start the rerun viewer {command[0]}: {exc.strerror or exc}; {elsewhere}"
            ) from None
        if code != 0:
            log.seek(0)
            text = ANSI_COLOURS.sub("", log.read().decode(errors="replace"))
            lines = [line.strip() for line in text.splitlines()]
            said = next((line for line in reversed(lines) if line), "no message")
            raise ViewerUnavailable(
                f"the rerun viewer ({command[0]}) failed with exit code {code}: {said}; {elsewhere}"
            )
    return 0
