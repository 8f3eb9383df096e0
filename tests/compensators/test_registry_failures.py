"""A user law whose own code fails (compensators.registry `plugin_code`): at import, on reading its
attribute, or when it is built, whatever it raises (SystemExit too) is one problem naming the law,
its module and the exception; an installed one that nothing names is left out with one warning.

The plugins are modules written into tmp_path; an installed one is a real distribution there (a
`NAME.dist-info` folder that `importlib.metadata.entry_points` finds on sys.path). The helpers are
shared with the CLI's tests (tests/hostile/test_plugins.py).
"""

import sys

import pytest
import yaml

from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import make_compensator
from dawr_mj.compensators import registry
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import SCENARIOS


def _syntax_error(source: str, module: str) -> str:
    """What Python says of `source`, the file of `module`, that does not compile."""
    try:
        compile(source, f"{module}.py", "exec")
    except SyntaxError as exc:
        return str(exc)
    raise AssertionError("the source compiles")


LAW = '''
from dawr_mj import NoCompensator


class Law(NoCompensator):
    """x_c+ = x_c + h e, as none."""
'''

SYNTAX_ERROR = "\ndef broken(:\n    pass\n"

FAILURES = {
    "runtime_error": ("raise RuntimeError('no GPU here')\n" + LAW,
                      "importing it raised RuntimeError: no GPU here"),
    "syntax_error": (LAW + SYNTAX_ERROR, "importing it raised SyntaxError: "
                     + _syntax_error(LAW + SYNTAX_ERROR, "plug_syntax_error")),
    "zero_division": ("RATE = 1 / 0\n" + LAW, "importing it raised ZeroDivisionError: division by zero"),
    "module_getattr": ("def __getattr__(name):\n    raise RuntimeError(f'no {name} today')\n",
                       "reading its attribute 'Law' raised RuntimeError: no Law today"),
    "exit_0": ("import sys\nsys.exit(0)\n" + LAW, "importing it raised SystemExit: 0"),
    "exit_7": ("raise SystemExit(7)\n" + LAW, "importing it raised SystemExit: 7"),
    "own_base_exception": ("class Halt(BaseException):\n    pass\n\n\nraise Halt('stop')\n" + LAW,
                           "importing it raised Halt: stop"),
    "exit_in_init": (LAW + "\n    def __init__(self, gains, rows):\n        raise SystemExit(3)\n",
                     "building it (Law.from_params) raised SystemExit: 3"),
}
"""Failure kind -> the plugin module's source (a `Law` class where it gets that far) and what the
problem says after `law 'NAME' (module 'MODULE'): `."""


def module_of(kind: str) -> str:
    return f"plug_{kind}"


def write_plugins(folder, kinds=tuple(FAILURES), *, good: bool = False):
    """Each failure kind's module `plug_KIND.py` in `folder` (and `plug_good.py`, a law that
    loads, with `good`); returns `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    for kind in kinds:
        (folder / f"{module_of(kind)}.py").write_text(FAILURES[kind][0])
    if good:
        (folder / "plug_good.py").write_text(LAW)
    return folder


def install(folder, laws: dict[str, str]):
    """A distribution `plug-laws` in `folder` whose entry points of dawr_mj.compensators are
    `laws` (name -> MODULE:ATTRIBUTE), as pip leaves an installed package; returns `folder`."""
    info = folder / "plug_laws-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: plug-laws\nVersion: 0.1\n")
    lines = "".join(f"{name} = {path}\n" for name, path in laws.items())
    (info / "entry_points.txt").write_text(f"[{registry.ENTRY_POINT_GROUP}]\n{lines}")
    return folder


def expected(law: str, kind: str) -> str:
    """What the problem of law `law` failing as `kind` says."""
    return f"law '{law}' (module '{module_of(kind)}'): {FAILURES[kind][1]}"


def scenario_document(compensators) -> dict:
    doc = yaml.safe_load((SCENARIOS / "paper_position.yaml").read_text())
    doc.update(compensators=compensators, expect={})
    return doc


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """Every failure kind's module importable (tmp_path on sys.path), forgotten afterwards; no
    installed law left out yet in this process."""
    write_plugins(tmp_path, good=True)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry, "_LEFT_OUT", set())
    yield tmp_path
    for name in [*map(module_of, FAILURES), "plug_good"]:
        sys.modules.pop(name, None)


def _problem(compensators, law: str) -> str:
    """The one problem of a scenario listing `compensators`, at load time or when law `law` is built."""
    with pytest.raises(ScenarioError) as info:
        make_compensator(build(validate_scenario(scenario_document(compensators), file="s.yaml")), law, 1)
    assert len(info.value.problems) == 1
    return str(info.value.problems[0])


@pytest.mark.parametrize("kind", FAILURES)
def test_a_class_whose_own_code_fails_is_one_problem_naming_law_module_and_exception(plugins, kind):
    entry = {"name": "mine", "class": f"{module_of(kind)}:Law"}
    problem = _problem(["none", entry], "mine")
    field = "compensators.1" if kind == "exit_in_init" else "compensators.1.class"
    assert problem.startswith(f"s.yaml: field '{field}': got ")
    assert problem.endswith(expected("mine", kind)) and "\n" not in problem, problem


@pytest.mark.parametrize("kind", FAILURES)
def test_an_installed_law_whose_own_code_fails_is_one_problem_when_a_scenario_names_it(
        plugins, monkeypatch, kind):
    site = install(plugins / "site", {"broken": f"{module_of(kind)}:Law"})
    monkeypatch.syspath_prepend(str(site))
    problem = _problem(["none", "broken"], "broken")
    assert problem.startswith("s.yaml: field 'compensators.1': got ")
    assert problem.endswith(expected("broken", kind)) and "\n" not in problem, problem


def test_an_installed_law_that_does_not_load_is_left_out_with_one_warning_once(plugins, monkeypatch, capsys):
    site = install(plugins / "site", {"broken": "plug_exit_7:Law", "good": "plug_good:Law"})
    monkeypatch.syspath_prepend(str(site))
    assert registry.loadable_installed_laws() == {"good": "plug_good:Law"}
    assert registry.loadable_installed_laws() == {"good": "plug_good:Law"}  # again: not said again
    assert capsys.readouterr().err == (
        f"warning: entry point broken = plug_exit_7:Law (group dawr_mj.compensators) is left out: "
        f"{expected('broken', 'exit_7')}\n"
    )
    assert "broken" in registry.known_names()  # still a name: a scenario naming it gets the problem


def test_ctrl_c_in_a_plugin_still_interrupts(plugins):
    """KeyboardInterrupt (and GeneratorExit) are not the plugin failing: they go on as they are,
    while the plugin's SystemExit beside it is a problem."""
    (plugins / "plug_ctrl_c.py").write_text("raise KeyboardInterrupt\n")
    with pytest.raises(ValueError, match="raised SystemExit: 7$"):
        registry.resolve_law("mine", "plug_exit_7:Law")
    with pytest.raises(KeyboardInterrupt):
        registry.resolve_law("mine", "plug_ctrl_c:Law")
