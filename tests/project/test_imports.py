"""Every module of the package imports (the fast lane, `pytest -m "not slow"`, runs this too): a
module that no other test reaches still fails here on a broken import."""

import importlib
import pkgutil
import runpy
import sys

import pytest

import dawr_mj

MODULES = sorted(m.name for m in pkgutil.walk_packages(dawr_mj.__path__, prefix="dawr_mj."))
"""Every module and package under dawr_mj/, found by walking the folders (not from a list)."""


def test_the_walk_finds_every_layer():
    layers = {name.split(".")[1] for name in MODULES if name.count(".") >= 2}
    assert {"robot", "plant", "control", "compensators", "spec", "sim", "builders", "analysis", "io",
            "runners"} <= layers
    assert len(MODULES) > 80


@pytest.mark.parametrize("name", [m for m in MODULES if m != "dawr_mj.__main__"])
def test_every_module_imports(name):
    module = importlib.import_module(name)
    assert module.__name__ == name and module.__file__


def test_python_m_dawr_mj_runs_the_cli(monkeypatch, capsys):
    """`dawr_mj.__main__` exits at import (`python -m dawr_mj`): run as the interpreter runs it."""
    monkeypatch.setattr(sys, "argv", ["dawr-mj", "--help"])
    with pytest.raises(SystemExit) as stopped:
        runpy.run_module("dawr_mj", run_name="__main__")
    assert stopped.value.code == 0
    assert capsys.readouterr().out.startswith("usage: dawr-mj ")
