"""User laws (compensators.registry): a plugin package installed with real pip and raced through
the real CLI, `class:` paths, `register_compensator`, and the example script."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

import dawr_mj
from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import make_compensator
from dawr_mj.compensators import COMPENSATORS, NoCompensator, registry
from dawr_mj.compensators.registry import register_compensator
from dawr_mj.errors import ScenarioError
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import ROOT

LAW = '''
import numpy as np

from dawr_mj.compensators.base import Compensator


class LeakyIntegrator(Compensator):
    """x_c' = e - leak x_c, x_c+ = x_c + h (e - leak x_c)."""

    name = "leaky"

    def __init__(self, gains, rows, *, leak=1.0):
        super().__init__(gains, rows)
        self.leak = np.broadcast_to(np.asarray(leak, dtype=float), gains.ki.shape)
        if not np.all(np.isfinite(self.leak) & (self.leak >= 0.0)):
            raise ValueError(f"leak must be finite and >= 0 [1/s], got {self.leak.tolist()}")

    def advance(self, s):
        return s.x_c + s.h * (s.e - self.leak * s.x_c)


NOT_A_LAW = 3
'''

PYPROJECT = '''
[build-system]
requires = []
build-backend = "wheel_backend"
backend-path = ["."]

[project]
name = "leaky-laws"
version = "0.1"

[project.entry-points."dawr_mj.compensators"]
leaky = "leaky_laws.laws:LeakyIntegrator"
'''

# setuptools needs `wheel` to build a wheel, and the test must run offline: a PEP 517 backend of a
# few lines writes the wheel (with the entry point) that pip then installs for real
BACKEND = '''
import base64
import hashlib
import zipfile
from pathlib import Path

DIST = "leaky_laws-0.1.dist-info"
META = {
    f"{DIST}/METADATA": "Metadata-Version: 2.1\\nName: leaky-laws\\nVersion: 0.1\\n",
    f"{DIST}/WHEEL": "Wheel-Version: 1.0\\nGenerator: test\\nRoot-Is-Purelib: true\\nTag: py3-none-any\\n",
    f"{DIST}/entry_points.txt": "[dawr_mj.compensators]\\nleaky = leaky_laws.laws:LeakyIntegrator\\n",
}


def get_requires_for_build_wheel(config_settings=None):
    return []


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    here = Path(__file__).parent
    files = {p.relative_to(here).as_posix(): p.read_text() for p in here.glob("leaky_laws/*.py")}
    name = "leaky_laws-0.1-py3-none-any.whl"
    record = []
    with zipfile.ZipFile(Path(wheel_directory) / name, "w") as whl:
        for path, text in {**files, **META}.items():
            data = text.encode()
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            record.append(f"{path},sha256={digest},{len(data)}")
            whl.writestr(path, data)
        whl.writestr(f"{DIST}/RECORD", "\\n".join([*record, f"{DIST}/RECORD,,"]) + "\\n")
    return name
'''

CLASS = "leaky_laws.laws:LeakyIntegrator"


@pytest.fixture(autouse=True)
def fresh_registry(monkeypatch):
    """Each test registers into an empty registry, as a new process would."""
    monkeypatch.setattr(registry, "_USER", {})
SHORT = {"duration": 6.0}


def _package(folder):
    (folder / "leaky_laws").mkdir(parents=True)
    (folder / "leaky_laws" / "__init__.py").write_text("")
    (folder / "leaky_laws" / "laws.py").write_text(LAW)
    (folder / "pyproject.toml").write_text(PYPROJECT)
    (folder / "wheel_backend.py").write_text(textwrap.dedent(BACKEND))
    return folder


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The plugin package installed by pip into a folder of its own (a site for PYTHONPATH)."""
    root = tmp_path_factory.mktemp("plugin")
    source = _package(root / "src")
    target = root / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
         "--target", str(target), str(source)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (target / "leaky_laws" / "laws.py").is_file()
    return target


def _cli(*args, path, cwd):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(path), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "dawr_mj", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def _run(command, scenario, path, folder):
    """`run` or `compare` into folder/out with `path` on PYTHONPATH."""
    out = str(folder / "out")
    return _cli(command, str(scenario), "--out", out, "--no-rerun", "-q", path=path, cwd=folder)


def _scenario(folder, compensators, expect=None, name="race.yaml"):
    doc = yaml.safe_load((ROOT / "scenarios" / "paper_position.yaml").read_text())
    doc.update(SHORT, compensators=compensators, expect=expect or {})
    path = folder / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _metrics(folder):
    return json.loads((folder / "metrics.json").read_text())["compensators"]


@pytest.mark.slow
def test_an_installed_law_runs_by_name_and_with_leak_zero_is_none_bit_for_bit(site, tmp_path):
    """`leaky` by its entry point; `leaky0` by `class:` with leak 0: x_c+ = x_c + h (e - 0 x_c) is
    none's update exactly, so every metric must equal none's; a plugin whose x_c were ignored
    would give none's numbers for `leaky` too."""
    path = _scenario(tmp_path, ["none", "daw", {"name": "leaky", "leak": 2.0},
                                {"name": "leaky0", "class": CLASS, "leak": 0.0}])
    proc = _run("run", path, site, tmp_path)
    assert proc.returncode == 0, proc.stderr
    metrics = _metrics(tmp_path / "out")
    assert list(metrics) == ["none", "daw", "leaky", "leaky0"]
    assert metrics["leaky0"] == metrics["none"]
    assert metrics["leaky"]["overshoot"] < 0.5 * metrics["none"]["overshoot"]
    assert metrics["leaky"]["peak_abs_xc"] != metrics["none"]["peak_abs_xc"]
    assert metrics["leaky"]["overshoot"] != metrics["daw"]["overshoot"]


@pytest.mark.slow
def test_check_evaluates_a_gate_that_names_the_plugin(site, tmp_path):
    holds = {"leaky": {"overshoot": {"relative_to": "none", "max_ratio": 0.5}}}
    path = _scenario(tmp_path, ["none", {"name": "leaky", "leak": 2.0}], holds)
    proc = _cli("check", str(path), "-q", path=site, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 of 1 expectations hold" in proc.stdout and "leaky" in proc.stdout
    fails = {"leaky": {"overshoot": {"max": 1e-6}}}
    path = _scenario(tmp_path, ["none", {"name": "leaky", "leak": 2.0}], fails, name="fails.yaml")
    proc = _cli("check", str(path), "-q", path=site, cwd=tmp_path)
    assert proc.returncode == 1 and "FAIL" in proc.stdout, proc.stdout + proc.stderr


@pytest.mark.slow
def test_compare_runs_the_built_ins_and_the_scenarios_own_law(site, tmp_path):
    path = _scenario(tmp_path, ["none", {"name": "leaky", "leak": 2.0}])
    proc = _run("compare", path, site, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert list(_metrics(tmp_path / "out")) == [*COMPENSATORS, "leaky"]


def test_models_lists_the_installed_law(site, tmp_path):
    proc = _cli("models", path=site, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"  leaky = {CLASS}  (entry point group dawr_mj.compensators)" in proc.stdout


@pytest.mark.slow
def test_a_class_path_works_without_installing(tmp_path):
    source = _package(tmp_path / "src")
    path = _scenario(tmp_path, ["none", {"name": "leaky", "class": CLASS, "leak": 0.0}])
    proc = _run("run", path, source, tmp_path)
    assert proc.returncode == 0, proc.stderr
    metrics = _metrics(tmp_path / "out")
    assert metrics["leaky"] == metrics["none"]


ALLOWED = "MODULE:ATTRIBUTE naming a Compensator subclass, the module dotted and importable from sys.path"


@pytest.mark.parametrize(("entry", "message"), [
    ({"name": "mine", "class": "leaky_laws/laws.py:LeakyIntegrator"},
     "field 'compensators.1.class': got 'leaky_laws/laws.py:LeakyIntegrator'; not MODULE:ATTRIBUTE "
     f"(a file path is not accepted); {ALLOWED}"),
    ({"name": "mine", "class": "leaky_laws.nowhere:LeakyIntegrator"},
     "field 'compensators.1.class': got 'leaky_laws.nowhere:LeakyIntegrator'; module 'leaky_laws.nowhere' "
     f"does not import (No module named 'leaky_laws.nowhere'); {ALLOWED}"),
    ({"name": "mine", "class": "leaky_laws.laws:Leaky"},
     f"field 'compensators.1.class': got 'leaky_laws.laws:Leaky'; module 'leaky_laws.laws' has no attribute "
     f"'Leaky'; {ALLOWED}"),
    ({"name": "mine", "class": "leaky_laws.laws:NOT_A_LAW"},
     "field 'compensators.1.class': got 'leaky_laws.laws:NOT_A_LAW'; the attribute NOT_A_LAW is int 3, "
     "not a Compensator "
     f"subclass; {ALLOWED}"),
    ({"name": "daw", "class": CLASS},
     f"field 'compensators.1.class': got '{CLASS}'; the name 'daw' is taken by a built-in "
     f"({', '.join(COMPENSATORS)}, unsaturated); give your law another name"),
    ({"name": "mine", "class": CLASS, "leak": -1.0},
     f"field 'compensators.1': got {{'name': 'mine', 'class': '{CLASS}', 'leak': -1.0}}; leak must be finite "
     "and >= 0 [1/s], got [-1.0]"),
    ({"name": "mine", "class": CLASS, "gain": 2.0},
     f"field 'compensators.1': got {{'name': 'mine', 'class': '{CLASS}', 'gain': 2.0}}; "
     "LeakyIntegrator.__init__() got an unexpected keyword argument 'gain'"),
])
def test_a_bad_class_entry_is_one_problem_naming_the_field(site, monkeypatch, entry, message):
    monkeypatch.syspath_prepend(str(site))
    doc = _doc(["none", entry])
    with pytest.raises(ScenarioError) as info:  # the path at load time, the parameters at build time
        make_compensator(build(validate_scenario(doc, file="s.yaml")), "mine", 1)
    assert str(info.value) == f"s.yaml: {message}"


@pytest.mark.slow
@pytest.mark.parametrize("entry", [{"name": "mine", "class": "leaky_laws.laws:Leaky"},
                                   {"name": "mine", "class": CLASS, "leak": -1.0}])
def test_the_cli_answers_a_bad_class_entry_with_one_line_and_exit_2(site, tmp_path, entry):
    """Refused at load time (the path) and at build time (the law's own `from_params`)."""
    path = _scenario(tmp_path, ["none", entry])
    proc = _run("run", path, site, tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"error: {path}: field 'compensators.1")
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_sweep_imports_the_law_in_its_workers(site, tmp_path):
    base = _scenario(tmp_path, ["none"])
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({
        "scenario": base.name,
        "compensators": ["none", {"name": "leaky", "leak": 2.0},
                         {"name": "leaky0", "class": CLASS, "leak": 0.0}],
        "grid": {"disturbances.0.value": [98.0, 80.0]},
    }, sort_keys=False))
    proc = _cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "2", "--executor", "local",
                path=site, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    by = {(r["disturbances.0.value"], r["compensator"]): r for r in rows}
    assert {r["status"] for r in rows} == {"ok"}
    for value in (98.0, 80.0):
        none, leaky, leaky0 = (by[value, name] for name in ("none", "leaky", "leaky0"))
        assert leaky0["overshoot"] == none["overshoot"] and leaky0["J"] == none["J"]
        assert leaky["overshoot"] < none["overshoot"]


# ---------------------------------------------------------------------------------------------
# register_compensator


class Halved(NoCompensator):
    def advance(self, s):
        return s.x_c + 0.5 * s.h * s.e


def _doc(compensators):
    doc = yaml.safe_load((ROOT / "scenarios" / "paper_position.yaml").read_text())
    doc.update(compensators=compensators, expect={})
    return doc


def test_a_registered_law_is_named_like_a_built_in():
    assert dawr_mj.register_compensator("halved_reg", Halved) is Halved
    assert dawr_mj.register_compensator("halved_reg", Halved) is Halved  # again: the same class
    scenario = validate_scenario(_doc(["none", "halved_reg"]))
    assert scenario.compensator_names == ["none", "halved_reg"]


class DawRunningNone(dawr_mj.DynamicAntiWindup):
    """DAW's class with the plain integrator as its `advance`, and no `advance_in_place` of its own."""

    def advance(self, s):
        return s.x_c + s.h * s.e


def test_a_subclass_that_redefines_advance_runs_its_own_advance():
    """none and daw have fast in-place steps; a subclass redefining only `advance` must not run them."""
    register_compensator("halved_reg", Halved)
    register_compensator("daw_running_none", DawRunningNone)
    doc = _doc(["none", "halved_reg", "daw_running_none"])
    doc["duration"] = 5.0
    traces = dawr_mj.simulate(build(validate_scenario(doc))).traces
    assert not np.array_equal(traces["halved_reg"].x_c, traces["none"].x_c)  # not none's x_c += h e
    for field in ("x_c", "q", "u"):
        assert np.array_equal(getattr(traces["daw_running_none"], field), getattr(traces["none"], field))


@pytest.mark.parametrize(("name", "cls", "message"), [
    ("none", Halved, "the name 'none' is taken by a built-in"),
    ("unsaturated", Halved, "the name 'unsaturated' is taken by a built-in"),
    ("2fast", Halved, "a law's name is a letter then letters, digits or '_', got '2fast'"),
    ("plain", int, "builtins.int is not a subclass of dawr_mj.Compensator"),
    ("abstract", dawr_mj.Compensator, "dawr_mj.compensators.base.Compensator is abstract: it does not "
     "implement advance"),
    ("halved_reg", NoCompensator,
     f"the name 'halved_reg' is already registered for {Halved.__module__}.Halved"),
])
def test_register_refuses_with_the_reason(name, cls, message):
    register_compensator("halved_reg", Halved)
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(").replace(")", r"\)")):
        register_compensator(name, cls)


def test_an_unknown_name_lists_the_registered_ones():
    register_compensator("halved_reg", Halved)
    with pytest.raises(ScenarioError) as info:
        validate_scenario(_doc(["none", "halved_rge"]), file="s.yaml")
    assert str(info.value) == (
        f"s.yaml: field 'compensators.1': got 'halved_rge'; a compensator name, one of: "
        f"{', '.join(COMPENSATORS)}, halved_reg{_installed()} (did you mean 'halved_reg'?), or a "
        "mapping {name: NAME, class: MODULE:ATTRIBUTE} for a law of your own"
    )


def _installed():
    from dawr_mj.compensators.registry import installed_laws

    names = [n for n in installed_laws() if n != "halved_reg"]
    return "".join(f", {n}" for n in names)


@pytest.mark.slow
def test_the_example_races_its_law_against_daw():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "race_a_law.py")], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = {line.split()[0]: line.split()[1:] for line in proc.stdout.splitlines()[1:]}
    assert list(lines) == ["none", "daw", "leaky"]
    overshoot = {law: float(values[0]) for law, values in lines.items()}
    assert overshoot["daw"] < overshoot["leaky"] < overshoot["none"]
