"""`dawr-mj replay PATH`: open a recording in the rerun viewer, or say why it cannot open here.

PATH is a run folder holding `recording.rrd` (what `dawr-mj run` writes) or an `.rrd` file. The
viewer is a desktop window. Where it cannot open (Linux or BSD without DISPLAY or WAYLAND_DISPLAY,
e.g. over ssh or in CI; no viewer binary; a viewer that exits with an error) the command fails
with one line saying why and giving the command to run on a machine that can (exit 2); without a
display, that line names `--web` and `--screenshot` first, which need none.

`dawr-mj replay PATH --web [--port N]` (`serve_web`) needs no display: rerun serves its web viewer
over HTTP and the recording over gRPC, and the command prints the URL to open in a browser (it
opens none itself) and serves until Ctrl-C.

The viewer also serves its recordings to other viewers over gRPC, by default on every network
interface of the machine: replay binds it, and the web viewer's HTTP server, to 127.0.0.1
(`VIEWER_BIND`).

The recording is read whole before any viewer starts (`dawr_mj.io.rrd_file`): a damaged or
truncated file is refused at once instead of being served, or waited for. The viewer never
outlives replay: it is stopped on the way out (Ctrl-C, SIGTERM turned into Ctrl-C by the command,
an error) and killed by the kernel if replay itself is killed (`start_viewer`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path
from typing import NoReturn

from dawr_mj.errors import DawrError
from dawr_mj.io.rrd_file import open_recording
from dawr_mj.runners.lifetime import dying_with_this_process


class ViewerUnavailable(DawrError):
    """The viewer cannot open here: no display, no viewer binary, or the viewer failed."""


VIEWER_BIND = ("--bind", "127.0.0.1")
"""rerun's option for the address its server listens on: this machine only."""
ANSI_COLOURS = re.compile(r"\x1b\[[0-9;]*m")  # the colours of rerun's log lines


NO_DISPLAY = "no display (DISPLAY and WAYLAND_DISPLAY are not set)"


def display_problem() -> str | None:
    """Why no viewer window can open here, or None if it can."""
    has_display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    # macOS and Windows always have a window server; other systems show windows through X11/Wayland
    if sys.platform not in ("darwin", "win32") and not has_display:
        return NO_DISPLAY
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
    `RecordingNotFound` for a path that holds no recording, `RecordingDamaged` for one rerun
    cannot read whole, and `ViewerUnavailable`, with the command to run elsewhere, when no viewer
    can open here or it exits with an error. Ctrl-C (KeyboardInterrupt) stops the viewer, then
    propagates."""
    rrd = open_recording(path)
    elsewhere = f"open it where there is one: rerun {shlex.quote(str(rrd))}"
    problem = display_problem()
    if problem == NO_DISPLAY:  # --web and --screenshot need no display: they come first
        given = f"dawr-mj replay {shlex.quote(str(path))}"
        raise ViewerUnavailable(f"cannot open the viewer here: {problem}; serve it to a browser with "
                                f"{given} --web, render a frame with {given} --screenshot T --out FILE.png, "
                                f"or {elsewhere}")
    if problem is not None:
        raise ViewerUnavailable(f"cannot open the viewer here: {problem}; {elsewhere}")
    command = [*viewer_command(), *VIEWER_BIND, str(rrd)]
    print(f"opening {rrd} in the rerun viewer", flush=True)
    with tempfile.TemporaryFile() as log:  # a file, not a pipe: a long session never fills it up
        viewer = start_viewer(command, log, advice=elsewhere)
        try:
            code = viewer.wait()
        finally:
            stop_viewer(viewer)
        if code != 0:
            raise ViewerUnavailable(
                f"the rerun viewer ({command[0]}) failed with exit code {code}: {last_line(log)}; {elsewhere}"
            )
    return 0


class PortUnavailable(DawrError):
    """The port asked for cannot be listened on here (taken, or not allowed)."""


WEB_START_TIMEOUT = 60.0
"""[s] for the web viewer's HTTP server to answer after it is started."""


def serve_web(path: Path, port: int | None = None) -> NoReturn:
    """Serve `path`'s recording to a browser until Ctrl-C: rerun's web viewer over HTTP on
    127.0.0.1:`port` (a free port if None), the recording over gRPC on another free port of
    127.0.0.1. Prints one line on stdout, `open URL`, once the page answers. Ctrl-C
    (KeyboardInterrupt) stops the viewer, then propagates. Raises `RecordingNotFound`,
    `RecordingDamaged`, `PortUnavailable` for a `port` taken or not allowed, `ViewerUnavailable`
    when the viewer cannot start or exits."""
    rrd = open_recording(path)
    binary = bundled_viewer()  # the binary itself, so that stopping it stops the servers
    command = [str(binary)] if binary else viewer_command()
    if command is None:
        raise ViewerUnavailable("no rerun viewer found (pip install rerun-sdk provides it)")
    if port is not None:
        require_free_port(port)
    web_port = port if port is not None else free_port()
    grpc_port = free_port(other_than=web_port)
    # --serve-web: what --web-viewer does, less opening a browser itself (on the machine that serves,
    # perhaps not the user's) as a child that stopping the viewer's process group would kill
    argv = [*command, "--serve-web", *VIEWER_BIND, "--web-viewer-port", str(web_port),
            "--port", str(grpc_port), str(rrd)]
    with tempfile.TemporaryFile() as log:  # a file, not a pipe: a long session never fills it up
        viewer = start_viewer(argv, log)
        try:
            _wait_for_page(viewer, web_port, log)
            proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
            print(f"open http://127.0.0.1:{web_port}/?url={proxy}", flush=True)
            print(f"serving {rrd} on 127.0.0.1 only; Ctrl-C stops", file=sys.stderr, flush=True)
            code = viewer.wait()
            raise ViewerUnavailable(f"the rerun web viewer exited with code {code}: {last_line(log)}")
        finally:
            stop_viewer(viewer)


def _wait_for_page(viewer: subprocess.Popen, port: int, log) -> None:
    """Return once the web viewer's page answers on 127.0.0.1:`port`; a viewer that exits says why."""
    deadline = time.monotonic() + WEB_START_TIMEOUT
    while time.monotonic() < deadline:
        code = viewer.poll()
        if code is not None:
            raise ViewerUnavailable(f"the rerun web viewer exited with code {code}: {last_line(log)}")
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2.0) as page:
                if page.status == 200:
                    return
        except (urllib.error.URLError, OSError):  # not listening yet
            pass
        time.sleep(0.2)
    raise ViewerUnavailable(f"the rerun web viewer did not answer on 127.0.0.1:{port} within "
                            f"{WEB_START_TIMEOUT:g} s")


def require_free_port(port: int) -> None:
    """Raise `PortUnavailable` if nothing may listen on 127.0.0.1:`port` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        # a closed connection's TIME_WAIT does not own the port; a listener does
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            raise PortUnavailable(f"--port {port}: cannot listen on 127.0.0.1:{port} "
                                  f"({exc.strerror or exc}); give a free port, or leave --port out "
                                  "for a free one") from None


def free_port(other_than: int | None = None) -> int:
    """A port nothing listens on now, on 127.0.0.1 (the viewer binds it a moment later)."""
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        if port != other_than:
            return port


def start_viewer(argv: list[str], log, *, advice: str = "") -> subprocess.Popen:
    """Start the viewer, its output into `log`: in its own session, so that `stop_viewer` stops
    it with whatever it starts, and killed by the kernel if this process ends without stopping
    it (SIGKILL: `lifetime`). Called from the main thread (the kernel watches the thread that
    starts it). `advice` ends the message of a viewer that cannot be started."""
    try:
        return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                start_new_session=True, preexec_fn=dying_with_this_process())
    except OSError as exc:
        raise ViewerUnavailable(f"cannot start the rerun viewer {argv[0]}: {exc.strerror or exc}"
                                + (f"; {advice}" if advice else "")) from None


def stop_viewer(viewer: subprocess.Popen) -> None:
    """Stop the viewer's whole process group: SIGTERM, then SIGKILL after 10 s. Ctrl-C and SIGTERM
    wait until it is done (a second Ctrl-C must not leave the viewer running), then take effect."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    masking = hasattr(signal, "pthread_sigmask")
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, blocked) if masking else None
    try:
        for sig, wait in ((signal.SIGTERM, 10.0), (signal.SIGKILL, None)):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(viewer.pid, sig)
            try:
                viewer.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
            with contextlib.suppress(ProcessLookupError):  # whatever it started and left behind
                os.killpg(viewer.pid, signal.SIGKILL)
            return
    finally:
        if masking:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def last_line(log) -> str:
    """The last line the viewer wrote to `log` (a binary file), without its colours."""
    log.seek(0)
    text = ANSI_COLOURS.sub("", log.read().decode(errors="replace"))
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else "no message"
