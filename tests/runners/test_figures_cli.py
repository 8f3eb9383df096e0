"""The figure options of `run` and `compare` through the real CLI: `--joints` (a subset, and an
unknown name refused before the simulation with nothing written), `--figure-format` and
`--figure-preset` (the files keep their stems, the same bytes run after run, the report shows or
links them, and the previous run's PNGs go)."""

from __future__ import annotations

import base64
import struct
import xml.etree.ElementTree as ElementTree

import pytest

from dawr_mj.io.run_folder import LOCK_FILE, RECORD_FILE
from tests.conftest import SCENARIOS, run_cli

PUSH = [str(SCENARIOS / "panda_push.yaml"), "--no-rerun", "--quiet", "--set", "duration=2",
        "--set", "disturbances.0.end=1.5"]
"""panda_push cut to 2 s (joint 6 still saturates)."""
PAPER = [str(SCENARIOS / "paper_position.yaml"), "--no-rerun", "--quiet", "--set", "duration=0.3",
         "--set", "disturbances.0.start=0.05", "--set", "disturbances.0.end=0.2"]
"""0.3 s of sec. 5.1: the figures, in little time."""


def _visible(folder) -> set[str]:
    return {p.name for p in folder.iterdir()} - {LOCK_FILE, RECORD_FILE} if folder.exists() else set()


@pytest.mark.slow
def test_joints_draws_the_joints_named_in_their_order(tmp_path):
    result = run_cli("run", *PUSH, "--out", str(tmp_path), "--joints", "panda_joint2,panda_joint6")
    assert result.returncode == 0, result.stderr
    data = (tmp_path / "overlay.png").read_bytes()
    assert struct.unpack(">II", data[16:24]) == (1600, 900)  # two cells of 800 x 900 side by side


@pytest.mark.slow
def test_an_unknown_joint_is_one_line_of_bad_input_and_nothing_is_written(tmp_path):
    out = tmp_path / "out"
    result = run_cli("compare", *PUSH, "--out", str(out), "--joints", "panda_joint6,panda_jiont2")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        f"error: {SCENARIOS / 'panda_push.yaml'}: field '--joints': got 'panda_jiont2'; one of the robot's "
        "joints: panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, "
        "panda_joint7, or all alone (did you mean 'panda_joint2'?)"
    ]
    assert _visible(out) == set() and result.stdout == ""


@pytest.mark.slow
def test_joints_too_many_for_a_paper_page_are_one_line_of_bad_input_and_nothing_is_written(tmp_path):
    out = tmp_path / "out"
    result = run_cli("compare", *PUSH, "--out", str(out), "--joints", "all", "--figure-preset", "paper-2col")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"error: {SCENARIOS / 'panda_push.yaml'}: field '--joints': got 'all'; at most 3 joints: a "
        "paper-2col figure of 7 compensators is at most 9.5 in tall (one page); name fewer, or use "
        "--figure-preset screen"
    ]
    assert _visible(out) == set() and result.stdout == ""


def test_an_empty_joint_name_is_refused_by_the_parser(tmp_path):
    result = run_cli("run", *PAPER, "--out", str(tmp_path / "out"), "--joints", "slider,")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.splitlines()[-1] == ("dawr-mj run: error: argument --joints: got 'slider,'; joint "
                                              "names separated by commas, none empty")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_svg_on_a_paper_column_twice_gives_the_same_bytes_and_a_pdf_run_replaces_them(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        result = run_cli("run", *PAPER, "--out", str(out), "--figure-format", "svg",
                         "--figure-preset", "paper-1col")
        assert result.returncode == 0, result.stderr
    svgs = ["overlay.svg", "none.svg", "daw.svg"]
    assert {name for name in _visible(a) if name.rsplit(".", 1)[1] in ("svg", "png", "pdf")} == set(svgs)
    for name in svgs:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    root = ElementTree.fromstring((a / "overlay.svg").read_bytes())
    assert root.get("width") == "252pt"  # 3.5 in
    report = (a / "report.html").read_text()
    for name in svgs:  # embedded: the page travels alone
        encoded = base64.b64encode((a / name).read_bytes()).decode("ascii")
        assert f'<img src="data:image/svg+xml;base64,{encoded}"' in report, name

    result = run_cli("run", *PAPER, "--out", str(a), "--figure-format", "pdf")
    assert result.returncode == 0, result.stderr
    assert not _visible(a) & set(svgs)  # the run folder's record: the previous run's figures go
    pdf = (a / "overlay.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and len(pdf) < 2_000_000
    report = (a / "report.html").read_text()
    assert '<a href="overlay.pdf">' in report and "<img" not in report  # browsers do not show a PDF in <img>
