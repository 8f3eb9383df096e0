"""`dawr-mj run` writes recording.rrd (or not, with --no-rerun); `dawr-mj replay` opens it."""

import contextlib
import json
import os
import re
import selectors
import signal
import socket
import subprocess
import time
import urllib.parse
import urllib.request
import warnings

import numpy as np
import psutil
import pytest
from rerun.chunk import RrdReader

from dawr_mj.runners.replay import bundled_viewer, free_port, viewer_command
from tests.conftest import SCENARIOS, SHORT, listening, run_cli, start_cli, still_listening, still_running


@pytest.fixture(scope="module")
def run_folders(cli_run):
    """One run with the recording and one without, through the real command line (shared: the
    tests here only read them): {"with": folder, "without": folder} and the two processes."""
    scenario = str(SCENARIOS / "paper_position.yaml")
    with_folder, with_rrd = cli_run("run", scenario, *SHORT)
    without_folder, without = cli_run("run", scenario, "--no-rerun", *SHORT)
    return {"with": with_folder, "without": without_folder}, with_rrd, without


@pytest.fixture
def no_display(monkeypatch):
    """The environment of a headless machine: run_cli passes os.environ on to the subprocess."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


@pytest.mark.slow
def test_run_writes_the_recording(run_folders):
    base, proc, _ = run_folders
    assert proc.returncode == 0, proc.stderr
    rrd = base["with"] / "recording.rrd"
    assert f"wrote {rrd}" in proc.stdout
    assert {"metrics.json", "recording.rrd"} <= {p.name for p in base["with"].iterdir()}
    # 2 s at 1 ms: DAW's x_c thinned from 2000 samples (its peak is one of those kept, exactly)
    # (the x_c panel's entity: a series per run, DAW's named `daw`)
    chunks = [c for c in RrdReader(rrd).stream() if c.entity_path == "/slider/x_c"]
    names = [c.to_record_batch().column("SeriesLines:names")[0].as_py() for c in chunks if c.is_static]
    daw = names[0].index("daw")
    rows = [c for c in chunks if not c.is_static]
    scalars = [s for c in rows for s in c.to_record_batch().column("Scalars:scalars").to_pylist()]
    values = np.array([s[daw] for s in scalars])
    assert 10 < values.shape[0] < 2000
    peak = json.loads((base["with"] / "metrics.json").read_text())["compensators"]["daw"]["peak_abs_xc"]
    assert np.abs(values).max() == pytest.approx(peak, rel=1e-12)


def test_rerun_verifies_the_recording(run_folders):
    """The rerun CLI's own check: every chunk decodes and is interpreted (blueprint included)."""
    base, _, _ = run_folders
    proc = subprocess.run(
        [*viewer_command(), "rrd", "verify", str(base["with"] / "recording.rrd")],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "1 file verified without error" in proc.stdout + proc.stderr


def test_no_rerun_writes_no_recording(run_folders):
    base, _, proc = run_folders
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in base["without"].iterdir()}
    assert "metrics.json" in names and "recording.rrd" not in names
    assert "recording.rrd" not in proc.stdout


@pytest.mark.slow
def test_replay_without_display_names_web_and_screenshot_then_the_command_to_run_elsewhere(
        run_folders, no_display):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base["with"]))
    assert proc.returncode == 2, proc.stderr
    given = f"dawr-mj replay {base['with']}"
    assert proc.stderr == (
        "error: cannot open the viewer here: no display (DISPLAY and WAYLAND_DISPLAY are not set); "
        f"serve it to a browser with {given} --web, render a frame with {given} --screenshot T "
        f"--out FILE.png, or open it where there is one: rerun {base['with'] / 'recording.rrd'}\n"
    )


@pytest.mark.slow
def test_replay_accepts_the_rrd_file_itself(run_folders, no_display):
    base, _, _ = run_folders
    rrd = base["with"] / "recording.rrd"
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
    proc = run_cli("replay", str(base["without"]))
    assert proc.returncode == 2
    folder = base["without"]
    assert f"error: {folder}: no recording.rrd in this folder (was the run made with --no-rerun?)" in (
        proc.stderr
    )


@pytest.mark.slow
def test_replay_of_a_file_that_is_no_recording_is_bad_input(run_folders):
    base, _, _ = run_folders
    metrics = base["with"] / "metrics.json"
    proc = run_cli("replay", str(metrics))
    assert proc.returncode == 2
    assert f"error: {metrics}: not a rerun recording" in proc.stderr


@pytest.mark.slow
def test_a_pipe_is_refused_without_blocking(tmp_path):
    """Reading a FIFO for the magic bytes would wait for a writer forever."""
    fifo = tmp_path / "recording.rrd"
    os.mkfifo(fifo)
    proc = run_cli("replay", str(fifo), timeout=60)
    assert proc.returncode == 2 and "not a regular file" in proc.stderr and "Traceback" not in proc.stderr


# --------------------------------------------------------------------------------------------
# replay --web: rerun's web viewer, served on 127.0.0.1 until Ctrl-C

URL_LINE = re.compile(r"open (http://127\.0\.0\.1:(\d+)/\?url=(\S+))\n")


def _first_line(proc: subprocess.Popen, timeout: float) -> str:
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        assert selector.select(timeout), f"no line on stdout within {timeout} s"
    return proc.stdout.readline()


def _streamed(grpc_url: str, into) -> list[tuple[str, int]]:
    """The recording as a second rerun receives it from the gRPC server: (entity, rows) per chunk,
    once the file it saves stops growing."""
    saver = subprocess.Popen([str(bundled_viewer()), grpc_url, "--save", str(into)], stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        size, deadline = -1, time.monotonic() + 60
        while time.monotonic() < deadline:
            time.sleep(0.5)
            now = into.stat().st_size if into.exists() else 0
            if now == size and now > 0:
                break
            size = now
    finally:
        os.killpg(saver.pid, signal.SIGKILL)
        saver.wait()
    return _chunks(into)


def _chunks(rrd) -> list[tuple[str, int]]:
    with warnings.catch_warnings():  # a streamed file has no footer: rerun warns and scans it whole
        warnings.simplefilter("ignore")
        return sorted((c.entity_path, c.num_rows) for c in RrdReader(rrd).stream() if not c.is_static)


@contextlib.contextmanager
def _web_replay(*args: str, env: dict | None = None):
    """`dawr-mj replay ARGS --web` started (`env` added to its environment), its first stdout line
    read: yields (the process, the line, the process tree then: dawr-mj and the viewer). Nothing of
    the tree survives the test."""
    proc = start_cli("replay", *args, "--web", env=env)
    tree: list[psutil.Process] = []
    try:
        line = _first_line(proc, timeout=90)
        parent = psutil.Process(proc.pid)
        tree = [parent, *parent.children(recursive=True)]
        yield proc, line, tree
    finally:
        for process in tree:
            with contextlib.suppress(psutil.NoSuchProcess):
                process.kill()
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)


@pytest.mark.slow
def test_replay_web_serves_the_recording_on_localhost_only_until_ctrl_c(run_folders, tmp_path, no_display):
    """The page and the recording served on 127.0.0.1 only, until Ctrl-C, and no browser opened:
    the URL is the user's to open (rerun's `--web-viewer` would start the browser that BROWSER
    names, as it would on a desktop)."""
    base, _, _ = run_folders
    rrd = base["with"] / "recording.rrd"
    port = free_port()
    browser = tmp_path / "browser"
    browser.write_text(f'#!/bin/sh\necho "$@" >> {tmp_path / "opened"}\n')
    browser.chmod(0o755)
    environment = {"BROWSER": str(browser)}
    with _web_replay(str(base["with"]), "--port", str(port), env=environment) as (proc, line, tree):
        match = URL_LINE.fullmatch(line)
        assert match and int(match[2]) == port, line
        grpc = re.fullmatch(r"rerun\+http://127\.0\.0\.1:(\d+)/proxy", urllib.parse.unquote(match[3]))
        assert grpc, match[3]
        with urllib.request.urlopen(match[1], timeout=30) as page:
            assert page.status == 200 and page.headers["Content-Type"].startswith("text/html")
            assert b"Rerun" in page.read()
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/re_viewer_bg.wasm", timeout=60) as wasm:
            assert wasm.status == 200 and wasm.headers["Content-Type"] == "application/wasm"
        # what the page's viewer loads: the gRPC server streams the whole recording
        assert _streamed(grpc[0], tmp_path / "streamed.rrd") == _chunks(rrd)

        assert len(tree) >= 2  # dawr-mj and the viewer
        addresses = listening(proc.pid)
        assert {a.port for a in addresses} == {port, int(grpc[1])}
        assert {a.ip for a in addresses} == {"127.0.0.1"}, addresses

        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 130, err
        assert out == ""  # the URL was the one line
        assert err == (f"serving {rrd} on 127.0.0.1 only; Ctrl-C stops\n"
                       "interrupted: the web viewer is stopped\n")
        _, alive = psutil.wait_procs(tree, timeout=10)
        assert alive == []
        for open_port in (port, int(grpc[1])):
            with pytest.raises(ConnectionRefusedError), socket.create_connection(("127.0.0.1", open_port), 2):
                pass
    assert not (tmp_path / "opened").exists()


@pytest.mark.slow
def test_replay_web_sigterm_stops_the_viewer_too(run_folders, no_display):
    """The viewer runs in its own session: dawr-mj must stop it when it is itself stopped."""
    base, _, _ = run_folders
    with _web_replay(str(base["with"])) as (proc, line, tree):
        assert URL_LINE.fullmatch(line) and len(tree) >= 2
        proc.terminate()
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 143, err
        assert err.endswith("terminated (SIGTERM): the web viewer is stopped\n"), err
        _, alive = psutil.wait_procs(tree, timeout=10)
        assert alive == []


@pytest.mark.slow
def test_a_killed_web_replay_takes_its_viewer_and_ports_with_it(run_folders, no_display):
    """SIGKILL runs no handler in dawr-mj: the kernel ends the viewer (runners/lifetime.py)."""
    base, _, _ = run_folders
    with _web_replay(str(base["with"])) as (proc, line, tree):
        assert URL_LINE.fullmatch(line) and len(tree) >= 2
        ports = {address.port for address in listening(proc.pid)}
        assert len(ports) == 2  # the page's and the recording's
        proc.kill()
        proc.wait(timeout=30)
        assert still_running(tree, within=10) == [] and still_listening(ports, within=10) == set()


@pytest.mark.parametrize(("args", "message"), [
    (["--web", "--screenshot", "1.0", "--out", "x.png"],
     "error: replay: --web serves the viewer, --screenshot T --out FILE.png renders it: give one\n"),
    (["--port", "9090"], "error: replay: --port 9090 is the web viewer's port: give it with --web\n"),
])
def test_replay_web_refuses_conflicting_options(run_folders, args, message):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base["with"]), *args)
    assert (proc.returncode, proc.stdout, proc.stderr) == (2, "", message)


@pytest.mark.parametrize("port", ["0", "65536", "-1", "http", "80.5"])
def test_replay_web_refuses_a_port_out_of_range(run_folders, port):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base["with"]), "--web", "--port", port)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.splitlines()[-1] == (
        f"dawr-mj replay: error: argument --port: got {port!r}; a TCP port, 1 to 65535")
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_replay_web_refuses_a_port_already_taken(run_folders):
    base, _, _ = run_folders
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = run_cli("replay", str(base["with"]), "--web", "--port", str(port), timeout=60)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == (f"error: --port {port}: cannot listen on 127.0.0.1:{port} (Address already in "
                           "use); give a free port, or leave --port out for a free one\n")


@pytest.mark.slow
def test_replay_web_of_a_folder_without_recording_is_bad_input(run_folders):
    base, _, _ = run_folders
    proc = run_cli("replay", str(base["without"]), "--web", timeout=60)
    assert proc.returncode == 2 and "no recording.rrd in this folder" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
