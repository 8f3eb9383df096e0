"""`dawr-mj study`: one-axis sweeps run (or resumed) and drawn side by side, through the real CLI."""

import numpy as np
import pyarrow.parquet as pq
import pytest
from PIL import Image

from tests.conftest import run_cli
from tests.runners.sweep.test_runner import write_spec


def _spec(folder, name: str, grid: dict, plot: dict):
    return write_spec(folder, {"name": name, "compensators": ["none", "daw"], "grid": grid, "plot": plot},
                      name=f"{name}.yaml")


@pytest.mark.slow
def test_a_study_runs_each_sweep_and_draws_them_side_by_side(tmp_path):
    noise = _spec(tmp_path, "noise", {"sensing.position_noise": [1.0e-5, 1.0e-4]},
                  {"x": "sensing.position_noise", "x_scale": "log", "y_scale": "log",
                   "metrics": ["overshoot", "J"]})
    delay = _spec(tmp_path, "delay", {"sensing.delay": [0, 2]},
                  {"x": "sensing.delay", "metrics": ["overshoot", "J"]})
    figure = tmp_path / "study.png"
    args = ("study", str(noise), str(delay), "--figure", str(figure), "--root", str(tmp_path / "runs"),
            "--workers", "1")
    done = run_cli(*args)
    assert done.returncode == 0, done.stderr
    assert "%|" not in done.stderr  # stderr is a pipe: no bar of runs (`sim.progress.shows_progress`)
    assert f"wrote {figure}" in done.stdout
    axes = (("noise", "sensing.position_noise", [1.0e-5, 1.0e-4]), ("delay", "sensing.delay", [0, 2]))
    for name, key, values in axes:
        table = pq.read_table(tmp_path / "runs" / name / "results.parquet").to_pylist()
        assert sorted({row[key] for row in table}) == values
        assert {row["compensator"] for row in table} == {"none", "daw", "unsaturated"}
    pixels = np.asarray(Image.open(figure).convert("L"))
    assert pixels.shape[1] > pixels.shape[0] * 0.8 and pixels.std() > 10  # two columns, not blank
    again = run_cli(*args)  # the sweeps are resumed: nothing runs twice
    assert again.returncode == 0 and again.stdout.count("(2 already done, 0 run") == 2, again.stdout


@pytest.mark.slow
def test_a_study_refuses_a_sweep_without_one_axis_and_a_plot(tmp_path):
    two_axes = _spec(tmp_path, "two", {"sensing.delay": [0, 1], "sensing.position_noise": [0.0, 1.0e-5]},
                     {"x": "sensing.delay"})
    done = run_cli("study", str(two_axes), "--figure", str(tmp_path / "s.png"), "--root", str(tmp_path))
    assert done.returncode == 2
    assert "a study's sweeps have one axis and a plot: block each" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "s.png").exists()
