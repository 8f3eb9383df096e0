"""The package's layers: each folder of dawr_mj/ is a layer that imports only from the layers below
it, read from the source (every import statement, one inside a function too), with no import
circle, no folder of more than a dozen modules and no module over 700 lines."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "dawr_mj"

LAYERS = ("ground", "robot", "plant", "control", "compensators", "spec", "sim", "builders", "analysis",
          "io", "runners", "package")
"""Bottom to top. ground: the package's top-level modules (errors, conventions, artifacts);
package: `dawr_mj/__init__` and `__main__`."""

MOST_MODULES = 12
MOST_LINES = 700


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return "package"
    if len(parts) == 2 and parts[1] not in LAYERS:
        return "ground"
    return parts[1]


def _is_type_checking(node: ast.If) -> bool:
    return ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING")


def imports(module: str, *, at_run_time: bool = False, path: Path | None = None) -> set[str]:
    """The dawr_mj modules `module` imports (its source: `path`, by default its file);
    at_run_time: leave out `if TYPE_CHECKING:` blocks (for annotations only, they never run)."""
    path = path or MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = set()
    if at_run_time:
        skipped = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If) and _is_type_checking(block)
                   for n in ast.walk(block)}
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package, node.level - 1 folders up
                above = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*above, base] if base else above)
            targets = [base, *(f"{base}.{alias.name}" for alias in node.names)]
        else:
            continue
        for target in targets:
            while target not in MODULES and "." in target:
                target = target.rpartition(".")[0]
            if target in MODULES and target not in (module, "dawr_mj"):
                found.add(target)
    return found


def test_every_module_has_a_layer():
    assert {layer(module) for module in MODULES} <= set(LAYERS)
    assert sum(layer(module) == "ground" for module in MODULES) <= 4, "the ground stays small"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_a_module_imports_only_from_its_layer_or_below(module):
    rank = LAYERS.index(layer(module))
    upward = sorted(target for target in imports(module) if LAYERS.index(layer(target)) > rank)
    assert not upward, f"{module} ({layer(module)}) imports up: {upward}"


def test_there_is_no_import_circle():
    graph = {module: imports(module, at_run_time=True) for module in MODULES}
    done: set[str] = set()

    def visit(module, path):
        if module in path:
            raise AssertionError("import circle: " + " -> ".join([*path[path.index(module):], module]))
        if module in done:
            return
        for target in sorted(graph[module]):
            visit(target, [*path, module])
        done.add(module)

    for module in sorted(graph):
        visit(module, [])


def test_folders_and_modules_stay_small():
    folders: dict[Path, int] = {}
    for path in MODULES.values():
        if path.name != "__init__.py":
            folders[path.parent] = folders.get(path.parent, 0) + 1
    crowded = {str(folder.relative_to(PACKAGE)): n for folder, n in folders.items() if n > MOST_MODULES}
    assert not crowded, crowded
    long = {module: n for module, path in MODULES.items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MOST_LINES}
    assert not long, long


def test_the_check_sees_a_lazy_upward_import_and_a_type_only_one(tmp_path):
    """The checks can fail: a robot module importing the loop inside a function points up, and an
    import under TYPE_CHECKING counts for the layers but not for circles."""
    source = tmp_path / "model.py"
    source.write_text("from typing import TYPE_CHECKING\n"
                      "if TYPE_CHECKING:\n    from dawr_mj.analysis.metrics import METRICS\n"
                      "def f():\n    from dawr_mj.sim.loop import run_rows\n")
    found = imports("dawr_mj.robot.model", path=source)
    assert found == {"dawr_mj.sim.loop", "dawr_mj.analysis.metrics"}
    assert imports("dawr_mj.robot.model", path=source, at_run_time=True) == {"dawr_mj.sim.loop"}
    assert all(LAYERS.index(layer(m)) > LAYERS.index("robot") for m in found)
