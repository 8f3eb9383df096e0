import ast
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

import dawr_mj
from tests.conftest import ROOT

HEAVY = ("mujoco", "pinocchio", "numba", "rerun", "matplotlib")
"""What `import dawr_mj` must not load before a name is used: together over a second."""


def test_every_public_name_resolves():
    for name in dawr_mj.__all__:
        assert getattr(dawr_mj, name) is not None, name


def test_every_public_name_is_its_home_modules_object():
    assert sorted(dawr_mj._HOME) == sorted(dawr_mj.__all__)
    for name, home in dawr_mj._HOME.items():
        assert getattr(dawr_mj, name) is getattr(importlib.import_module(home), name), name
    assert set(dawr_mj.__all__) <= set(dir(dawr_mj))
    with pytest.raises(AttributeError, match="module 'dawr_mj' has no attribute 'run_scenarioo'"):
        dawr_mj.run_scenarioo  # noqa: B018


def test_the_stub_declares_each_public_name_once_as_a_re_export():
    """`__init__.pyi` is the one list: each name once, as `from HOME import NAME as NAME` (how a stub
    re-exports), and `_HOME` is read from it."""
    tree = ast.parse(Path(dawr_mj.__file__).with_name("__init__.pyi").read_text(encoding="utf-8"))
    aliases = [(alias.name, alias.asname, node.module) for node in tree.body
               if isinstance(node, ast.ImportFrom) for alias in node.names]
    assert all(name == asname for name, asname, _ in aliases)
    names = [name for name, _, _ in aliases]
    assert len(names) == len(set(names))
    assert {name: module for name, _, module in aliases} == dawr_mj._HOME


def _python(code: str) -> str:
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_importing_the_package_loads_nothing_heavy_until_a_name_is_used():
    out = _python(
        f"import sys, dawr_mj\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
        "dawr_mj.run_scenario\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    before, after = out.splitlines()
    assert before == "[]"
    assert "'mujoco'" in after and "'pinocchio'" in after  # run_scenario resolved, with what it needs


def test_no_module_shares_a_public_name():
    """The import system sets each submodule on its package: a module named like a public name
    would replace it once imported. No module or package of dawr_mj is named like one."""
    package = Path(dawr_mj.__file__).parent
    modules = {p.stem for p in package.glob("*.py")} | {p.name for p in package.iterdir() if p.is_dir()}
    assert not modules & set(dawr_mj.__all__)
    out = _python(
        "import dawr_mj.builders.experiment\n"
        "from dawr_mj import build\n"
        "print(build is dawr_mj.builders.experiment.build, dawr_mj.build is build)\n"
    )
    assert out == "True True\n"
