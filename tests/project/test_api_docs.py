"""The public API is documented: a docstring on every class and function of `dawr_mj.__all__`,
every public name in README's Python API section, and that section's code runs as written."""

import inspect
import os
import re
import subprocess
import sys

import pytest

import dawr_mj
from tests.conftest import ROOT

README = ROOT / "README.md"


def python_api_section() -> str:
    text = README.read_text(encoding="utf-8")
    start = text.index("\n## Python API\n")
    end = text.index("\n## ", start + 1)
    return text[start:end]


def own_docstring(value) -> str:
    """The docstring the object itself declares (a class's, not one inherited from its base)."""
    if inspect.isclass(value):
        doc = value.__dict__.get("__doc__")
    else:
        doc = value.__doc__
    return (doc or "").strip()


def test_every_public_class_and_function_has_a_docstring():
    documented = [n for n in dawr_mj.__all__ if inspect.isclass(getattr(dawr_mj, n))
                  or inspect.isfunction(getattr(dawr_mj, n))]
    assert len(documented) == len(dawr_mj.__all__) - 2  # all but the constants METRICS, COMPENSATORS
    missing = [name for name in documented if not own_docstring(getattr(dawr_mj, name))]
    assert missing == []


def test_every_public_name_is_in_the_python_api_section():
    section = python_api_section()
    code = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    prose = re.sub(r"```python\n.*?```", "", section, flags=re.S)
    quoted = " ".join([*re.findall(r"`([^`]+)`", prose), *code])  # named as code, not in passing
    missing = [name for name in dawr_mj.__all__ if not re.search(rf"\b{re.escape(name)}\b", quoted)]
    assert missing == []
    assert "`dawr_mj.__all__`" in section  # it says which names are the stable surface


@pytest.mark.slow
def test_the_python_api_sections_code_runs_as_written(tmp_path):
    """Its blocks, in order, in one interpreter, from a folder whose `scenarios/` is the checkout's
    (so the sweep's run folder lands in the temporary folder)."""
    blocks = re.findall(r"```python\n(.*?)```", python_api_section(), flags=re.S)
    assert len(blocks) >= 4
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    proc = subprocess.run([sys.executable, "-c", "\n".join(blocks)], cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.splitlines()
    assert out[0] == "(5000,) (5000, 1) (5000, 1) (5000, 2, 1)"  # duration=5.0 at 1 ms
    assert out[2] == "{'slider': 'm'}"
    assert out[-1] == "['duration', 'compensators.0']"
    assert (tmp_path / "runs" / "friction" / "results.parquet").is_file()
