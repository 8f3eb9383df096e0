"""The real `dawr-mj` command in a subprocess."""

import json

import pytest

from tests.conftest import SCENARIOS, paper_document, run_cli


@pytest.mark.slow
def test_run_prints_a_table_and_writes_metrics(cli_run):
    out, proc = cli_run("run", str(SCENARIOS / "paper_position.yaml"), "--no-rerun")  # shared: test_overlay
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()  # the headline: a line per law, the definitions' pointer
    assert [line.split()[0] for line in lines if line.startswith(("none ", "daw "))] == ["none", "daw"]
    assert "definitions: dawr-mj metrics; every metric of every output: --wide" in lines
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["scenario"] == "paper_position"
    for comp in ("none", "daw"):
        for metric in ("overshoot", "peak_abs_xc", "iae", "settling_time", "saturated_fraction", "J"):
            assert metric in doc["compensators"][comp]
    assert doc["compensators"]["daw"]["overshoot"] < doc["compensators"]["none"]["overshoot"]


def _bad(tmp_path, write_scenario, mutate):
    doc = paper_document()
    mutate(doc)
    path = write_scenario(doc)
    out = tmp_path / "out"
    proc = run_cli("run", str(path), "--out", str(out), "--no-rerun")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert not out.exists()  # nothing half-written
    return proc.stderr


def test_unknown_key_exits_2_naming_the_field(tmp_path, write_scenario):
    err = _bad(tmp_path, write_scenario, lambda d: d["plant"].update(timestepp=1))
    assert "plant.timestepp" in err and "scenario.yaml" in err


def test_wrong_type_exits_2(tmp_path, write_scenario):
    err = _bad(tmp_path, write_scenario, lambda d: d.update(duration="long"))
    assert "field 'duration'" in err and "'long'" in err


@pytest.mark.slow
def test_non_hurwitz_gains_exit_2(tmp_path, write_scenario):
    err = _bad(tmp_path, write_scenario,
               lambda d: d["controller"].update(gains={"level": "acceleration", "kp": 1, "kd": 1, "ki": 9}))
    assert "controller.gains" in err and "Assumption 2" in err


@pytest.mark.parametrize(("args", "message"), [
    (["run", "scenarios/paper_postion.yaml"],
     "scenarios/paper_postion.yaml: no such scenario file (did you mean 'scenarios/paper_position.yaml'?)"),
    (["compare", "scenarios/paper_force"],
     "scenarios/paper_force: no such scenario file (did you mean 'scenarios/paper_force.yaml'?)"),
    (["run", "scenarios/nope.yaml"], "scenarios/nope.yaml: no such scenario file"),  # nothing close
    (["run", "nowhere/paper_position.yaml"], "nowhere/paper_position.yaml: no such scenario file"),
    (["check", "scenarios/paper_position.yaml", "scenarioss"],
     "scenarioss: no such scenario file or folder (did you mean 'scenarios'?)"),
    (["sweep", "scenarios/sweeps/uncertainty_postion.yaml"],
     "scenarios/sweeps/uncertainty_postion.yaml: no such sweep spec file "
     "(did you mean 'scenarios/sweeps/uncertainty_position.yaml'?)"),
    (["study", "scenarios/sweeps/robustness_position_nois.yaml", "--figure", "x.png"],
     "scenarios/sweeps/robustness_position_nois.yaml: no such sweep spec file "
     "(did you mean 'scenarios/sweeps/robustness_position_noise.yaml'?)"),
    (["run", "scenarios/sweeps"], "scenarios/sweeps: a folder, not a scenario file"),
])
def test_a_missing_file_is_one_line_with_the_closest_name_and_exit_2(args, message):
    proc = run_cli(*args)
    assert (proc.returncode, proc.stdout, proc.stderr) == (2, "", f"error: {message}\n")


def test_a_sweep_spec_naming_a_missing_scenario_blames_its_scenario_field(tmp_path):
    (tmp_path / "paper_position.yaml").write_text((SCENARIOS / "paper_position.yaml").read_text())
    (tmp_path / "sweeps").mkdir()
    spec = tmp_path / "sweeps" / "s.yaml"
    spec.write_text("scenario: ../paper_postion.yaml\ngrid: {duration: [1.0, 2.0]}\n")
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "out"))
    assert (proc.returncode, proc.stdout) == (2, "")
    assert proc.stderr == (
        f"error: {spec}: field 'scenario': got '../paper_postion.yaml'; no such scenario file: "
        f"{tmp_path / 'paper_postion.yaml'} (did you mean '../paper_position.yaml'?)\n"
    )
    assert not (tmp_path / "out").exists()


def test_bad_set_override_exits_2():
    proc = run_cli("run", "scenarios/paper_position.yaml", "--set", "plant.timestep=-1", "--no-rerun")
    assert proc.returncode == 2 and "plant.timestep" in proc.stderr and "Traceback" not in proc.stderr


def test_an_interrupted_run_exits_130_without_a_traceback(tmp_path, monkeypatch, capsys):
    """Ctrl-C during the simulation: a short message, no traceback, nothing written."""
    from dawr_mj.runners import run
    from dawr_mj.runners.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_experiment", interrupted)  # the simulation, after the build
    out = tmp_path / "out"
    assert main(["run", "scenarios/paper_position.yaml", "--out", str(out)]) == 130
    assert capsys.readouterr().err == "interrupted\n"
    assert not out.exists()
