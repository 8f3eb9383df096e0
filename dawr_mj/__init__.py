"""dawr_mj: dynamic anti-windup experiments on robot arms, MuJoCo as the plant, Pinocchio as the model.

The public names load on first use (PEP 562): `import dawr_mj` and the command line's `--help`
stay fast, and MuJoCo, Pinocchio and numba are imported only by what needs them. Each name is
written once, in `__init__.pyi`, as an import from its home module: type checkers read that stub,
and `_HOME` below is read from it.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

__version__ = "0.1.0"


def _homes() -> dict[str, str]:
    """Each public name -> the module that defines it, from the stub's `from M import A, B` lines."""
    stub = ast.parse(Path(__file__).with_name("__init__.pyi").read_text(encoding="utf-8"))
    return {alias.name: node.module for node in stub.body if isinstance(node, ast.ImportFrom)
            for alias in node.names}


_HOME = _homes()
__all__ = sorted(_HOME)


def __getattr__(name: str):
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # found once; later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
