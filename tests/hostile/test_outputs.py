"""Careless and hostile output folders, diverged twins and viewers: each refused with one line
(exit 2) or kept intact, never a traceback.

- A run owns its `--out`: a later run replaces the earlier one's files whole, a user's own file is
  never touched (one at a name the run writes is refused), a concurrent run is refused, and stale
  staging folders of killed runs are removed (`dawr_mj.io.run_folder`).
- `--out ""`, a symlinked `--out` and links planted at the names a run writes.
- A metric against an unsaturated twin that diverged is undefined: null with its reason, marked in
  the table, and a gate on it fails saying why.
- `dawr-mj replay` binds the viewer to 127.0.0.1, fails (exit 2, one line) when it cannot open, and
  leaves no viewer behind however it ends (Ctrl-C, SIGTERM, SIGKILL).
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.artifacts import write_atomic
from dawr_mj.errors import OutputError
from dawr_mj.io.rrd_file import resolve_recording
from dawr_mj.io.run_folder import LOCK_FILE, RECORD_FILE, RunFolder
from tests.conftest import (
    ROOT,
    SCENARIOS,
    STOPS,
    paper_document,
    run_cli,
    start_cli,
    stop_once_started,
)

PAPER = str(SCENARIOS / "paper_position.yaml")
TINY = ["--set", "duration=0.3", "--set", "disturbances.0.start=0.05", "--set", "disturbances.0.end=0.2",
        "--quiet"]
"""0.3 s of sec. 5.1: the harness's files, in little time."""
HARNESS = {LOCK_FILE, RECORD_FILE}


def written(proc: subprocess.CompletedProcess) -> set[str]:
    """The names of the files a run printed `wrote PATH` for."""
    return {Path(line[len("wrote "):]).name for line in proc.stdout.splitlines() if line.startswith("wrote ")}


def visible(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir() if not p.name.startswith(".")}


def entity_roots(rrd: Path) -> set[str]:
    """The rows (none, daw, ..., unsaturated) a recording holds."""
    from rerun.chunk import RrdReader

    return {chunk.entity_path.strip("/").split("/")[0] for chunk in RrdReader(rrd).stream()}


def assert_refused(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    for fragment in fragments:
        assert fragment in lines[0]


# ------------------------------------------------------------------------------------------------
# 9: a run owns its folder


@pytest.mark.slow
def test_runs_into_one_folder_replace_each_other_whole_and_keep_the_users_files(tmp_path):
    """run, then compare, then run again (with one law) into one folder: each time the folder holds
    exactly the last run's files, and replay opens the last run's recording, beside the user's own
    file; staging folders of killed runs go, a live process's stays."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        for name in (f".staging-{dead.pid}-killed", ".staging-abc123", f".staging-{live.pid}-running"):
            (out / name).mkdir()
            (out / name / "metrics.json").write_text("half")
        first = run_cli("run", PAPER, "--out", str(out), *TINY, "--no-rerun")
        assert first.returncode == 0, first.stderr
        assert visible(out) == written(first) | {"notes.txt"} and "recording.rrd" not in written(first)
        assert {p.name for p in out.iterdir()} - visible(out) == HARNESS | {f".staging-{live.pid}-running"}
    finally:
        live.kill()
        live.wait()

    second = run_cli("compare", PAPER, "--out", str(out), *TINY)
    assert second.returncode == 0, second.stderr
    assert written(second) >= {"conditional.png", "recording.rrd"}
    assert visible(out) == written(second) | {"notes.txt"}
    assert entity_roots(resolve_recording(out)) >= {"none", "daw", "conditional", "backcalc", "clamp"}

    third = run_cli("run", PAPER, "--out", str(out), *TINY, "--set", "compensators=[none]")
    assert third.returncode == 0, third.stderr
    assert visible(out) == written(third) | {"notes.txt"}
    assert {"daw.png", "conditional.png"} & visible(out) == set()
    assert entity_roots(resolve_recording(out)) & {"none", "daw", "conditional"} == {"none"}
    assert json.loads((out / "metrics.json").read_text())["compensators"].keys() == {"none"}
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / RECORD_FILE).read_text())["files"] == sorted(written(third))


@pytest.mark.slow
def test_a_file_the_harness_did_not_write_at_a_name_it_writes_is_refused_before_the_run(tmp_path):
    (tmp_path / "metrics.json").write_text("my own metrics")
    (tmp_path / "daw.png").write_text("my own figure")
    proc = run_cli("run", PAPER, "--out", str(tmp_path), *TINY)
    assert_refused(proc, f"output folder {tmp_path} holds daw.png, metrics.json, which dawr-mj did not write")
    assert proc.stdout == ""  # refused before the simulation
    assert (tmp_path / "metrics.json").read_text() == "my own metrics"
    assert visible(tmp_path) == {"metrics.json", "daw.png"}


@pytest.mark.slow
def test_two_concurrent_runs_into_one_folder_never_mix(tmp_path):
    """A run holds the folder; a compare started meanwhile is refused (or, had the run finished
    first, replaces it whole): the folder holds one run's files, never some of each."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    command = [sys.executable, "-m", "dawr_mj", "run", PAPER, "--out", str(out), *TINY[:-1],
               "--set", "duration=2", "--quiet"]
    first = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    deadline = time.monotonic() + 120
    while not _holder_is(out, first.pid) and first.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    second = run_cli("compare", PAPER, "--out", str(out), *TINY, "--no-rerun")
    stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    if second.returncode == 2:
        in_use = f"output folder {out} is in use: another dawr-mj run (pid {first.pid}) holds it"
        assert_refused(second, in_use)
        assert visible(out) == written(subprocess.CompletedProcess([], 0, stdout, ""))
    else:  # the run was done before the compare looked
        assert second.returncode == 0, second.stderr
        assert visible(out) == written(second)


def _holder_is(folder: Path, pid: int) -> bool:
    try:
        return (folder / LOCK_FILE).read_text() == str(pid)
    except OSError:
        return False


def test_a_held_folder_is_refused_naming_it_and_its_holder(tmp_path):
    with RunFolder(tmp_path) as held:
        with pytest.raises(OutputError) as caught, RunFolder(tmp_path):
            pass
        assert str(caught.value) == (
            f"output folder {tmp_path} is in use: another dawr-mj run (pid {os.getpid()}) holds it; "
            "wait for that run to finish or choose another --out"
        )
        with held.staged() as stage:  # the holder itself goes on
            write_atomic(stage / "metrics.json", b"{}")
    assert visible(tmp_path) == {"metrics.json"}


NAMES = ["metrics.json", "overlay.png", "none.png", "daw.png", "recording.rrd", "report.html"]


@settings(max_examples=40, deadline=None)
@given(
    runs=st.lists(st.sets(st.sampled_from(NAMES), min_size=1), min_size=1, max_size=4),
    users=st.sets(st.sampled_from(["notes.txt", "daw.png", "recording.rrd"]), max_size=2),
)
def test_the_folder_holds_the_last_runs_files_and_the_users_untouched(tmp_path_factory, runs, users):
    folder = tmp_path_factory.mktemp("out")
    for name in users:
        (folder / name).write_text(f"user's {name}")
    harness: set[str] = set()
    for k, names in enumerate(runs):
        before = _contents(folder)
        with RunFolder(folder) as run_folder:
            try:
                with run_folder.staged() as stage:
                    for name in names:
                        write_atomic(stage / name, f"run {k}".encode())
            except OutputError as exc:
                assert names & users and ", ".join(sorted(names & users)) in str(exc)
                assert _contents(folder) == before  # refused before anything moved
                continue
        assert not names & users
        harness = names
    assert visible(folder) == users | harness
    for name in users:
        assert (folder / name).read_text() == f"user's {name}"
    assert {(folder / name).read_text() for name in harness} <= {f"run {k}" for k in range(len(runs))}
    assert not any(p.name.startswith(".staging-") for p in folder.iterdir())


def _contents(folder: Path) -> dict[str, bytes]:
    return {name: (folder / name).read_bytes() for name in visible(folder)}


# ------------------------------------------------------------------------------------------------
# 11: paths: empty, symlinked, links planted inside


@pytest.mark.parametrize("command", ["run", "compare"])
def test_an_empty_out_is_refused(command, tmp_path):
    proc = run_cli(command, PAPER, "--out", "", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        f"dawr-mj {command}: error: argument --out: got ''; a folder path (use . for the working folder)"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_symlinked_out_folder_is_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    link = tmp_path / "out"
    link.symlink_to(target)
    proc = run_cli("run", PAPER, "--out", str(link), *TINY)
    assert_refused(proc, f"output folder {link} is a symbolic link (to {target})")
    assert list(target.iterdir()) == []


@pytest.mark.slow
def test_a_link_planted_at_a_name_the_run_writes_never_writes_through(tmp_path):
    """In a fresh folder the link is the user's and is refused; in a run's folder (the name is in
    its record) the new file replaces the link itself: its target is untouched either way."""
    victim = tmp_path / "bashrc"
    victim.write_text("export PATH=...")
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "metrics.json").symlink_to(victim)
    assert_refused(run_cli("run", PAPER, "--out", str(fresh), *TINY, "--no-rerun"), "holds metrics.json")
    assert (fresh / "metrics.json").is_symlink() and victim.read_text() == "export PATH=..."

    owned = tmp_path / "owned"
    with RunFolder(owned) as folder, folder.staged() as stage:  # a run's folder, by its record
        write_atomic(stage / "metrics.json", b"{}")
    (owned / "metrics.json").unlink()
    (owned / "metrics.json").symlink_to(victim)
    proc = run_cli("run", PAPER, "--out", str(owned), *TINY, "--no-rerun", "--set", "compensators=[none]")
    assert proc.returncode == 0, proc.stderr
    assert victim.read_text() == "export PATH=..."
    assert stat.S_ISREG((owned / "metrics.json").lstat().st_mode)
    assert json.loads((owned / "metrics.json").read_text())["scenario"] == "paper_position"


def test_a_lock_file_that_is_a_link_is_refused(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK_FILE).symlink_to(victim)
    with pytest.raises(OutputError, match=f"its lock file {LOCK_FILE} is a symbolic link"), RunFolder(out):
        pass
    assert victim.read_text() == "keep"


# ------------------------------------------------------------------------------------------------
# 10: a diverged twin


@pytest.fixture(scope="module")
def diverging(tmp_path_factory):
    """Sec. 5.1 with k_d h = 3: the unsaturated twin (at 29 ms) and daw (at 51 ms) diverge, `none`
    (clamped) stays finite; gates on `none` against the twin."""
    doc = paper_document()
    doc["duration"] = 0.2
    doc["disturbances"][0].update(start=0.05, end=0.15)
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    doc["expect"] = {"none": {"J": {"max": 1.0e6}, "overshoot": {"max": 10.0}},
                     "daw": {"tracking_deviation": {"relative_to": "none", "max_ratio": 10.0}}}
    path = tmp_path_factory.mktemp("diverging") / "diverging.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.slow
def test_metrics_against_a_diverged_twin_are_null_with_the_reason_and_marked(diverging, tmp_path):
    proc = run_cli("run", str(diverging), "--out", str(tmp_path / "o"), "--no-rerun", "--quiet", "--wide")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert doc["unsaturated"]["status"] == "diverged" and doc["compensators"]["none"]["status"] == "ok"
    twin_gone = f"the unsaturated twin diverged at t = {doc['unsaturated']['diverged_at']:.6g} s"
    for row in (doc["compensators"]["none"], doc["compensators"]["daw"], doc["unsaturated"]):
        assert [row[m] for m in ("J", "tracking_deviation", "l2_gain", "unwinding_time")] == [None] * 4
        assert row["undefined"] == dict.fromkeys(("J", "tracking_deviation", "l2_gain", "unwinding_time"),
                                                 twin_gone)
    assert doc["compensators"]["none"]["overshoot"] is not None  # its own metrics stand
    rows = {line.split("  ")[0].strip(): line for line in proc.stdout.splitlines()
            if line.startswith(("none ", "daw", "unsaturated")) and ": diverged at" not in line}
    assert set(rows) == {"none", "daw (diverged)", "unsaturated (diverged)"}
    for line in rows.values():
        cells = line.split()  # ... unwind, sat. frac, J, ||y - y_twin||, outside range
        assert [cells[-5], cells[-3], cells[-2]] == ["undefined"] * 3
    assert "(diverged): the run stopped early" in proc.stdout
    report = (tmp_path / "o" / "report.html").read_text()  # the page says what the table says
    none_row = report[report.index('<tr data-compensator="none">'):]
    none_row = none_row[: none_row.index("</tr>")]
    assert none_row.count(f'<td class="bad" title="{twin_gone}">undefined</td>') == 4, none_row


def test_a_gate_on_a_metric_against_a_diverged_twin_fails_saying_why(diverging):
    proc = run_cli("check", str(diverging), "--quiet")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    rows = {tuple(line.split()[:2]): line for line in proc.stdout.splitlines()
            if line.startswith(("none ", "daw "))}
    twin_gone = "the unsaturated twin diverged at t = 0.029 s"
    assert f"FAIL (J of 'none' is undefined: {twin_gone})" in rows[("none", "J")]
    assert rows[("none", "J")].split()[3] == "undefined"
    assert rows[("none", "overshoot")].rstrip().endswith("PASS")
    daw = rows[("daw", "tracking_deviation")]
    assert "FAIL (daw diverged at t = 0.051 s; tracking_deviation of 'daw' is undefined" in daw
    assert "tracking_deviation of 'none' is undefined" in daw
    assert proc.stdout.rstrip().endswith("1 of 3 expectations hold; 2 FAILED")


# ------------------------------------------------------------------------------------------------
# 12: replay


@pytest.fixture
def recording(cli_run, tmp_path):
    """A real recording (replay reads it whole before a viewer starts) in a run folder of this
    test: the viewer is tested here, not the recording (tests/runners/test_replay.py opens it)."""
    shared, proc = cli_run("run", PAPER, *TINY)
    assert proc.returncode == 0, proc.stderr
    path = tmp_path / "run" / "recording.rrd"
    path.parent.mkdir()
    shutil.copyfile(shared / "recording.rrd", path)
    return path


def _viewer(tmp_path: Path, script: str) -> dict:
    """The environment of a machine with a display and, first on PATH, `rerun` running `script`."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    fake = bin_dir / "rerun"
    fake.write_text(script)
    fake.chmod(0o755)
    return {"PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "DISPLAY": ":99"}


def _replay(path: Path, env: dict) -> subprocess.CompletedProcess:
    full = {**os.environ, "PYTHONPATH": str(ROOT), **env}
    full.pop("WAYLAND_DISPLAY", None)
    return subprocess.run([sys.executable, "-m", "dawr_mj", "replay", str(path)], cwd=ROOT, env=full,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_replay_binds_the_viewer_to_loopback(recording, tmp_path):
    env = _viewer(tmp_path, f'#!/bin/sh\nprintf "%s\\n" "$@" > {tmp_path / "argv"}\n')
    proc = _replay(recording.parent, env)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "argv").read_text().splitlines() == ["--bind", "127.0.0.1", str(recording)]


@pytest.mark.slow
def test_a_viewer_that_exits_at_once_with_an_error_fails_replay(recording, tmp_path):
    env = _viewer(tmp_path, "#!/bin/sh\necho 'starting' >&2\necho 'Error: no GPU adapter' >&2\nexit 1\n")
    proc = _replay(recording, env)
    assert_refused(proc, f"the rerun viewer ({tmp_path / 'bin' / 'rerun'}) failed with exit code 1: "
                         f"Error: no GPU adapter; open it where there is one: rerun {recording}")


@pytest.mark.slow
def test_a_viewer_that_cannot_be_started_fails_replay(recording, tmp_path):
    env = _viewer(tmp_path, "#!/nonexistent/interpreter\n")
    assert_refused(_replay(recording, env), "cannot start the rerun viewer", f"rerun {recording}")


@pytest.mark.slow
def test_replay_without_a_display_fails_with_the_command_to_run_elsewhere(recording):
    proc = _replay(recording, {"DISPLAY": ""})
    assert_refused(proc, "cannot open the viewer here: no display",
                   f"open it where there is one: rerun {recording}")


@pytest.mark.slow
def test_the_real_viewer_listens_on_loopback_and_its_failure_is_seen(recording, tmp_path):
    """The real rerun binary behind a wrapper that keeps its log: it binds its gRPC server to
    127.0.0.1, then, with no X server at DISPLAY, exits 1, which replay reports."""
    import rerun_cli

    real = Path(rerun_cli.__file__).parent / "rerun"
    log = tmp_path / "rerun.log"
    keep_log = f'#!/bin/sh\n"{real}" "$@" 2> "{log}"\nstatus=$?\ncat "{log}" >&2\nexit $status\n'
    env = _viewer(tmp_path, keep_log)
    env["DISPLAY"] = ":97"  # no X server there
    proc = _replay(recording, env)
    assert_refused(proc, "failed with exit code 1", "X server")
    said = log.read_text()
    assert "Listening for gRPC connections on 127.0.0.1:" in said and "0.0.0.0" not in said


@pytest.mark.slow
@pytest.mark.parametrize(("how", "code", "said"), STOPS)
def test_a_stopped_replay_takes_its_viewer_with_it(recording, tmp_path, how, code, said):
    """A viewer window left open (this `rerun` sleeps): whatever ends replay ends the viewer too,
    and replay says so in one line (SIGKILL leaves it no word)."""
    proc = start_cli("replay", str(recording), env=_viewer(tmp_path, "#!/bin/sh\nexec sleep 600\n"))

    def viewer() -> list[psutil.Process]:  # once the shell script has become `sleep`
        return [child for child in psutil.Process(proc.pid).children() if child.cmdline()[:1] == ["sleep"]]

    out, err, left = stop_once_started(proc, how, viewer, "the viewer")
    assert left == [] and proc.returncode == code, err
    assert out == f"opening {recording} in the rerun viewer\n"
    assert err == ("" if said is None else f"{said}: the viewer is stopped\n")
