"""`dawr-mj replay PATH --screenshot T --out FILE.png`: the viewer's picture of a recording at
sim time T, rendered without a window.

rerun's viewer runs headless (`rerun --headless`: an offscreen harness on wgpu; on a machine
without a GPU, software Vulkan such as Debian's mesa-vulkan-drivers is enough) with its server on
127.0.0.1 and a free port. rerun's `ViewerClient` then waits until the recording has loaded, puts
the time cursor at T, and asks for the screenshot. The viewer is stopped whatever happens.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from pathlib import Path

from dawr_mj.artifacts import replacing
from dawr_mj.io.recording import TIMELINE
from dawr_mj.io.rrd_file import open_recording
from dawr_mj.runners.replay import (
    VIEWER_BIND,
    ViewerUnavailable,
    bundled_viewer,
    free_port,
    last_line,
    start_viewer,
    stop_viewer,
    viewer_command,
)

LOAD_TIMEOUT = 120.0
"""[s] for the viewer to start and load the recording (software rendering is slow)."""
SETTLE = 2.0
"""[s] after the time cursor moves, for the views to draw the new time before the picture."""
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_VULKAN_DRIVERS = "/usr/share/vulkan/icd.d"  # where Linux's Vulkan loader finds installed drivers


def screenshot(path: Path, at: float, out: Path, *, size: tuple[int, int] = (1920, 1080)) -> Path:
    """Write the viewer's PNG of the recording `path` (a run folder or an .rrd) at sim time `at`
    [s] to `out` (atomically); returns `out`. Raises `ViewerUnavailable` with the reason (no
    viewer, no renderer, a time outside the recording, a viewer that does not answer),
    `RecordingNotFound` or `RecordingDamaged`. Ctrl-C (KeyboardInterrupt) stops the viewer, then
    propagates."""
    from rerun.experimental import ViewerClient

    rrd = open_recording(path)
    bundled = bundled_viewer()  # the binary itself, so that stopping it stops the viewer
    command = [str(bundled)] if bundled else viewer_command()
    if command is None:
        raise ViewerUnavailable("no rerun viewer found (pip install rerun-sdk provides it)")
    port = free_port()
    argv = [*command, "--headless", *VIEWER_BIND, "--port", str(port),
            "--window-size", f"{size[0]}x{size[1]}", str(rrd)]
    with tempfile.TemporaryFile() as log:
        viewer = start_viewer(argv, log)  # never outlives this process, however it ends
        try:
            client = _connect(ViewerClient, viewer, port, log)
            start, end = _timeline(client, viewer, log)
            if not start - 1e-9 <= at <= end + 1e-9:
                raise ViewerUnavailable(f"--screenshot {at:g}: the recording spans {start:g} to {end:g} s of "
                                        f"{TIMELINE}; give a time within it")
            client.set_time(TIMELINE, duration=at, play_state="paused")
            time.sleep(SETTLE)
            with replacing(Path(out)) as tmp:
                png = client.take_screenshot()
                if not png.startswith(PNG_SIGNATURE):
                    raise ViewerUnavailable("the rerun viewer returned no PNG image for the screenshot")
                Path(tmp).write_bytes(png)
        finally:
            stop_viewer(viewer)
    return Path(out)


def _connect(client_class, viewer: subprocess.Popen, port: int, log):
    """The client of the viewer on `port`, once it answers; a viewer that exits says why."""
    deadline = time.monotonic() + LOAD_TIMEOUT
    while time.monotonic() < deadline:
        _require_running(viewer, log)
        try:
            return client_class.connect(f"rerun+http://127.0.0.1:{port}/proxy")
        except Exception:  # noqa: BLE001 - not listening yet: rerun raises its own connection errors
            time.sleep(0.5)
    raise ViewerUnavailable(f"the headless rerun viewer did not answer within {LOAD_TIMEOUT:g} s")


def _timeline(client, viewer: subprocess.Popen, log) -> tuple[float, float]:
    """[start, end] [s] of the recording's sim_time once the viewer has loaded it."""
    deadline = time.monotonic() + LOAD_TIMEOUT
    while time.monotonic() < deadline:
        _require_running(viewer, log)
        try:
            state = client.get_state()
        except Exception:  # noqa: BLE001 - the viewer is still starting its UI
            state = None
        if state is not None and state.recordings and not state.loading:
            for timeline in state.recordings[0].timelines:
                if timeline.name == TIMELINE:
                    return timeline.start / 1e9, timeline.end / 1e9
            raise ViewerUnavailable(f"the recording has no {TIMELINE} timeline: not written by dawr-mj")
        time.sleep(0.5)
    raise ViewerUnavailable(f"the headless rerun viewer did not load the recording within {LOAD_TIMEOUT:g} s")


def _require_running(viewer: subprocess.Popen, log) -> None:
    code = viewer.poll()
    if code is None:
        return
    said = last_line(log)
    hint = "" if os.path.exists(_VULKAN_DRIVERS) else "; no Vulkan driver found (Debian: mesa-vulkan-drivers)"
    raise ViewerUnavailable(f"the headless rerun viewer exited with code {code}: {said}{hint}")
