"""Odd files where the harness expects a regular one, and Markdown files whose generated parts it
rewrites, through the real CLI.

- A FIFO (or a folder) where a file is read or replaced: a scenario, a sweep spec, the lock and
  the record of an `--out`, `sweep.json` and `results.parquet` on `--resume`, `suite --readme`,
  `numbers FILE`. Reading a FIFO waits for a writer for ever: each command must exit 2 at once
  with one line naming the file and what it is. A hang fails the test (`QUICK`), never blocks it.
- `suite --readme` and `numbers FILE` keep every byte outside their markers (CRLF line endings
  too) and write the generated part in the file's line ending; markers in a fenced code block
  are examples, not markers; a symlinked README stays a link and its target is rewritten.
- What can be checked before the work is: a README whose docs/ cannot be written, a study
  `--figure` that is a folder, lies under a file or names a format no figure is written in.
  (The tests run as root, for whom a chmod'ed folder stays writable: the unwritable folders here
  lie under a regular file, which fails for root too.)
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from dawr_mj.artifacts import write_atomic
from dawr_mj.io.run_folder import LOCK_FILE, RECORD_FILE, RunFolder
from tests.conftest import SCENARIOS, run_cli
from tests.runners.suite.test_suite import PUBLISH
from tests.runners.sweep.test_runner import write_spec

QUICK = 30.0
"""[s] a refusal takes the CLI's start and a check; a FIFO read would wait for ever: past this, the
subprocess is killed and the test fails."""
PAPER = str(SCENARIOS / "paper_position.yaml")
TINY = ["--set", "duration=0.3", "--set", "disturbances.0.start=0.05", "--set", "disturbances.0.end=0.2",
        "--quiet", "--no-rerun"]
SWEEP = {"name": "coulomb", "compensators": ["none"], "grid": {"plant.friction.coulomb": [15.0, 20.0]},
         "plot": {"x": "plant.friction.coulomb", "metrics": ["overshoot"]}}
"""A one-axis sweep of 2 points: what a study runs."""
LAWS_BLOCK = ("<!-- numbers:laws:begin -->", "<!-- numbers:laws:end -->")
"""The numbers block made from the laws' declarations alone: no simulation."""


def refused(*args: str, cwd: Path | None = None) -> str:
    """The one line `dawr-mj ARGS` refuses with (exit 2, at once, no traceback)."""
    start = time.monotonic()
    proc = run_cli(*args, cwd=cwd, timeout=QUICK)  # a hang raises TimeoutExpired: the test fails
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert time.monotonic() - start < QUICK
    return lines[0]


def visible_files(folder: Path) -> set[Path]:
    """Every path under `folder` but the harness's hidden lock and record files."""
    return {p for p in folder.rglob("*") if p.name not in (LOCK_FILE, RECORD_FILE)}


def owned_folder(path: Path, name: str) -> Path:
    """A run's `--out` whose record names `name` (as a run that wrote it leaves it)."""
    with RunFolder(path) as folder, folder.staged() as stage:
        write_atomic(stage / name, b"{}")
    (path / name).unlink()
    return path


# ------------------------------------------------------------------------------------------------
# FIFOs, folders where a regular file is read or replaced


def _scenario(tmp: Path, odd: Path) -> list[str]:
    return ["run", str(odd), "--out", str(tmp / "out")]


def _spec(tmp: Path, odd: Path) -> list[str]:
    return ["sweep", str(odd), "--out", str(tmp / "out")]


def _run_lock(tmp: Path, odd: Path) -> list[str]:
    return ["run", PAPER, "--out", str(odd.parent), *TINY]


def _sweep_resume(tmp: Path, odd: Path) -> list[str]:
    return ["sweep", str(write_spec(tmp, SWEEP)), "--out", str(odd.parent), "--resume", "--workers", "1"]


def _readme(tmp: Path, odd: Path) -> list[str]:
    return [*PUBLISH, "--out", str(tmp / "out"), "--readme", str(odd)]


def _numbers(tmp: Path, odd: Path) -> list[str]:
    return ["numbers", str(odd)]


def _numbers_check(tmp: Path, odd: Path) -> list[str]:
    return ["numbers", str(odd), "--check"]


FIFO_PLACES = {
    "scenario": ("s.yaml", _scenario),
    "sweep spec": ("spec.yaml", _spec),
    "run lock": (f"out/{LOCK_FILE}", _run_lock),
    "run record": (f"out/{RECORD_FILE}", _run_lock),
    "sweep.json on --resume": ("out/sweep.json", _sweep_resume),
    "results.parquet on --resume": ("out/results.parquet", _sweep_resume),
    "suite --readme": ("README.md", _readme),
    "numbers FILE": ("doc.md", _numbers),
    "numbers FILE --check": ("doc.md", _numbers_check),
}


@pytest.mark.slow
@pytest.mark.parametrize("place", list(FIFO_PLACES))
def test_a_fifo_where_a_file_is_expected_is_refused_at_once_naming_it(tmp_path, place):
    name, command = FIFO_PLACES[place]
    fifo = tmp_path / name
    fifo.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(fifo)
    args = command(tmp_path, fifo)
    before = visible_files(tmp_path)
    line = refused(*args)
    assert f"{fifo}: a FIFO, not a regular file" in line
    assert visible_files(tmp_path) == before  # nothing written, no out folder made


def _run_own_file(tmp: Path) -> tuple[Path, list[str]]:
    """A run's own metrics.json, replaced by a folder since: no file can be renamed over it."""
    out = owned_folder(tmp / "out", "metrics.json")
    (out / "metrics.json").mkdir()
    return out / "metrics.json", ["run", PAPER, "--out", str(out), *TINY]


def _run_record(tmp: Path) -> tuple[Path, list[str]]:
    (tmp / "out" / RECORD_FILE).mkdir(parents=True)
    return tmp / "out" / RECORD_FILE, ["run", PAPER, "--out", str(tmp / "out"), *TINY]


def _sweep_manifest(tmp: Path) -> tuple[Path, list[str]]:
    (tmp / "out" / "sweep.json").mkdir(parents=True)
    return tmp / "out" / "sweep.json", _sweep_resume(tmp, tmp / "out" / "sweep.json")


def _sweep_timing(tmp: Path) -> tuple[Path, list[str]]:
    """timing.json is written after every point ran: a folder there is refused before."""
    (tmp / "out" / "timing.json").mkdir(parents=True)
    return tmp / "out" / "timing.json", _sweep_resume(tmp, tmp / "out" / "timing.json")


def _readme_folder(tmp: Path) -> tuple[Path, list[str]]:
    (tmp / "README.md").mkdir()
    return tmp / "README.md", _readme(tmp, tmp / "README.md")


def _numbers_folder(tmp: Path) -> tuple[Path, list[str]]:
    (tmp / "doc.md").mkdir()
    return tmp / "doc.md", ["numbers", str(tmp / "doc.md")]


def _study_figure(tmp: Path) -> tuple[Path, list[str]]:
    (tmp / "study.png").mkdir()
    return tmp / "study.png", ["study", str(write_spec(tmp, SWEEP)), "--figure", str(tmp / "study.png"),
                               "--root", str(tmp / "runs"), "--workers", "1"]


FOLDER_PLACES = {"a run's own file": _run_own_file, "the run record": _run_record,
                 "sweep.json on --resume": _sweep_manifest, "a sweep's timing.json": _sweep_timing,
                 "suite --readme": _readme_folder, "numbers FILE": _numbers_folder,
                 "study --figure": _study_figure}


@pytest.mark.slow
@pytest.mark.parametrize("place", list(FOLDER_PLACES))
def test_a_folder_where_a_file_is_expected_is_refused_before_the_work(tmp_path, place):
    folder, args = FOLDER_PLACES[place](tmp_path)
    before = visible_files(tmp_path)
    assert f"{folder}: a folder, not a regular file" in refused(*args)
    assert visible_files(tmp_path) == before


# ------------------------------------------------------------------------------------------------
# Generated parts: CRLF, fenced examples, links


HEAD = ("# a project\r\n\r\nThe generated part sits between two marker lines:\r\n\r\n"
        "```markdown\r\n{begin}\r\nexample: not a generated part\r\n{end}\r\n```\r\n\r\n"
        "~~~\r\n{begin}\r\n~~~\r\n\r\n")
TAIL = "\r\nkept\ras it is\r\n\r\n"


def _crlf_document(begin: str, end: str) -> tuple[str, str, str]:
    """(what precedes the generated part, the part, what follows it) of a CRLF Markdown file that
    shows its markers in fenced code blocks before the real ones."""
    head = HEAD.format(begin=begin, end=end) + begin + "\r\n"
    return head, "old\r\n", end + "\r\n" + TAIL


def _assert_kept_around(data: bytes, head: str, tail: str) -> str:
    """The generated part of `data`, once every byte around it is checked to be as it was and
    every line of it to end in CRLF."""
    assert data.startswith(head.encode()) and data.endswith(tail.encode())
    part = data[len(head.encode()): len(data) - len(tail.encode())]
    assert part.count(b"\r\n") >= 3 and b"\n" not in part.replace(b"\r\n", b""), part
    return part.decode("utf-8")


@pytest.mark.slow
def test_numbers_keeps_crlf_and_the_fenced_examples_and_writes_crlf(tmp_path):
    doc = tmp_path / "doc.md"
    head, old, tail = _crlf_document(*LAWS_BLOCK)
    doc.write_bytes((head + old + tail).encode())
    proc = run_cli("numbers", str(doc), timeout=120)
    assert proc.returncode == 0 and f"wrote {doc}" in proc.stdout, proc.stderr
    part = _assert_kept_around(doc.read_bytes(), head, tail)
    assert "| law | what it does |" in part and "| `daw` |" in part
    check = run_cli("numbers", str(doc), "--check", timeout=120)  # compared in the file's line ending
    assert (check.returncode, check.stdout) == (0, "every block is up to date\n"), check.stdout + check.stderr


@pytest.mark.slow
def test_numbers_writes_through_a_symlinked_file(tmp_path):
    target = tmp_path / "real" / "doc.md"
    target.parent.mkdir()
    target.write_text(f"# doc\n{LAWS_BLOCK[0]}\nSTALE\n{LAWS_BLOCK[1]}\n")
    link = tmp_path / "doc.md"
    link.symlink_to(target)
    proc = run_cli("numbers", str(link), timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and link.readlink() == target
    assert "STALE" not in target.read_text() and "| `daw` |" in target.read_text()
    assert sorted(p.name for p in target.parent.iterdir()) == ["doc.md"]  # no temporary left


@pytest.mark.slow
def test_suite_readme_keeps_crlf_fenced_examples_and_its_link(tmp_path):
    """One suite run: a symlinked CRLF README that shows the markers in fenced code blocks keeps
    every byte outside its real markers, gets a CRLF generated part, and stays a link."""
    target = tmp_path / "source" / "README.md"
    target.parent.mkdir()
    head, old, tail = _crlf_document("<!-- suite:begin -->", "<!-- suite:end -->")
    target.write_bytes((head + old + tail).encode())
    link = tmp_path / "README.md"
    link.symlink_to(target)
    proc = run_cli(*PUBLISH, "--out", str(tmp_path / "out"), "--readme", str(link))
    assert proc.returncode == 0, proc.stderr
    assert link.is_symlink() and link.readlink() == target
    part = _assert_kept_around(target.read_bytes(), head, tail)
    assert "| scenario (y) | none | daw | unsaturated |" in part
    assert (tmp_path / "docs" / "suite" / "league.md").is_file()  # beside the README as given


# ------------------------------------------------------------------------------------------------
# Refused before the work


@pytest.mark.slow
def test_a_readme_whose_docs_cannot_be_written_is_refused_before_the_suite(tmp_path):
    """docs/ is a regular file: league.md's folder cannot be made (for root too)."""
    readme = tmp_path / "README.md"
    readme.write_text("# a project\n<!-- suite:begin -->\n<!-- suite:end -->\n")
    (tmp_path / "docs").write_text("not a folder")
    line = refused(*PUBLISH, "--out", str(tmp_path / "out"), "--readme", str(readme))
    assert f"{tmp_path / 'docs' / 'suite'} lies under {tmp_path / 'docs'}, which is a file" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md", "docs"]
    assert readme.read_text() == "# a project\n<!-- suite:begin -->\n<!-- suite:end -->\n"


@pytest.mark.slow
@pytest.mark.parametrize(("figure", "said"), [
    ("study.jpg", "{path}: field '--figure': got '.jpg'; a file name ending in .png, .pdf, .svg"),
    ("plain/figures/study.png",
     "{path} cannot be written: its folder {path.parent} lies under {folder}, which is a file"),
])
def test_a_study_figure_that_cannot_be_written_is_refused_before_the_sweeps(tmp_path, figure, said):
    (tmp_path / "plain").write_text("a regular file, where the figure's folder would go (for root too)")
    path = tmp_path / figure
    line = refused("study", str(write_spec(tmp_path, SWEEP)), "--figure", str(path),
                   "--root", str(tmp_path / "runs"), "--workers", "1")
    assert said.format(path=path, folder=tmp_path / "plain") in line
    assert not (tmp_path / "runs").exists() and not path.exists()

