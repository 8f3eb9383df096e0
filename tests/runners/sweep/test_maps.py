"""`plot: {kind: map}`: one law over two grid axes, a column per facet value, ratios to another law,
condition (11) marked; its spec refused with one line when it cannot be drawn."""

import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from PIL import Image

from dawr_mj.runners.sweep.maps import RATIO_FLOOR, _Grid
from dawr_mj.runners.sweep.runner import run_sweep
from dawr_mj.runners.sweep.spec import load_sweep
from tests.conftest import run_cli
from tests.runners.sweep.test_runner import write_spec

GRID = {"plant.friction.coulomb": [0.0, 30.0], "robot.effort_limit": [100.0, 120.0],
        "model.mass_scale": [1.0, 1.5]}
MAP = {"kind": "map", "x": "plant.friction.coulomb", "y": "robot.effort_limit",
       "facet": "model.mass_scale", "metrics": ["overshoot/none", "tracking_deviation"]}
GAINS = {"level": "acceleration", "kp": 149.925, "kd": 74.9625, "ki": 599.7}  # K / 6.67 kg: mass-free


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    folder = tmp_path_factory.mktemp("map")
    spec = load_sweep(write_spec(folder, {"compensators": ["none", "daw"], "grid": GRID, "plot": MAP,
                                          "set": {"duration": 5.0, "controller.gains": GAINS}}))
    report = run_sweep(spec, out=folder / "out", workers=1, progress=False)
    return spec, report


def test_the_map_draws_each_points_ratio_and_marks_condition_11(mapped):
    spec, report = mapped
    table = pq.read_table(report.out / "results.parquet")
    rows = table.to_pylist()
    grid = _Grid(table, spec.plot)
    assert grid.xs == [0.0, 30.0] and grid.ys == [100.0, 120.0] and grid.facets == [1.0, 1.5]
    ratios = grid.cells("overshoot", "none")
    base = max(r["overshoot"] for r in rows if r["compensator"] == "none")
    for k, facet in enumerate(grid.facets):
        condition = grid.condition(facet)
        for i, limit in enumerate(grid.ys):
            for j, coulomb in enumerate(grid.xs):
                at = {r["compensator"]: r for r in rows
                      if (r["plant.friction.coulomb"], r["robot.effort_limit"], r["model.mass_scale"])
                      == (coulomb, limit, facet)}
                # 98 N + f_c against the limit (the slider has no gravity)
                assert condition[i, j] == float(98.0 + coulomb > limit) == float(at["daw"]["condition_11"])
                none, daw = at["none"]["overshoot"], at["daw"]["overshoot"]
                if none >= RATIO_FLOOR * base:
                    assert ratios[k][i, j] == pytest.approx(daw / none)
                else:
                    assert math.isnan(ratios[k][i, j])
    # under condition (11) DAW's overshoot is a fraction of none's; without it nothing saturates long
    held = np.concatenate([r[grid.condition(f) == 1.0] for r, f in zip(ratios, grid.facets, strict=True)])
    assert held.size == 4 and np.all(held < 0.5)  # f_c = 30 N at both limits, both masses
    pixels = np.asarray(Image.open(report.figure).convert("L"))
    assert report.figure.name == "summary.png" and pixels.std() > 10
    assert pixels.shape[1] > pixels.shape[0]  # two facet columns side by side, two metric rows


@pytest.mark.parametrize(("plot", "field", "words"), [
    ({**MAP, "facet_values": [2.0]}, "plot.facet_values", "values of model.mass_scale"),
    ({**MAP, "facet": "plant.friction.coulomb"}, "plot", "three different axes"),
    ({**MAP, "y": "duration"}, "plot.y", "one of the numeric grid axes"),
    ({**MAP, "metrics": ["overshoot/clamp"]}, "plot.metrics", "one of the spec's compensators"),
    ({**MAP, "compensator": "mraw"}, "plot.compensator", "one of the spec's compensators"),
    ({**MAP, "metrics": ["overshot/none"]}, "plot.metrics", "unknown metric 'overshot/none'"),
    ({**MAP, "facet": None, "facet_values": [1.0]}, "plot.facet_values", "a facet axis to take them from"),
])
def test_a_map_that_cannot_be_drawn_is_refused_in_one_line(tmp_path, plot, field, words):
    spec = write_spec(tmp_path, {"compensators": ["none", "daw"], "grid": GRID, "plot": plot})
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = [line for line in proc.stderr.splitlines() if line.startswith("error")]
    assert f"field '{field}'" in line and words in line, line
    assert not (tmp_path / "out").exists()


def test_more_facets_than_a_figure_holds_need_facet_values(tmp_path):
    grid = {**GRID, "model.mass_scale": [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]}
    spec = write_spec(tmp_path, {"compensators": ["none", "daw"], "grid": grid, "plot": MAP})
    proc = run_cli("sweep", str(spec), "--dry-run")
    assert proc.returncode == 2
    assert "at most 6 values of model.mass_scale (it has 7): list them" in proc.stderr
