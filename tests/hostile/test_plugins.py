"""Broken plugin laws through the real CLI: a `class:` module or an installed entry point whose own
code raises (RuntimeError, SyntaxError, a raising module `__getattr__`, SystemExit at import or in
`__init__`) is one error line naming the law, its module and the exception, exit 2, no traceback
and nothing written, never the plugin's own exit code; an installed one that nothing names is left
out of `models` and `suite` with one warning line, and the command goes on.

Every failure kind is checked through the Python API in tests/compensators/test_registry_failures.py;
here a few, each a `dawr-mj` process of a few seconds.
"""

import pytest
import yaml

from tests.compensators.test_registry_failures import expected, install, module_of, write_plugins
from tests.conftest import SCENARIOS, run_cli

HOLDS = {"none": {"overshoot": {"max": 1.0}}}
"""An expect: block, so that `check` has something to check."""


def _scenario(folder, compensators):
    doc = yaml.safe_load((SCENARIOS / "paper_position.yaml").read_text())
    doc.update(duration=2.0, compensators=compensators, expect=HOLDS)
    doc["disturbances"][0]["end"] = 1.5
    path = folder / "plugin.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _one_error(proc) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith("error: "), proc.stderr
    return proc.stderr.strip()


def _command(command: str, scenario, out) -> list[str]:
    if command == "run":
        return ["run", str(scenario), "--out", str(out), "--no-rerun", "-q"]
    return ["check", str(scenario), "-q"]


@pytest.mark.slow
@pytest.mark.parametrize(("command", "kind"), [
    ("run", "runtime_error"), ("run", "exit_7"), ("run", "exit_in_init"),
    ("check", "syntax_error"), ("check", "exit_0"), ("check", "module_getattr"),
])
def test_a_class_whose_code_fails_is_one_line_and_exit_2(tmp_path, command, kind):
    plugins = write_plugins(tmp_path / "plugins", [kind])
    scenario = _scenario(tmp_path, ["none", {"name": "mine", "class": f"{module_of(kind)}:Law"}])
    out = tmp_path / "out"
    proc = run_cli(*_command(command, scenario, out), cwd=tmp_path, pythonpath=(plugins,))
    line = _one_error(proc)
    assert line.startswith(f"error: {scenario}: field 'compensators.1")
    assert line.endswith(expected("mine", kind)), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plugin.yaml", "plugins"]  # no run folder


@pytest.fixture
def site(tmp_path):
    """An installed distribution with two laws: `broken` (SystemExit(7) at import) and `good`."""
    folder = write_plugins(tmp_path / "site", ["exit_7"], good=True)
    return install(folder, {"broken": f"{module_of('exit_7')}:Law", "good": "plug_good:Law"})


WARNING = f"warning: entry point broken = plug_exit_7:Law (group dawr_mj.compensators) is left out: " \
          f"{expected('broken', 'exit_7')}"


@pytest.mark.slow
def test_a_scenario_naming_a_broken_installed_law_is_one_line_and_exit_2(site, tmp_path):
    scenario = _scenario(tmp_path, ["none", "broken"])
    proc = run_cli(*_command("run", scenario, tmp_path / "out"), cwd=tmp_path, pythonpath=(site,))
    line = _one_error(proc)
    assert line.startswith(f"error: {scenario}: field 'compensators.1': got ")
    assert line.endswith(expected("broken", "exit_7")), line
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_models_leaves_a_broken_installed_law_out_with_one_warning(site, tmp_path):
    proc = run_cli("models", cwd=tmp_path, pythonpath=(site,))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == WARNING + "\n"
    assert "  good = plug_good:Law  (entry point group dawr_mj.compensators)" in proc.stdout
    assert "broken" not in proc.stdout


@pytest.mark.slow
def test_the_suite_runs_every_law_but_a_broken_installed_one_and_warns_once(site, tmp_path):
    out = tmp_path / "out"
    proc = run_cli("suite", "--short", "--scenarios", "two_link_step", "--out", str(out), "-q",
                   cwd=tmp_path, pythonpath=(site,))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == WARNING + "\n"
    league = (out / "league.csv").read_text()
    assert "\ngood," in league and "broken" not in league
