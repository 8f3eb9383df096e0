"""Sweeps on this machine: spec validation, points, failing points, determinism, kill and resume."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import yaml

from dawr_mj.analysis.metrics import METRICS
from dawr_mj.artifacts import parquet_bytes
from dawr_mj.errors import ScenarioError
from dawr_mj.runners.sweep.runner import run_sweep
from dawr_mj.runners.sweep.spec import load_sweep, point_id, prepare_job
from dawr_mj.runners.sweep.table import metric_columns
from tests.conftest import ROOT, SCENARIOS, run_cli

BASE = str(SCENARIOS / "paper_position.yaml")
SHORT = {"duration": 5.0}  # the release is at 4 s: 1 s of overshoot is enough, and runs stay short


def write_spec(folder, body: dict, name: str = "spec.yaml"):
    path = folder / name
    doc = {"scenario": BASE, "set": dict(SHORT), **body}
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def problems_of(path):
    with pytest.raises(ScenarioError) as info:
        load_sweep(path)
    return info.value.problems


# ---------------------------------------------------------------------------------------------
# Points


def test_grid_is_a_product_in_file_order_and_random_samples_are_seeded(tmp_path):
    spec = load_sweep(write_spec(tmp_path, {
        "grid": {"plant.friction.coulomb": [10.0, 20.0],
                 "disturbances.0.value": {"start": 80, "stop": 98, "num": 3}},
        "random": {"seed": 3, "n": 2, "uniform": {"plant.friction.viscous": [40.0, 50.0]}},
    }))
    points = spec.points()
    assert len(points) == spec.count() == 2 * 3 * 2
    keys = [[k for k, _ in p.overrides] for p in points]
    assert keys == [["plant.friction.coulomb", "disturbances.0.value", "plant.friction.viscous"]] * 12
    coulomb = [p.overrides[0][1] for p in points]
    assert coulomb == [10.0] * 6 + [20.0] * 6  # the first key varies slowest
    assert [p.overrides[1][1] for p in points[:6]] == [80.0, 80.0, 89.0, 89.0, 98.0, 98.0]
    draws = [p.overrides[2][1] for p in points[:2]]
    expected = 40.0 + 10.0 * np.random.Generator(np.random.PCG64(3)).random((2, 1))[:, 0]
    assert draws == expected.tolist()
    assert [p.overrides[2][1] for p in points[2:4]] == draws  # the same samples at every grid point
    assert len({p.id for p in points}) == 12
    assert spec.points() == points  # deterministic


def test_ids_hash_the_values_not_the_position(tmp_path):
    small = load_sweep(write_spec(tmp_path, {"grid": {"plant.friction.coulomb": [20.0, 30.0]}}, "a.yaml"))
    grown = load_sweep(write_spec(tmp_path, {"grid": {"plant.friction.coulomb": [10.0, 20.0, 30.0]}},
                                  "b.yaml"))
    assert [p.id for p in small.points()] == [p.id for p in grown.points()][1:]
    assert point_id([("a", 1.0), ("b", 2.0)]) == point_id([("b", 2.0), ("a", 1.0)])
    assert point_id([("a", 1.0)]) != point_id([("a", 1.0000000000000002)])


def test_override_values_reach_the_scenario_exactly(tmp_path):
    random = {"seed": 1, "n": 1, "uniform": {"plant.friction.coulomb": [0, 1]}}
    spec = load_sweep(write_spec(tmp_path, {"random": random}))
    job = prepare_job(spec)
    (point,) = spec.points()
    assert job.scenario(point).plant.friction.coulomb == point.overrides[0][1]  # every digit survives


# ---------------------------------------------------------------------------------------------
# Spec errors: file, field, value, what is allowed


def test_unknown_axis_key_is_caught_before_any_run_with_a_suggestion(tmp_path):
    (p,) = problems_of(write_spec(tmp_path, {"grid": {"plant.friction.colomb": [1.0]}}))
    assert p.file.endswith("spec.yaml") and p.field == "grid.plant.friction.colomb" and p.value == "colomb"
    assert "did you mean 'coulomb'" in p.allowed and "viscous" in p.allowed


def test_bad_linspace_names_its_field(tmp_path):
    (p,) = problems_of(write_spec(tmp_path, {"grid": {"duration": {"start": 1, "stop": 2, "num": 0}}}))
    assert p.field == "grid.duration.num" and p.value == 0 and "greater than or equal to 1" in p.allowed
    (p,) = problems_of(write_spec(tmp_path, {"grid": {"duration": 3.0}}))
    assert p.field == "grid.duration" and "linspace" in p.allowed


@pytest.mark.parametrize(("body", "field", "words"), [
    ({"random": {"seed": 1, "n": 2, "uniform": {"reference.step": [6.0, 5.0]}}},
     "random.uniform", "low < high"),
    ({"grid": {"reference.step": [5.0, 5.0]}}, "grid", "once"),
    ({"grid": {"duration": [6.0]}}, "grid.duration", "also under 'set'"),
    ({"grid": {"reference.step": [5.0]}, "plot": {"x": "plant.timestep"}},
     "plot.x", "one of the axes: reference.step"),
    ({"grid": {"reference.step": [5.0]}, "plot": {"x": "reference.step", "metrics": ["overshot"]}},
     "plot.metrics", "overshoot"),
    ({"grid": {"plant.friction.law": ["eq4", "none"]}, "plot": {"x": "plant.friction.law"}},
     "plot.x", "all numbers"),
    ({"grid": {"reference.step": [5.0]}, "plot": {"x": "reference.step", "relative_to": 0}},
     "plot.relative_to", "nonzero"),
    ({"random": {"seed": -1, "n": 2, "uniform": {"reference.step": [0.1, 0.2]}}},
     "random.seed", "greater than or equal to 0"),
    ({"grid": {}}, "grid", "at least one axis"),
    ({"grid": {"compensators": [["none"]]}}, "grid.compensators", "'compensators' field"),
    ({"grid": {"reference.step": [5.0]},
      "random": {"seed": 1, "n": 1, "uniform": {"reference.step": [5, 6]}}},
     "random.uniform.reference.step", "also under 'grid'"),
    ({"grdi": {"reference.step": [5.0]}}, "grdi", "did you mean 'grid'"),
])
def test_spec_problems(tmp_path, body, field, words):
    problems = problems_of(write_spec(tmp_path, body))
    assert [p.field for p in problems] == [field], problems
    assert words in problems[0].allowed


def test_cli_refuses_a_bad_spec_with_exit_2_and_no_traceback(tmp_path):
    proc = run_cli("sweep", str(write_spec(tmp_path, {"grid": {"disturbances.0.valeu": [1.0]}})),
                   "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "spec.yaml: field 'grid.disturbances.0.valeu'" in proc.stderr
    assert "did you mean 'value'" in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("compensators", "field", "words"), [
    (["daw", "pid"], "compensators.1", "daw"),
    (["daw", "daw"], "compensators", "once"),
    ([], "compensators", "at least 1"),
])
def test_bad_compensators_are_the_specs_fault(tmp_path, compensators, field, words):
    spec = write_spec(tmp_path, {"grid": {"reference.step": [0.1]}, "compensators": compensators})
    with pytest.raises(ScenarioError) as info:
        prepare_job(load_sweep(spec))
    (p,) = info.value.problems
    assert (p.file, p.field) == (str(spec), field) and words in p.allowed, p


def test_invalid_base_scenario_is_named(tmp_path):
    spec = load_sweep(write_spec(tmp_path, {"grid": {"controller.gains.kd": [500.0]}}))
    with pytest.raises(ScenarioError) as info:
        prepare_job(spec, ["plant.timestep=-1"])
    (p,) = info.value.problems
    assert p.file == BASE and p.field == "plant.timestep"


def test_a_bad_set_value_is_the_specs(tmp_path):
    """What the spec's `set:` puts into the base is the spec's to fix, not the base file's."""
    path = write_spec(tmp_path, {"grid": {"duration": [5.0]}, "set": {"plant.timestep": -1}})
    with pytest.raises(ScenarioError) as info:
        prepare_job(load_sweep(path))
    (p,) = info.value.problems
    assert (p.file, p.field, p.value) == (str(path), "set.plant.timestep", -1)


def test_metric_columns_per_output():
    assert metric_columns(["slider"]) == list(METRICS)
    cols = metric_columns(["joint1", "joint3"])
    assert cols[:2] == ["overshoot.joint1", "overshoot.joint3"] and len(cols) == 2 * len(METRICS)


def test_shipped_sweeps_validate():
    specs = sorted((SCENARIOS / "sweeps").glob("*.yaml"))
    assert specs
    for path in specs:
        spec = load_sweep(path)
        job = prepare_job(spec)
        assert spec.points() and job.compensators == tuple(spec.compensators), path
        assert {"none", "daw"} <= set(job.compensators), path


# ---------------------------------------------------------------------------------------------
# Running: failing points are rows; the table does not depend on the worker count


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """A 4-point sweep with a good point, two bad ones and one that diverges (2 workers)."""
    folder = tmp_path_factory.mktemp("mixed")
    # kd 10: kd kp < ki breaks Assumption 2; kd 20000 (force level): h kd > 2, so the explicit
    # DAW state and the unclamped twin explode; NaN is not a number a scenario takes
    path = write_spec(folder, {"grid": {"controller.gains.kd": [500.0, 10.0, 20000.0, float("nan")]}})
    spec = load_sweep(path)
    report = run_sweep(spec, out=folder / "out", workers=2, progress=False)
    return spec, report


@pytest.mark.slow
def test_failing_and_diverging_points_are_rows_not_the_end(mixed):
    spec, report = mixed
    rows = {(r["controller.gains.kd"] if r["controller.gains.kd"] == r["controller.gains.kd"] else "nan",
             r["compensator"]): r for r in report.table.to_pylist()}
    assert len(rows) == 4 * 3 and report.ran == 4
    for comp in ("none", "daw", "unsaturated"):
        good, gains, nan = rows[(500.0, comp)], rows[(10.0, comp)], rows[("nan", comp)]
        assert good["status"] == "ok" and good["error"] is None and good["overshoot"] > 0
        assert gains["status"] == "error" and "Assumption 2" in gains["error"]
        assert "controller.gains" in gains["error"]
        assert nan["status"] == "error" and "finite" in nan["error"] and "controller.gains.kd" in nan["error"]
        assert all(gains[m] is None and nan[m] is None for m in METRICS)
    for comp in ("daw", "unsaturated"):  # h kd > 2 also undoes the unclamped twin
        diverged = rows[(20000.0, comp)]
        assert diverged["status"] == "diverged" and diverged["error"].startswith("diverged at t = ")
    assert rows[(20000.0, "none")]["status"] == "ok"  # the clamped actuator keeps it bounded
    assert rows[(500.0, "daw")]["overshoot"] < rows[(500.0, "none")]["overshoot"]  # the paper's 5.1 claim
    assert report.statuses == {"ok": 4, "error": 6, "diverged": 2}


def test_table_columns_and_order(mixed):
    _, report = mixed
    table = pq.read_table(report.out / "results.parquet")
    assert table.schema.names == [
        "point_id", "controller.gains.kd", "compensator", "status", "error", "condition_11", *METRICS]
    # the paper's 98 N push and 25 N of friction exceed the 100 N limit (eq. 11) at every point that
    # ran; a point that could not run has no condition
    statuses = table.column("status").to_pylist()
    condition = table.column("condition_11").to_pylist()
    assert all(c is (None if s == "error" else True) for s, c in zip(statuses, condition, strict=True))
    # the axis's values ascending with NaN last (listed 500, 10, 20000, NaN), then the compensators
    # as the scenario lists them and the twin
    kd = ["nan" if v != v else v for v in table.column("controller.gains.kd").to_pylist()]
    assert kd == [10.0] * 3 + [500.0] * 3 + [20000.0] * 3 + ["nan"] * 3
    assert table.column("compensator").to_pylist() == ["none", "daw", "unsaturated"] * 4
    assert not (report.out / "parts").exists()
    assert (report.out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    timing = json.loads((report.out / "timing.json").read_text())  # timing lives here, not in the table
    assert timing["points_run"] == 4 and timing["workers"] == 2
    assert timing["seconds"] > 0 and 0 < timing["cpu_seconds_per_run"] < timing["seconds"]


def test_same_table_with_one_worker(mixed, tmp_path):
    spec, report = mixed
    again = run_sweep(spec, out=tmp_path / "one", workers=1, progress=False)
    assert (again.out / "results.parquet").read_bytes() == (report.out / "results.parquet").read_bytes()


def test_a_folder_with_results_needs_resume_and_the_same_sweep(mixed, tmp_path):
    spec, report = mixed
    with pytest.raises(ScenarioError, match="--resume"):
        run_sweep(spec, out=report.out, workers=1, progress=False)
    changed = load_sweep(write_spec(tmp_path, {"grid": {"controller.gains.kd": [500.0]},
                                               "set": {"duration": 6.0}}))
    with pytest.raises(ScenarioError, match="changed"):
        run_sweep(changed, out=report.out, workers=1, resume=True, progress=False)


def test_resume_runs_only_new_points(mixed, tmp_path):
    spec, report = mixed
    folder = tmp_path / "grown"
    folder.mkdir()
    (folder / "out").mkdir()
    for name in ("results.parquet", "sweep.json"):
        (folder / "out" / name).write_bytes((report.out / name).read_bytes())
    values = [500.0, 10.0, 20000.0, float("nan"), 400.0]
    grown = load_sweep(write_spec(folder, {"grid": {"controller.gains.kd": values}}))
    result = run_sweep(grown, out=folder / "out", workers=1, resume=True, progress=False)
    assert (result.ran, result.resumed) == (1, 4)
    without_new = result.table.filter(pc.not_equal(result.table.column("controller.gains.kd"), 400.0))
    # the file's metadata holds the fingerprint and a digest of its rows: equal rows, equal digest
    stamp = pq.read_schema(report.out / "results.parquet").metadata
    written = (report.out / "results.parquet").read_bytes()
    assert parquet_bytes(without_new.replace_schema_metadata(stamp)) == written


# ---------------------------------------------------------------------------------------------
# Kill and resume: a real `python -m dawr_mj sweep` killed with SIGKILL


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_uninterrupted_table(tmp_path):
    """48 points that batch (friction and the push's value): on one worker two chunks of 24 points,
    each one simulation; killed once the first is on disk, resumed on two workers."""
    body = {"grid": {"plant.friction.coulomb": {"start": 12.0, "stop": 35.0, "num": 24},
                     "disturbances.0.value": [80.0, 98.0]}}
    path = write_spec(tmp_path, body)
    reference = run_sweep(load_sweep(path), out=tmp_path / "reference", workers=2, progress=False)

    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # its own session, so that the kill reaches the sweep's worker processes too
    command = [sys.executable, "-m", "dawr_mj", "sweep", str(path), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(command,
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    try:
        while not list((out / "parts").glob("[!.]*.parquet")):
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "no finished chunk within 120 s"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / "results.parquet").exists()
    kept = {pid for part in (out / "parts").glob("[!.]*.parquet")
            for pid in pq.read_table(part).column("point_id").to_pylist()}
    assert len(kept) == 24  # the first chunk, whole: its points were rows of one simulation

    proc = run_cli("sweep", str(path), "--out", str(out), "--workers", "2", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert f"({len(kept)} already done, {48 - len(kept)} run" in proc.stdout
    assert not re.search(r"\d+/\d+ \[\d\d:\d\d<\d\d:\d\d", proc.stderr)  # piped: no bar
    assert (out / "results.parquet").read_bytes() == (reference.out / "results.parquet").read_bytes()
    assert not (out / "summary.png").exists()  # two axes and no plot block: no figure

    proc = run_cli("sweep", str(path), "--out", str(out), "--resume")  # nothing left to run
    assert proc.returncode == 0 and "(48 already done, 0 run" in proc.stdout, proc.stderr
    assert (out / "results.parquet").read_bytes() == (reference.out / "results.parquet").read_bytes()


# ---------------------------------------------------------------------------------------------
# Several outputs: one column per metric and output, equal to what `run_scenario` computes

XY_URDF = """<?xml version="1.0"?>
<robot name="xy_table">
  <link name="base"/>
  <link name="cart_x"><inertial><mass value="6.67"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="cart_y"><inertial><mass value="3.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="cart_x"/><axis xyz="1 0 0"/>
    <limit effort="100" lower="-1" upper="1" velocity="10"/></joint>
  <joint name="y" type="prismatic"><parent link="cart_x"/><child link="cart_y"/><axis xyz="0 1 0"/>
    <limit effort="100" lower="-1" upper="1" velocity="10"/></joint>
</robot>
"""


@pytest.mark.slow
def test_two_outputs_give_a_column_per_metric_and_output(tmp_path):
    from dawr_mj.runners.run import run_scenario
    from dawr_mj.spec.loading import load_scenario

    (tmp_path / "xy.urdf").write_text(XY_URDF, encoding="utf-8")
    scenario = {
        "name": "xy", "duration": 1.5, "robot": {"urdf": "xy.urdf"},
        "plant": {"timestep": 0.001, "friction": {"law": "eq4", "coulomb": 25.0, "viscous": 48.54}},
        "controller": {"gains": {"level": "acceleration", "kp": 150.0, "kd": 75.0, "ki": 600.0}},
        "reference": {"step": [0.1, 0.05]},
        "disturbances": [{"joint": "x", "value": 98.0, "start": 0.5, "end": 1.0}],
    }
    (tmp_path / "xy.yaml").write_text(yaml.safe_dump(scenario), encoding="utf-8")
    spec_path = tmp_path / "spec.yaml"
    spec = {"scenario": "xy.yaml", "grid": {"disturbances.0.value": [60.0, 98.0]}}
    spec_path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    report = run_sweep(load_sweep(spec_path), out=tmp_path / "out", workers=2, progress=False)
    table = pq.read_table(tmp_path / "out" / "results.parquet")
    assert [c for c in table.schema.names if c.startswith("overshoot")] == ["overshoot.x", "overshoot.y"]
    assert len(table.schema.names) == 6 + 2 * len(METRICS)  # id, the axis, compensator, status, error, (11)
    assert report.statuses == {"ok": 6}

    direct = run_scenario(load_scenario(tmp_path / "xy.yaml", ["disturbances.0.value=98.0"]))
    for row in table.to_pylist():
        if row["disturbances.0.value"] == 98.0:
            values = direct.metrics[row["compensator"]]
            for metric in METRICS:
                for j, name in enumerate(("x", "y")):
                    expected, got = float(values[metric][j]), row[f"{metric}.{name}"]
                    assert got == expected or (got != got and expected != expected), (metric, name)
