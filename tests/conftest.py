import contextlib
import fcntl
import functools
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
SHORT = ["--set", "duration=2", "--set", "disturbances.0.end=1.5"]
"""`--set` options that cut `paper_position.yaml` to 2 s of sec. 5.1 (2000 steps of 1 ms)."""
ARM_RUN = ("run", str(SCENARIOS / "bench_panda.yaml"), "--no-rerun", "--joints", "panda_joint4",
           "--set", "duration=0.4")
"""`cli_run`'s arguments of a short run of a 7-joint arm that saturates (every joint in metrics.json
and report.html; one in the figures, whose seven panels take longer than the run)."""
FORCE_WALL = ["--set", "duration=2.0", "--set", "disturbances.0.end=1.8", "--set", "compensators=[none, daw]"]
"""`--set` options that cut `panda_force_wall.yaml` to 2 s of the Panda pressing on a wall (a
task-space force output), without and with DAW."""
FORCE_WALL_RUN = ("run", str(SCENARIOS / "panda_force_wall.yaml"), *FORCE_WALL)
"""`cli_run`'s arguments of that run, with its recording and figures."""

# no test is judged by how long it takes: on a loaded machine (the suite runs on every CPU) a first
# example can take seconds (imports, compilation), which Hypothesis would report as a failure. And
# every run of the suite tries the same examples (derandomized, no example database): a property
# test that fails fails every time, on every machine, not once in a while in CI.
settings.register_profile("ci", deadline=None, suppress_health_check=[HealthCheck.too_slow],
                          derandomize=True, database=None)
settings.load_profile("ci")


@pytest.fixture(scope="session", autouse=True)
def _mujoco_log(tmp_path_factory):
    """MuJoCo's log of warnings (a diverging test run writes some) in a folder of this process,
    not MUJOCO_LOG.TXT in the working folder, the checkout, that every worker would append to."""
    import mujoco

    config = mujoco.MjLogConfig.get()
    config.logfile = str(tmp_path_factory.mktemp("mujoco_log") / "MUJOCO_LOG.TXT")
    config.set()


@pytest.fixture(scope="session", autouse=True)
def _mesh_cache(tmp_path_factory):
    """The light viewer meshes of this session (and of the CLI it starts) go to a folder of its
    own: tests never read, nor fill, the user's cache."""
    os.environ["DAWR_MJ_CACHE"] = str(tmp_path_factory.mktemp("dawr_mj_cache"))
    yield


@pytest.fixture(autouse=True)
def _builtin_laws_only(monkeypatch):
    """Each test starts with the laws a new process has: a scenario with a `class:` entry registers
    its law for the rest of the process, and a worker runs many test files one after another."""
    from dawr_mj.compensators import registry

    monkeypatch.setattr(registry, "_USER", {})


@functools.cache
def paper_outcome(name: str, compensators: tuple[str, ...] | None = None):
    """The shipped paper scenario (its compensators, or `compensators`), run once per test
    session (it takes seconds), with its sensitivity measured as `dawr-mj run` measures it."""
    from dawr_mj.runners.run import run_scenario
    from dawr_mj.spec.loading import load_scenario

    chosen = list(compensators) if compensators is not None else None
    return run_scenario(load_scenario(SCENARIOS / f"{name}.yaml"), compensators=chosen, sensitivity=True)


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600,
            pythonpath: tuple[Path, ...] = ()) -> subprocess.CompletedProcess:
    """The real `dawr-mj` in a subprocess, importing this checkout (after the folders of
    `pythonpath`: a plugin's)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, [*pythonpath, ROOT]))}
    return subprocess.run(
        [sys.executable, "-m", "dawr_mj", *args],
        cwd=cwd or ROOT, env=env, capture_output=True, text=True, timeout=timeout,
    )


def signals_as_on_a_terminal() -> None:
    """In the child, before it runs dawr-mj: SIGINT and SIGTERM neither ignored nor blocked, as a
    shell started from a terminal has them. A test process may hold either (an ignored or blocked
    signal is inherited across exec, and Python then leaves Ctrl-C ignored), which would test the
    runner's state instead of dawr-mj's handling."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def start_cli(*args: str, env: dict | None = None) -> subprocess.Popen:
    """The real `dawr-mj ARGS` started and left running, as a shell on a terminal starts a job: in a
    process group of its own (Ctrl-C is `os.killpg(proc.pid, signal.SIGINT)`), SIGINT and SIGTERM
    at their defaults; stdin empty, stdout and stderr on pipes (text). `env` is added to this
    process's environment."""
    full = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.Popen(
        [sys.executable, "-m", "dawr_mj", *args], cwd=ROOT, env=full, stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=signals_as_on_a_terminal,
    )


def still_running(processes: list, within: float) -> list:
    """Those of `processes` (psutil.Process objects, taken while they ran) that have not ended
    `within` seconds from now. A zombie has ended: the orphans of a killed process may wait for a
    parent that never reaps them."""
    import psutil

    def running(process) -> bool:
        try:
            return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    deadline = time.monotonic() + within
    while any(running(p) for p in processes) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [p for p in processes if running(p)]


STOPS = [("SIGKILL", -signal.SIGKILL, None), ("SIGTERM", 143, "terminated (SIGTERM)"),
         ("SIGINT", 130, "interrupted")]
"""How a command that runs long is stopped: the signal (`stop`), its exit code and how its one
line on stderr begins (SIGKILL leaves it no word)."""


def stop(proc: subprocess.Popen, how: str) -> None:
    """Send `how` (a name in `STOPS`) to a process `start_cli` started: Ctrl-C as a terminal does,
    to the whole job (its process group); SIGTERM and SIGKILL as `kill` and `timeout` do."""
    if how == "SIGINT":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(getattr(signal, how))


def still_listening(ports, within: float) -> set[int]:
    """Those of `ports` that still accept a connection on 127.0.0.1 `within` seconds from now. A
    killed process's sockets close once its last thread has ended, which may be after its main
    thread shows it as a zombie."""
    import socket

    def accepts(port: int) -> bool:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=2).close()
        except OSError:
            return False
        return True

    deadline = time.monotonic() + within
    while (open_ports := {port for port in ports if accepts(port)}) and time.monotonic() < deadline:
        time.sleep(0.05)
    return open_ports


def listening(pid: int) -> list:
    """The addresses the process `pid` and its descendants listen on now (TCP, IPv4 and IPv6).
    The tree is read at the call; a process that exits while it is read listens on nothing (the
    viewer starts short-lived helpers)."""
    import psutil

    parent = psutil.Process(pid)
    addresses = []
    for process in [parent, *parent.children(recursive=True)]:
        try:
            connections = process.net_connections(kind="inet")
        except psutil.NoSuchProcess:
            continue
        addresses += [c.laddr for c in connections if c.status == psutil.CONN_LISTEN]
    return addresses


def wait_until(found, proc: subprocess.Popen, within: float, what: str):
    """What `found()` returns once it is true, asked every 0.05 s while `proc` runs; the test fails
    if `proc` ends first, or if `what` has not happened within `within` seconds."""
    deadline = time.monotonic() + within
    while True:
        assert proc.poll() is None, proc.communicate()
        result = found()
        if result:
            return result
        assert time.monotonic() < deadline, f"{what} not within {within:g} s"
        time.sleep(0.05)


def stop_once_started(proc: subprocess.Popen, how: str, started, what: str) -> tuple[str, str, list]:
    """Once `started()` returns the processes that `proc` (from `start_cli`) has started (a list,
    empty until then; `what` names them), `stop` it with `how`: its stdout and stderr, and those
    processes still running 10 s after it ended. Whatever is left then is killed: a failing test
    leaves nothing behind."""
    import psutil

    processes: list = []
    try:
        processes = wait_until(started, proc, 180, what)
        stop(proc, how)
        out, err = proc.communicate(timeout=60)
        return out, err, still_running(processes, within=10)
    finally:
        for process in [*processes, proc]:
            with contextlib.suppress(psutil.NoSuchProcess, ProcessLookupError):
                process.kill()
        proc.wait(timeout=30)


def shared_folder(tmp_path_factory) -> Path:
    """A folder of this test run that all its processes share: with pytest-xdist each worker has a
    basetemp of its own inside the run's; alone, the process's basetemp is the run's."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory):
    """`cli_run(*ARGS)`: `dawr-mj ARGS --out FOLDER` run once per test run for every test (on every
    worker) that asks for the same ARGS; returns FOLDER and the finished process. For tests that
    read what a run wrote or printed; one that writes into FOLDER makes its own run. `again=k`: the
    k-th other run of the same ARGS, for tests that compare two runs."""
    root = shared_folder(tmp_path_factory) / "cli_runs"
    root.mkdir(exist_ok=True)

    def run(*args: str, again: int = 0) -> tuple[Path, subprocess.CompletedProcess]:
        key = hashlib.sha256(json.dumps([args, again]).encode()).hexdigest()[:16]
        out, done = root / key, root / f"{key}.json"
        with open(root / f"{key}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # a worker asking meanwhile waits for this run
            if not done.exists():
                proc = run_cli(*args, "--out", str(out))
                done.write_text(json.dumps([proc.args, proc.returncode, proc.stdout, proc.stderr]))
        return out, subprocess.CompletedProcess(*json.loads(done.read_text()))

    return run


def run_cli_on_terminal(
    *args: str, cwd: Path | None = None, timeout: float = 600, columns: int = 100
) -> subprocess.CompletedProcess:
    """The real `dawr-mj` as an interactive shell runs it: stderr on a pseudo-terminal `columns`
    wide, stdout on a pipe (so that it can be compared with `run_cli`'s). `.stderr` is what the
    terminal received, its newlines as the terminal gets them ("\\r\\n")."""
    import fcntl
    import pty
    import struct
    import termios
    import threading

    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, columns, 0, 0))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "dawr_mj", *args], cwd=cwd or ROOT, env=env,
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave,
    )
    os.close(slave)
    received: list[bytes] = []

    def drain() -> None:  # a full terminal buffer would block the command
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the command closed its end
                return
            if not data:
                return
            received.append(data)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        stdout, _ = proc.communicate(timeout=timeout)
    finally:
        reader.join(timeout=30)
        os.close(master)
    terminal = b"".join(received).decode("utf-8", errors="replace")
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout.decode("utf-8"), terminal)


def screen_lines(terminal: str) -> list[str]:
    """The lines a terminal shows for `terminal`: each carriage return starts its line afresh."""
    return [line.rstrip("\r").split("\r")[-1] for line in terminal.replace("\r\n", "\n").split("\n")]


@pytest.fixture
def write_scenario(tmp_path):
    """Write a scenario document (dict or text) to a file; returns its path."""
    import yaml

    def write(doc, name: str = "scenario.yaml") -> Path:
        path = tmp_path / name
        path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc), encoding="utf-8")
        return path

    return write


def paper_document(name: str = "paper_position") -> dict:
    """The shipped scenario as a plain dict, with the robot given by path (`robot.urdf`, the
    absolute path of the file inside the package) where the shipped file names it (`name: slider`),
    so that every test built on it also loads a URDF by path."""
    import yaml

    from dawr_mj.robot.registry import known_robots

    doc = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    doc["robot"] = {
        ("urdf" if k == "name" else k): (str(known_robots()[v].urdf) if k == "name" else v)
        for k, v in doc["robot"].items()
    }
    return doc


# any shipped scenario, run once per session the same way
shipped_outcome = paper_outcome


def shipped_document(name: str) -> dict:
    """A shipped arm scenario as a plain dict (robots by name: no paths to fix)."""
    import yaml

    return yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())


def two_link_urdf(*, upper: str = "", fore: str = "") -> str:
    """A URDF arm named two_link: shoulder and elbow about y, 0.3 m apart, a fixed tool 0.2 m past
    the elbow; `upper` and `fore` are XML put inside those links (their visual, collision tags)."""
    return f"""<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0 0 0.15"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/></inertial>
    {upper}
  </link>
  <link name="fore">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.001"/></inertial>
    {fore}
  </link>
  <link name="tool">
    <inertial><mass value="0.1"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit effort="30" lower="-3" upper="3" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit effort="10" lower="-3" upper="3" velocity="5"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/><child link="tool"/><origin xyz="0 0 0.2"/>
  </joint>
</robot>
"""


def pendulum_urdf(*, moments: tuple[float, float, float] = (0.01, 0.01, 0.001), rod: str = "") -> str:
    """A URDF pendulum: a 1 kg rod, centre of mass 0.2 m out, on a hinge about y (effort 5 N m);
    `moments` its ixx, iyy, izz [kg m^2], `rod` XML put inside the rod link (a visual tag)."""
    ixx, iyy, izz = moments
    return f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="rod">
    <inertial><origin xyz="0 0 0.2"/><mass value="1.0"/>
      <inertia ixx="{ixx:g}" ixy="0" ixz="0" iyy="{iyy:g}" iyz="0" izz="{izz:g}"/></inertial>
    {rod}
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="rod"/><axis xyz="0 1 0"/>
    <limit effort="5" lower="-3" upper="3" velocity="5"/>
  </joint>
</robot>
"""
