"""Progress on the terminal: the loop's seam, and the real commands with stderr on a pseudo-terminal
(as in an interactive shell) against the same commands with stderr on a pipe (as in CI)."""

import json

import numpy as np
import pytest
import yaml

from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate
from dawr_mj.compensators import COMPENSATORS
from dawr_mj.sim.loop import PROGRESS_UPDATES
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import SCENARIOS, SHORT, paper_document, run_cli, run_cli_on_terminal, screen_lines

BAR_MARKS = ("\r", "█", " s sim ")


class Recorder:
    """A `Progress` that keeps what it was told."""

    def __init__(self):
        self.times, self.stages = [], []

    def simulated(self, t):
        self.times.append(t)

    def stage(self, text):
        self.stages.append(text)


def _short_scenario(**changes):
    doc = paper_document()
    doc.update(duration=2.0, **changes)
    doc["disturbances"][0]["end"] = 1.5
    return validate_scenario(doc, file="short.yaml")


def test_the_loop_tells_the_simulated_time_and_runs_the_same_without_it():
    exp = build(_short_scenario())
    recorder = Recorder()
    told = simulate(exp, progress=recorder)
    alone = simulate(exp)
    for a, b in zip([*told.traces.values(), told.twin], [*alone.traces.values(), alone.twin], strict=True):
        for field in ("q", "qd", "x_c", "x_aw", "u", "sat_u"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
    n, h = exp.steps, exp.timestep
    every = n // PROGRESS_UPDATES
    assert recorder.times == [k * every * h for k in range(1, n // every)] + [n * h]
    assert recorder.times[-1] == pytest.approx(2.0) and recorder.stages == []


def test_the_last_time_told_is_where_a_batch_that_ended_early_stopped():
    # kd h = 3 (tests/sim/test_faults.py): DAW's state and the twin's torque blow up; no other row runs
    gains = {"level": "acceleration", "kp": 2.0e5, "kd": 3.0e3, "ki": 1.0e3}
    exp = build(_short_scenario(controller={"output": "position", "gains": gains}, compensators=["daw"]))
    recorder = Recorder()
    result = simulate(exp, progress=recorder)
    assert result.traces["daw"].status == result.twin.status == "diverged"
    longest = max(result.traces["daw"].t.size, result.twin.t.size) * exp.timestep
    assert longest <= recorder.times[-1] <= longest + exp.timestep < 2.0
    assert recorder.times == sorted(recorder.times)


def test_run_experiment_names_the_stage_after_the_simulation():
    from dawr_mj.runners.run import run_scenario

    recorder = Recorder()
    run_scenario(_short_scenario(), progress=recorder)
    assert recorder.stages == ["build", "metrics"] and recorder.times[-1] == pytest.approx(2.0)


@pytest.fixture(scope="module")
def runs(cli_run, tmp_path_factory):
    """The same short run with stderr on a pipe (`cli_run`'s, shared), on a terminal, and on a
    terminal with --quiet: their folders by name, and the three processes."""
    base = tmp_path_factory.mktemp("progress")
    scenario = str(SCENARIOS / "paper_position.yaml")
    piped_folder, piped = cli_run("run", scenario, "--no-rerun", *SHORT)
    shown = run_cli_on_terminal("run", scenario, "--out", str(base / "shown"), "--no-rerun", *SHORT)
    quiet = run_cli_on_terminal("run", scenario, "--out", str(base / "quiet"), "--no-rerun", "-q", *SHORT)
    return {"piped": piped_folder, "shown": base / "shown", "quiet": base / "quiet"}, piped, shown, quiet


@pytest.mark.slow
def test_a_run_on_a_terminal_shows_the_simulated_time_then_each_stage(runs):
    _, _, shown, _ = runs
    assert shown.returncode == 0, shown.stderr
    lines = [line for line in screen_lines(shown.stderr) if line]
    bar = [line for line in lines if " s sim " in line]
    assert len(bar) == 1 and bar[0].startswith("paper_position  2.0/2.0 s sim |█"), lines
    stages = [line.split(" ... ")[0] for line in lines if " ... " in line]
    assert stages == ["paper_position: build", "paper_position: metrics", "paper_position: traces.parquet",
                      "paper_position: figures (3 PNG)", "paper_position: report.html"]
    assert all(line.endswith(" s") for line in lines if " ... " in line)  # each stage's wall time
    assert lines.index(bar[0]) == 1  # between the build and the metrics


@pytest.mark.slow
def test_progress_changes_neither_stdout_nor_a_byte_of_the_results(runs):
    base, piped, shown, _ = runs
    assert piped.returncode == 0, piped.stderr
    assert piped.stderr == ""  # not a terminal: no progress at all
    assert not any(mark in piped.stdout for mark in BAR_MARKS)
    assert shown.stdout == piped.stdout.replace(str(base["piped"]), str(base["shown"]))
    names = sorted(p.name for p in base["piped"].iterdir())
    assert names == sorted(p.name for p in base["shown"].iterdir())
    for name in ("metrics.json", "overlay.png", "none.png", "daw.png"):
        assert (base["piped"] / name).read_bytes() == (base["shown"] / name).read_bytes(), name


@pytest.mark.slow
def test_quiet_silences_the_progress_on_a_terminal(runs):
    base, piped, _, quiet = runs
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stderr == ""
    assert quiet.stdout == piped.stdout.replace(str(base["piped"]), str(base["quiet"]))


@pytest.mark.slow
def test_compare_shows_its_progress_too(tmp_path):
    proc = run_cli_on_terminal("compare", str(SCENARIOS / "paper_position.yaml"), "--out", str(tmp_path),
                               "--no-rerun", *SHORT)
    assert proc.returncode == 0, proc.stderr
    lines = screen_lines(proc.stderr)
    assert any(line.startswith("paper_position  2.0/2.0 s sim |") for line in lines), lines
    figures = len(COMPENSATORS) + 1  # one per built-in law and the overlay
    assert any(line.startswith(f"paper_position: figures ({figures} PNG) ... ") for line in lines), lines


@pytest.fixture
def check_folder(tmp_path):
    """Two scenarios with gates (a, b), one without (c), and a sweep spec (not a scenario)."""
    def scenario(name, expect):
        doc = paper_document()
        doc.update(name=name, duration=2.0)
        doc["disturbances"][0]["end"] = 1.5
        doc.pop("expect")
        if expect:
            doc["expect"] = {"daw": {"J": {"max": 1.0}}}
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")

    scenario("a", True)
    scenario("b", True)
    scenario("c", False)
    spec = {"name": "s", "scenario": "a.yaml", "grid": {"duration": [2.0]}}
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(spec), encoding="utf-8")
    return tmp_path


@pytest.mark.slow
def test_check_numbers_the_scenarios_and_says_which_it_did_not_check(check_folder):
    shown = run_cli_on_terminal("check", str(check_folder))
    assert shown.returncode == 0, shown.stdout + shown.stderr
    lines = screen_lines(shown.stderr)
    assert [line for line in lines if " of 2: " in line] == ["1 of 2: a", "2 of 2: b"]
    assert any(line.startswith("b  2.0/2.0 s sim |") for line in lines), lines
    out = shown.stdout.splitlines()
    assert out[0] == f"c ({check_folder / 'c.yaml'}): no expect: block, not checked"
    assert "spec" not in shown.stdout  # a sweep spec is not a scenario
    assert out[-1] == "2 of 2 expectations hold"
    piped = run_cli("check", str(check_folder))
    assert piped.returncode == 0 and piped.stderr == "" and piped.stdout == shown.stdout
    quiet = run_cli_on_terminal("check", "--quiet", str(check_folder))
    assert quiet.stderr == "" and quiet.stdout == shown.stdout


@pytest.mark.slow
def test_bench_shows_its_stages_on_a_terminal_and_keeps_its_json_clean():
    args = ("bench", "--json", "--quick", "--steps", "20", "--repeats", "1", "--batch", "3")
    shown = run_cli_on_terminal(*args)
    assert shown.returncode == 0, shown.stderr
    stages = [line.split(" ... ")[0] for line in screen_lines(shown.stderr) if " ... " in line]
    assert stages == [
        "bench: workload joint (bench_panda.yaml, 1 rounds of 20 steps)",
        "bench: workload wall_force (paper_force.yaml, 1 rounds of 20 steps)",
        "bench: workload task_force (panda_force_wall.yaml, 1 rounds of 20 steps)",
    ]
    assert json.loads(shown.stdout)["steps"] == 20
    assert run_cli(*args).stderr == ""
