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


def test_what_type_checkers_see_is_what_loads():
    """The `if TYPE_CHECKING:` imports (for editors and type checkers) name the same homes."""
    tree = ast.parse(Path(dawr_mj.__file__).read_text(encoding="utf-8"))
    (block,) = [n for n in tree.body if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"]
    assert {alias.name: node.module for node in block.body for alias in node.names} == dawr_mj._HOME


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


def test_the_function_build_stays_the_function_when_its_module_was_imported_first():
    """The import system sets each submodule on its package; `dawr_mj.build` names the function."""
    out = _python(
        "import dawr_mj.builders.experiment, sys\n"
        "from dawr_mj import build\n"
        "print(build is sys.modules['dawr_mj.build'].build, dawr_mj.build is build)\n"
    )
    assert out == "True True\n"
