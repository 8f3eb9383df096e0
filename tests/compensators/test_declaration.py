"""A built-in law is one file: its module declares it (`LAW = BuiltIn(...)`), and the scenario
schema, `COMPENSATORS`, the palette, the figures' line styles and markers, `dawr-mj models` and
README's table of laws all read the declarations (`dawr_mj.compensators.declaration`)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest
from pydantic import BaseModel

from dawr_mj.compensators import COMPENSATORS, NoCompensator
from dawr_mj.compensators.declaration import BuiltIn, LawParams, builtin_laws
from dawr_mj.io.figures import palette
from dawr_mj.spec.laws import BUILTIN_NAMES, SPEC_MODELS, CompensatorName
from tests.conftest import ROOT, SCENARIOS

TODAY = {  # rank order, colour (Okabe-Ito, Tol), marker, line style, parameters
    "none": ((213, 94, 0), "o", "-", []),
    "daw": ((0, 114, 178), "s", "-", []),
    "conditional": ((0, 158, 115), "^", "--", []),
    "backcalc": ((204, 121, 167), "v", "--", ["tracking_time"]),
    "clamp": ((230, 159, 0), "D", "-", ["limit"]),
    "mraw": ((136, 204, 238), "P", "--", ["natural_frequency", "damping"]),
    "hanus": ((136, 34, 85), "X", "--", []),
}


def test_the_built_ins_keep_their_order_colours_markers_and_parameters():
    laws = builtin_laws()
    assert list(laws)[:len(TODAY)] == list(TODAY)
    for name, (colour, marker, style, parameters) in TODAY.items():
        law = laws[name]
        assert (law.colour, law.marker, law.line_style, law.parameters) == (colour, marker, style, parameters)


def test_everything_that_names_the_built_ins_reads_their_declarations():
    laws = builtin_laws()
    assert [law.rank for law in laws.values()] == sorted(law.rank for law in laws.values())
    assert list(COMPENSATORS) == list(laws) == list(BUILTIN_NAMES) == list(CompensatorName.__args__)
    assert list(SPEC_MODELS) == list(laws)
    for name, law in laws.items():
        assert COMPENSATORS[name] is law.law and law.law.name == name
        entry = SPEC_MODELS[name]
        assert list(entry.model_fields) == ["name", *law.parameters]  # the name first: dumps and hashes
        assert issubclass(entry, law.params)
        assert palette.FIXED[name] == law.colour and palette.colours([name]) == {name: law.colour}
        assert (palette.line_style(name), palette.marker(name)) == (law.line_style, law.marker)
    assert list(palette.FIXED)[:-1] == list(laws)  # then the twin
    assert palette.line_style("a_plugin") == palette.OTHER_LINE_STYLE
    assert palette.marker("a_plugin") == palette.OTHER_MARKER


def test_readme_s_table_of_laws_is_the_declarations():
    from dawr_mj.runners.numbers.blocks import regenerate
    from dawr_mj.runners.numbers.laws import laws_table

    stale, written = regenerate([ROOT / "README.md"], check=True, only=["laws"])
    assert (stale, written) == ([], []), "\n".join(map(str, stale)) + "\nrun `dawr-mj numbers README.md`"
    table = laws_table().splitlines()
    assert len(table) == 2 + len(builtin_laws())
    for row, law in zip(table[2:], builtin_laws().values(), strict=True):
        assert row.startswith(f"| `{law.name}` | {law.description} |")


def test_an_entry_is_described_by_its_params_docstring_or_the_law_s_description():
    for name, law in builtin_laws().items():
        own = law.params is not LawParams and vars(law.params).get("__doc__")
        assert SPEC_MODELS[name].__doc__ == (own or law.description)


class _Params(LawParams):
    gain: float | None = None


@pytest.mark.parametrize(("change", "says"), [
    ({"description": "two\nlines"}, "one line"),
    ({"colour": (0, 0, 256)}, "0-255 RGB triple"),
    ({"marker": "@"}, "the marker is one of"),
    ({"line_style": "dashed"}, "the line style is one of"),
    ({"params": BaseModel}, "LawParams subclass"),
    ({"law": int}, "not a Compensator subclass"),
])
def test_a_bad_declaration_is_refused_saying_why(change, says):
    fields = {"law": NoCompensator, "rank": 1, "description": "x", "colour": (1, 2, 3), "marker": "o",
              "params": _Params, **change}
    with pytest.raises(ValueError, match=says):
        BuiltIn(**fields)


LEAKY = '''"""A leaky integrator, dropped into the package by a test."""

from dawr_mj.compensators.base import Compensator, StepSignals, per_output
from dawr_mj.compensators.declaration import BuiltIn, LawParams, PerOutputPositive


class Leaky(Compensator):
    name = "leaky"

    def __init__(self, gains, rows, *, leak=1.0):
        super().__init__(gains, rows)
        self.leak = per_output(leak, gains, "leak")

    def advance(self, s: StepSignals):
        return s.x_c + s.h * (s.e - self.leak * s.x_c)


class LeakyParams(LawParams):
    leak: PerOutputPositive | None = None


LAW = BuiltIn(Leaky, rank=65, description="A leaky integrator.", params=LeakyParams,
              colour=(1, 2, 3), marker="*", line_style="--")
'''

CHECK = '''
import sys
from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import make_compensator
from dawr_mj.compensators import COMPENSATORS
from dawr_mj.compensators.registry import known_names
from dawr_mj.errors import ScenarioError
from dawr_mj.io.figures.palette import FIXED, line_style, marker
from dawr_mj.runners.numbers.laws import laws_table
from dawr_mj.spec.loading import load_scenario

names = list(COMPENSATORS)
assert names.index("leaky") == names.index("mraw") + 1, names  # rank 65: after mraw's 60
assert "leaky" in known_names()
assert (FIXED["leaky"], line_style("leaky"), marker("leaky")) == ((1, 2, 3), "--", "*")
assert "| `leaky` | A leaky integrator. | `leak` | `#010203` | `--` | `*` |" in laws_table()
path = sys.argv[1]
scenario = load_scenario(path, ["compensators=[none, {name: leaky, leak: 2.0}]"])
entry = scenario.compensators[1]
assert type(entry).__name__ == "LeakySpec" and entry.model_dump() == {"name": "leaky", "leak": 2.0}
try:
    load_scenario(path, ["compensators=[none, {name: leaky, lek: 2.0}]"])
except ScenarioError as error:
    print(error)
law = make_compensator(build(scenario), "leaky", 1)
print(type(law).__name__, law.leak.tolist())
'''


def test_a_law_module_dropped_into_the_package_is_a_built_in_with_nothing_else_edited(tmp_path):
    """A copy of the package with one more module, `compensators/leaky.py`, and nothing else
    changed: the law is a built-in everywhere, ranked, with its parameters, colour, line style,
    marker and row of README's table, and the factory makes it from its scenario entry."""
    shutil.copytree(ROOT / "dawr_mj", tmp_path / "dawr_mj", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "dawr_mj" / "compensators" / "leaky.py").write_text(LEAKY, encoding="utf-8")
    proc = subprocess.run([sys.executable, "-c", CHECK, str(SCENARIOS / "paper_position.yaml")], cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(tmp_path)}, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    refused, made = proc.stdout.splitlines()
    assert "field 'compensators.1.lek'" in refused and "allowed: leak, name" in refused, refused
    assert made == "Leaky [2.0]"


def test_two_laws_declared_with_one_rank_are_refused(tmp_path):
    shutil.copytree(ROOT / "dawr_mj", tmp_path / "dawr_mj", ignore=shutil.ignore_patterns("__pycache__"))
    clash = LEAKY.replace("rank=65", f"rank={builtin_laws()['daw'].rank}")
    (tmp_path / "dawr_mj" / "compensators" / "leaky.py").write_text(clash, encoding="utf-8")
    proc = subprocess.run([sys.executable, "-c", "import dawr_mj.compensators"], cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(tmp_path)}, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode != 0
    assert f"built-in laws declared with the same rank: {builtin_laws()['daw'].rank}" in proc.stderr
