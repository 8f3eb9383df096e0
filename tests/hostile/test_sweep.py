"""A sweep folder resumed with a changed spec, and sweeps stopped by signals, through the real CLI.

A resumed folder's files must prove they are this spec's (every file carries the sweep's
fingerprint), whether or not the manifest is still there; an axis whose values changed type
keeps the finished runs. SIGTERM stops a sweep or a study as Ctrl-C does, and a sweep's worker
processes end with it however it ends (SIGTERM, SIGINT to its process group, SIGKILL), so that
its output pipes reach their end.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

import pyarrow.parquet as pq
import pytest

from dawr_mj.errors import OutputError
from dawr_mj.io.run_folder import LOCK_FILE, RunFolder, folder_held
from dawr_mj.runners.sweep.runner import run_sweep
from dawr_mj.runners.sweep.spec import load_sweep
from dawr_mj.runners.sweep.table import PARTS, RESULTS
from tests.conftest import ROOT, run_cli, signals_as_on_a_terminal
from tests.runners.sweep.test_runner import write_spec

WORKERS = 2
GRID = {"plant.friction.coulomb": [15.0, 20.0, 25.0, 30.0], "disturbances.0.value": [80.0, 98.0]}
BODY = {"compensators": ["daw", "none"], "set": {"duration": 2.0, "disturbances.0.end": 1.5}, "grid": GRID}
"""8 points of 2 s (tests/conftest.py's SHORT): a few seconds on 2 workers."""
GONE_WITHIN = 10.0
"""[s] from the signal until every worker has ended and the pipes are at their end (a shared machine)."""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The spec and its uninterrupted folder."""
    folder = tmp_path_factory.mktemp("hostile")
    path = write_spec(folder, BODY)
    report = run_sweep(load_sweep(path), out=folder / "reference", workers=WORKERS, progress=False)
    return path, report.out


# ---------------------------------------------------------------------------------------------
# What a resume may use


@pytest.mark.slow
def test_a_changed_spec_without_its_manifest_uses_none_of_the_old_results(reference, tmp_path):
    spec, done = reference
    out = tmp_path / "out"
    shutil.copytree(done, out)
    (out / "sweep.json").unlink()  # what made a changed spec pass for the old one
    changed = write_spec(tmp_path, {**BODY, "set": {**BODY["set"], "duration": 2.5}}, "changed.yaml")
    before = (out / RESULTS).read_bytes()
    proc = run_cli("sweep", str(changed), "--out", str(out), "--resume")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"error: {out / RESULTS}: belongs to another sweep (its fingerprint '"), line
    assert line.endswith("the base scenario, its 'set' or --set, the compensators, the axes or the harness's "
                         "metrics differ); delete it and --resume reruns its points (the other files are "
                         "kept), or start a new --out"), line
    assert (out / RESULTS).read_bytes() == before and not (out / "sweep.json").exists()
    report = run_sweep(load_sweep(spec), out=out, resume=True, progress=False)  # its own spec resumes it
    assert (report.ran, report.resumed) == (0, 8) and (out / RESULTS).read_bytes() == before


def test_an_axis_whose_values_change_type_keeps_the_finished_runs(reference, tmp_path):
    spec, done = reference
    out = tmp_path / "out"
    shutil.copytree(done, out)
    grown = load_sweep(write_spec(tmp_path, {**BODY, "grid": {**GRID, "plant.friction.coulomb": [
        *GRID["plant.friction.coulomb"], [35.0]]}}, "grown.yaml"))  # a per-joint list: a text column now
    report = run_sweep(grown, out=out, workers=1, resume=True, progress=False)
    assert (report.ran, report.resumed) == (2, 8)
    rows = report.table.to_pylist()
    old = {(r["point_id"], r["compensator"]): r for r in pq.read_table(done / RESULTS).to_pylist()}
    kept = [r for r in rows if (r["point_id"], r["compensator"]) in old]
    assert len(kept) == 24 and len(rows) == 30
    for row in kept:  # every finished run is in the table as it was; only its axis cell is text now
        before = old[(row["point_id"], row["compensator"])]
        assert row["plant.friction.coulomb"] == json.dumps(before["plant.friction.coulomb"])
        assert row.keys() == before.keys()
        assert all(_same(row[k], before[k]) for k in row if k != "plant.friction.coulomb"), row
    new = [r for r in rows if (r["point_id"], r["compensator"]) not in old]
    assert len(new) == 6 and {r["plant.friction.coulomb"] for r in new} == {json.dumps([35.0])}
    assert {r["status"] for r in new} == {"ok"}


def test_a_sweep_holds_its_folder_as_a_run_does(reference, tmp_path):
    """A sweep takes the folder's lock: into a folder a run (or another sweep) holds it is refused
    before anything is written, and a run into a folder a sweep holds is refused the same way."""
    spec, done = reference
    out = tmp_path / "out"
    shutil.copytree(done, out)
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != LOCK_FILE}
    with folder_held(out):
        with pytest.raises(OutputError, match=f"output folder {out} is in use: another dawr-mj run "
                                              rf"\(pid {os.getpid()}\) holds it"):
            run_sweep(load_sweep(spec), out=out, workers=1, resume=True, progress=False)
        with pytest.raises(OutputError, match="is in use"), RunFolder(out):
            pass
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != LOCK_FILE} == before
    report = run_sweep(load_sweep(spec), out=out, workers=1, resume=True, progress=False)
    assert (report.ran, report.resumed) == (0, 8)  # released: the sweep resumes as before


def _same(a, b) -> bool:
    return a == b or (a != a and b != b)  # NaN (a metric that is not defined for a run) equals NaN


# ---------------------------------------------------------------------------------------------
# Signals: the real command in its own session, its output on pipes


class Proc(NamedTuple):
    """A process as /proc shows it: its pid and start time (together: this process, not a reused pid)."""

    pid: int
    started: int

    def running(self) -> bool:
        """Still this process, and not ended (a zombie has ended: it holds no files)."""
        stat = _stat(self.pid)
        return stat is not None and stat[19] == str(self.started) and stat[0] != "Z"


def _stat(pid: int) -> list[str] | None:
    """/proc/PID/stat's fields after the command name (state, ppid, ...), or None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rpartition(")")[2].split()


def _descendants(root: int) -> list[tuple[Proc, int]]:
    """Every running process below `root`, with its parent's pid."""
    parents = {}
    for entry in Path("/proc").iterdir():
        stat = _stat(int(entry.name)) if entry.name.isdigit() else None
        if stat is not None and stat[0] != "Z":
            parents[Proc(int(entry.name), int(stat[19]))] = int(stat[1])
    below, frontier = [], {root}
    while frontier:
        children = [(proc, ppid) for proc, ppid in parents.items() if ppid in frontier]
        below += children
        frontier = {proc.pid for proc, _ in children}
    return below


def _start(*args: str, parts: Path | None = None) -> tuple[subprocess.Popen, list[Proc]]:
    """`dawr-mj ARGS` with stdout and stderr on pipes, once its worker processes run (and, given
    `parts`, a first chunk is there): the process and all its descendants (the workers,
    multiprocessing's fork server and resource tracker)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "dawr_mj", *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=signals_as_on_a_terminal)
    deadline = time.monotonic() + 120
    while True:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no workers within 120 s"
        descendants = _descendants(proc.pid)
        workers = [p for p, ppid in descendants if ppid != proc.pid]  # the fork server's children
        if len(workers) >= WORKERS and (parts is None or any(parts.glob("[!.]*.parquet"))):
            return proc, [p for p, _ in descendants]
        time.sleep(0.02)


def _signal_and_drain(proc: subprocess.Popen, processes: list[Proc], send) -> tuple[str, str, float]:
    """Send the signal; stdout and stderr once they reach their end (every writer has closed them),
    and the seconds that took; every descendant must have ended by then."""
    start = time.monotonic()
    send()
    try:
        stdout, stderr = proc.communicate(timeout=GONE_WITHIN)
        while any(p.running() for p in processes) and time.monotonic() < start + GONE_WITHIN:
            time.sleep(0.05)
        seconds = time.monotonic() - start
        assert not any(p.running() for p in processes), [p for p in processes if p.running()]
    finally:
        for p in processes:  # a failing test leaves nothing behind: only these processes, each once
            if p.running():
                os.kill(p.pid, signal.SIGKILL)
    return stdout.decode(), stderr.decode(), seconds


@pytest.mark.slow
@pytest.mark.parametrize(("how", "code", "said"), [
    ("SIGTERM", 143, "terminated (SIGTERM)"),
    ("SIGINT", 130, "interrupted"),  # Ctrl-C: the terminal signals the whole process group
])
def test_a_signalled_sweep_ends_its_workers_and_resumes_to_the_uninterrupted_table(reference, tmp_path, how,
                                                                                    code, said):
    spec, done = reference
    out = tmp_path / "out"
    # Ctrl-C reaches the workers too: once they run chunks they ignore it (a worker still starting
    # up would print its KeyboardInterrupt), so SIGINT comes once a chunk is done, SIGTERM at once
    parts = out / PARTS if how == "SIGINT" else None
    # after that first chunk the rest must still take seconds, or an idle machine finishes the sweep
    # before the signal: SIGINT's sweep (its folder is not resumed) has 48 points of 8 s, each its
    # own simulation (--batch 1: batched, they would take a second or two in all)
    longer = []
    if how == "SIGINT":
        long_grid = {**GRID, "plant.friction.coulomb": {"start": 12.0, "stop": 35.0, "num": 24}}
        spec = write_spec(tmp_path, {**BODY, "grid": long_grid}, name="long.yaml")
        longer = ["--set", "duration=8.0", "--batch", "1"]
    proc, processes = _start("sweep", str(spec), "--out", str(out), "--workers", str(WORKERS), *longer,
                             parts=parts)
    if how == "SIGTERM":
        send = lambda: proc.send_signal(signal.SIGTERM)  # noqa: E731
    else:
        send = lambda: os.killpg(proc.pid, signal.SIGINT)  # noqa: E731
    stdout, stderr, seconds = _signal_and_drain(proc, processes, send)
    assert proc.returncode == code, stderr
    assert stderr.splitlines()[-1] == f"{said}: the finished runs are kept in {out}; continue with --resume"
    assert "Traceback" not in stderr and stdout == "" and seconds < GONE_WITHIN
    kept = len(list((out / PARTS).glob("[!.]*.parquet"))) if (out / PARTS).exists() else 0
    assert not (out / RESULTS).exists()
    if how == "SIGINT":
        assert 0 < kept < 4  # 4 chunks of 12 points: the first done, not all
        return  # the same stop as SIGTERM's: one resume is proof enough
    assert kept < 8
    report = run_sweep(load_sweep(spec), out=out, workers=WORKERS, resume=True, progress=False)
    assert (report.resumed, report.ran) == (kept, 8 - kept)
    assert (out / RESULTS).read_bytes() == (done / RESULTS).read_bytes()


@pytest.mark.slow
def test_a_killed_sweeps_workers_end_with_it_and_its_output_ends(reference, tmp_path):
    spec, _ = reference
    proc, processes = _start("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", str(WORKERS))
    _, _, seconds = _signal_and_drain(proc, processes, lambda: proc.send_signal(signal.SIGKILL))
    assert proc.returncode == -signal.SIGKILL and seconds < GONE_WITHIN


@pytest.mark.slow
def test_a_study_stops_on_sigterm_as_a_sweep_does(tmp_path):
    spec = write_spec(tmp_path, {"name": "coulomb", "compensators": ["daw", "none"],
                                 "grid": {"plant.friction.coulomb": [10.0, 15.0, 20.0, 25.0, 30.0, 35.0]},
                                 "plot": {"x": "plant.friction.coulomb", "metrics": ["overshoot"]}})
    root, figure = tmp_path / "runs", tmp_path / "study.png"
    proc, processes = _start("study", str(spec), "--figure", str(figure), "--root", str(root),
                             "--workers", str(WORKERS))
    stdout, stderr, seconds = _signal_and_drain(proc, processes, lambda: proc.send_signal(signal.SIGTERM))
    assert proc.returncode == 143, stderr
    assert stderr.splitlines()[-1] == (f"terminated (SIGTERM): the finished runs are kept under {root}; "
                                       "run the same command again")
    assert "Traceback" not in stderr and stdout == "" and seconds < GONE_WITHIN
    assert not figure.exists() and not (root / "coulomb" / RESULTS).exists()
