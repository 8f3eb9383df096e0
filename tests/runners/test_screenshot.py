"""`dawr-mj replay --screenshot T --out FILE.png`: rerun's own viewer, headless on software Vulkan,
renders a real recording; the picture is written, is not blank, and shows the runs' colours."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib.image
import numpy as np
import psutil
import pytest

from dawr_mj.io.figures.palette import DISTURBANCE, FIXED
from tests.conftest import (
    SCENARIOS,
    SHORT,
    STOPS,
    listening,
    run_cli,
    start_cli,
    still_listening,
    stop_once_started,
)


@pytest.fixture(scope="module")
def recording(cli_run, tmp_path_factory):
    """A copy of the shared short run's folder: no other test's viewer names a file in it."""
    shared, proc = cli_run("run", str(SCENARIOS / "paper_position.yaml"), *SHORT)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path_factory.mktemp("shot") / "run"
    shutil.copytree(shared, out)
    return out


def _share_near(image: np.ndarray, rgb: tuple[int, int, int], tolerance: int = 40) -> float:
    pixels = (image[..., :3] * 255.0).astype(int)
    return float((np.abs(pixels - np.array(rgb)).max(axis=2) <= tolerance).mean())


@pytest.mark.slow
def test_a_screenshot_at_a_sim_time_is_a_picture_of_the_runs(recording, tmp_path):
    shot = tmp_path / "release.png"
    proc = run_cli("replay", str(recording), "--screenshot", "1.5", "--out", str(shot), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {shot}"
    image = matplotlib.image.imread(shot)
    assert image.shape[:2] == (1080, 1920)
    assert float(image[..., :3].std()) > 0.05  # not one flat colour
    # none's red and daw's blue lines are drawn (the palette's colours, on the dark theme)
    assert _share_near(image, FIXED["none"]) > 1e-4 and _share_near(image, FIXED["daw"]) > 1e-4
    assert _share_near(image, DISTURBANCE, 25) > 1e-4  # each panel's bar over the disturbance window
    assert not list(tmp_path.glob(".*.tmp"))
    assert _viewers_of(recording) == []  # the headless viewer is stopped, whatever started it


def _viewers_of(folder) -> list[int]:
    """Live processes whose command line names a file in `folder` (zombies have no command line)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if str(folder).encode() in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


def test_a_time_outside_the_recording_is_refused_in_one_line(recording, tmp_path):
    proc = run_cli("replay", str(recording), "--screenshot", "7", "--out", str(tmp_path / "x.png"),
                   timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: --screenshot 7: the recording spans 0 to 1.999 s of sim_time; give a time within it"]
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(("args", "says"), [
    (["--screenshot", "1.0"], "--screenshot T and --out FILE.png go together"),
    (["--out", "x.png"], "--screenshot T and --out FILE.png go together"),
    (["--screenshot", "1.0", "--out", "x.jpg"], "a .png file and a finite time"),
    (["--screenshot", "nan", "--out", "x.png"], "a .png file and a finite time"),
])
def test_screenshot_arguments_are_checked_before_any_viewer_starts(recording, args, says):
    proc = run_cli("replay", str(recording), *args)
    assert proc.returncode == 2 and says in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("how", "code", "said"), STOPS)
def test_a_stopped_screenshot_takes_its_viewer_and_port_with_it(recording, tmp_path, how, code, said):
    """What `timeout` sends to a screenshot that takes too long (SIGTERM, then SIGKILL), and
    Ctrl-C: the headless viewer, whatever it started and its port end with dawr-mj, which says
    so in one line (SIGKILL: it cannot), and no picture is written."""
    shot = tmp_path / "shot.png"
    proc = start_cli("replay", str(recording), "--screenshot", "1.5", "--out", str(shot))
    ports: set[int] = set()

    def viewer_listening() -> list[psutil.Process]:
        ports.update(address.port for address in listening(proc.pid))
        return psutil.Process(proc.pid).children(recursive=True) if ports else []

    _, err, left = stop_once_started(proc, how, viewer_listening, "the headless viewer listening")
    assert left == [] and proc.returncode == code, err
    assert err == ("" if said is None else f"{said}: the headless viewer is stopped\n")
    assert not shot.exists() and not list(tmp_path.glob(".*.tmp"))
    assert still_listening(ports, within=10) == set()
