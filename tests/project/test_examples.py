"""The scripts in examples/ and the notebook: each runs for real and prints what it claims.

The scripts run as subprocesses from an unrelated folder (they find the scenarios beside
themselves); the notebook runs in a real IPython kernel (nbclient + ipykernel) on a copy, so the
committed file is never rewritten, and it must be the current conversion of examples/paper.py.
"""

import os
import re
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

EXAMPLES = ROOT / "examples"
LAWS = ("none", "daw", "conditional", "backcalc", "clamp")


def _run_example(name: str, cwd) -> str:
    # the timeout only stops a hang: how long an example takes is the bench's to say, not a test's
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name)], cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT),
                                                              "MPLBACKEND": "Agg"},
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_paper_5_1_prints_the_overshoots_and_the_ratio_of_J(tmp_path):
    out = _run_example("paper_5_1.py", tmp_path)
    lines = out.splitlines()
    assert lines[:2] == ["overshoot none: 0.2391 m", "overshoot daw: 0.0305 m"]  # the README's table
    ratio = float(re.fullmatch(r"J daw / J none: (\S+)", lines[2]).group(1))
    assert 0.0 <= ratio < 1e-12  # Theorem 1: round-off
    assert len(lines) == 3


@pytest.mark.slow
def test_gain_sweep_prints_a_table_of_every_gain_and_law(tmp_path):
    out = _run_example("gain_sweep.py", tmp_path)
    lines = out.splitlines()
    assert lines[0].split() == ["overshoot", "peak_abs_xc", "settling_time", "J"]
    assert lines[1].split() == ["K_P", "law"]
    body = [line.split() for line in lines[2:]]
    assert [row[-5] for row in body] == ["none", "daw"] * 4
    assert [row[0] for row in body[::2]] == ["250", "500", "1000", "2000"]
    overshoot = {(kp, row[-5]): float(row[-4]) for kp, pair in zip((250, 500, 1000, 2000), zip(body[::2],
                 body[1::2], strict=True), strict=True) for row in pair}
    assert overshoot[(1000, "none")] == 0.2391 and overshoot[(1000, "daw")] == 0.03052
    for kp in (250, 500, 1000, 2000):  # DAW cuts the overshoot to under a quarter at every gain
        assert overshoot[(kp, "daw")] < 0.25 * overshoot[(kp, "none")]


def _cells(nb) -> list[tuple]:
    return [(cell.cell_type, cell.source, dict(cell.metadata)) for cell in nb.cells]


def test_the_notebook_is_the_current_conversion_of_its_script():
    import jupytext  # here, not at collection: a third of a second
    import nbformat

    committed = nbformat.read(EXAMPLES / "paper.ipynb", as_version=4)
    # what `jupytext --to ipynb examples/paper.py` writes
    text = jupytext.writes(jupytext.read(EXAMPLES / "paper.py"), fmt="ipynb")
    converted = nbformat.reads(text, as_version=4)
    assert _cells(committed) == _cells(converted), "run: jupytext --to ipynb examples/paper.py"
    assert committed.metadata == converted.metadata
    assert all(not cell.get("outputs") for cell in committed.cells), "commit the notebook without outputs"


@pytest.mark.slow
def test_the_notebook_runs_end_to_end_in_a_kernel(tmp_path, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    copy = tmp_path / "paper.ipynb"
    shutil.copy(EXAMPLES / "paper.ipynb", copy)
    before = (EXAMPLES / "paper.ipynb").read_bytes()
    nb = nbformat.read(copy, as_version=4)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    # the kernel starts in examples/, as when the notebook is opened there
    where = {"metadata": {"path": str(EXAMPLES)}}
    client = NotebookClient(nb, timeout=120, kernel_name="python3", resources=where)
    client.execute()
    nbformat.write(nb, copy)
    assert (EXAMPLES / "paper.ipynb").read_bytes() == before

    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    errors = [out for cell in code for out in cell.outputs if out.output_type == "error"]
    assert errors == []
    figures = [cell for cell in code if any("image/png" in out.get("data", {}) for out in cell.outputs)]
    assert len(figures) == 4  # Figs. 2-5
    for cell, figure in zip(figures, ("Fig. 2", "Fig. 3", "Fig. 4", "Fig. 5"), strict=True):
        assert figure in cell.source
    (table,) = [cell for cell in code if "table" in cell.metadata.get("tags", [])]
    text = "".join(out["data"]["text/plain"] for out in table.outputs if "text/plain" in out.get("data", {}))
    assert all(re.search(rf"\b{law}\b", text) for law in (*LAWS, "unsaturated")), text
    assert "5.1 position [m]" in text and "5.2 force [N]" in text
    claims = "".join(out.text for out in code[-1].outputs if out.output_type == "stream")
    assert claims.startswith("5.1: overshoot daw / none = 0.128")
    assert "\n5.2: overshoot daw / none = 0.071" in claims
