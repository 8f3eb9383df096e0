"""traces.parquet and the tables API: the wide and long forms equal the Trace arrays, sample for
sample; the pandas frames; the named axes of the arrays."""

import functools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import dawr_mj
from dawr_mj.conventions import METRICS
from dawr_mj.runners.run import run_scenario
from dawr_mj.sim.tables import traces_long, traces_table
from dawr_mj.sim.trace import TRACE_AXES
from dawr_mj.spec.loading import load_scenario
from tests.conftest import FORCE_WALL, FORCE_WALL_RUN, ROOT, SCENARIOS, run_cli

POSITION = ["--set", "duration=5.0"]
SENSING = ["--set", "sensing={position_noise: 1.0e-4}"]
UNSTABLE = ["--set", "duration=4.5",
            "--set", "controller.gains={level: acceleration, kp: 2.0e5, kd: 3.0e3, ki: 1.0e3}"]
"""kd h = 3: DAW's own state blows up (see tests/sim/test_faults.py), `none` finishes."""

OUTPUT_SIGNALS = {  # the wide form's per-output columns -> how to read them from a Trace
    "y": lambda tr: tr.y, "dy": lambda tr: tr.dy, "y_d": lambda tr: tr.y_d, "e": lambda tr: tr.y - tr.y_d,
    "x_c": lambda tr: tr.x_c, "x_aw_pos": lambda tr: tr.x_aw[:, 0], "x_aw_vel": lambda tr: tr.x_aw[:, 1],
}
JOINT_SIGNALS = {"q": lambda tr: tr.q, "qd": lambda tr: tr.qd, "u": lambda tr: tr.u,
                 "sat_u": lambda tr: tr.sat_u, "d": lambda tr: tr.d}
MEASURED_SIGNALS = {"q_measured": lambda tr: tr.measured[0], "qd_measured": lambda tr: tr.measured[1]}


@functools.cache
def _outcome(scenario: str, *options: str, sensitivity: bool = False):
    """The scenario run in this process (once per worker); sensitivity: as `dawr-mj run` measures it."""
    overrides = [value for flag, value in zip(options[::2], options[1::2], strict=True) if flag == "--set"]
    return run_scenario(load_scenario(SCENARIOS / scenario, overrides), sensitivity=sensitivity)


@pytest.fixture(scope="module")
def runs(cli_run):
    """`runs(SCENARIO, *OPTIONS)`: the folder of the real `dawr-mj run SCENARIO --no-rerun OPTIONS`
    (`cli_run`'s, shared); again=1: a second run of the same."""
    def run(scenario: str, *options: str, again: int = 0) -> Path:
        out, proc = cli_run("run", str(SCENARIOS / scenario), "--no-rerun", *options, again=again)
        assert proc.returncode == 0, proc.stderr
        return out

    return run


def _expected_columns(trace, *, measured: bool) -> list[str]:
    outputs, joints = trace.output_names, trace.joint_names
    names = ["row", "time"]
    names += [f"{s}.{o}" for s in OUTPUT_SIGNALS for o in outputs]
    names += [f"{s}.{j}" for s in JOINT_SIGNALS for j in joints]
    names += ["f_wall"]
    if measured:
        names += [f"{s}.{j}" for s in MEASURED_SIGNALS for j in joints] + ["f_wall_measured"]
    return names


def _assert_wide_equals_traces(table, outcome, *, measured: bool = False) -> None:
    result = outcome.result
    rows = [*result.traces.items(), ("unsaturated", result.twin)]
    assert table.column_names == _expected_columns(result.twin, measured=measured)
    labels = table.column("row").to_pylist()
    # the run's row order, then time; each row holds exactly the samples it recorded
    assert labels == [label for label, trace in rows for _ in range(trace.t.size)]
    start = 0
    for label, trace in rows:
        part = table.slice(start, trace.t.size)
        start += trace.t.size
        assert np.array_equal(part.column("time").to_numpy(), trace.t), label
        for signal, read in OUTPUT_SIGNALS.items():
            for j, name in enumerate(trace.output_names):
                assert np.array_equal(part.column(f"{signal}.{name}").to_numpy(), read(trace)[:, j]), \
                    (label, signal, name)
        for signal, read in JOINT_SIGNALS.items():
            for j, name in enumerate(trace.joint_names):
                assert np.array_equal(part.column(f"{signal}.{name}").to_numpy(), read(trace)[:, j]), \
                    (label, signal, name)
        assert np.array_equal(part.column("f_wall").to_numpy(), trace.f_wall), label
        if measured:
            for signal, read in MEASURED_SIGNALS.items():
                for j, name in enumerate(trace.joint_names):
                    assert np.array_equal(part.column(f"{signal}.{name}").to_numpy(), read(trace)[:, j])
            assert np.array_equal(part.column("f_wall_measured").to_numpy(), trace.measured[2])
    assert start == table.num_rows


@pytest.mark.slow
def test_traces_parquet_of_a_run_equals_the_trace_arrays_sample_for_sample(runs):
    out = runs("paper_position.yaml", *POSITION)
    table = pq.read_table(out / "traces.parquet")
    outcome = _outcome("paper_position.yaml", *POSITION)
    assert outcome.result.twin.t.size == 5000
    _assert_wide_equals_traces(table, outcome)
    assert table.num_rows == 3 * 5000  # none, daw and the twin, 5 s at 1 ms
    meta = table.schema.metadata
    assert meta[b"scenario"] == b"paper_position"
    units = json.loads(meta[b"units"])
    assert units["time"] == "s" and units["y.slider"] == "m" and units["x_c.slider"] == "m s"
    assert units["dy.slider"] == units["qd.slider"] == units["x_aw_vel.slider"] == "m/s"
    assert units["u.slider"] == units["sat_u.slider"] == units["d.slider"] == "N"
    assert units["f_wall"] == "N"
    assert table.schema.field("x_aw_pos.slider").metadata == {b"unit": b"m"}
    assert [row["row"] for row in json.loads(meta[b"rows"])] == ["none", "daw", "unsaturated"]


@pytest.mark.slow
def test_the_run_says_it_wrote_traces_parquet_and_the_report_lists_it(runs, tmp_path):
    out = runs("paper_position.yaml", *POSITION)
    page = (out / "report.html").read_text(encoding="utf-8")
    assert '<a href="traces.parquet">traces.parquet</a>' in page
    proc = run_cli("compare", str(SCENARIOS / "paper_position.yaml"), "--out", str(tmp_path / "compare"),
                   "--no-rerun", *POSITION)
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {tmp_path / 'compare' / 'traces.parquet'}" in proc.stdout.splitlines()
    rows = pq.read_table(tmp_path / "compare" / "traces.parquet", columns=["row"]).column("row")
    assert list(dict.fromkeys(rows.to_pylist())) == [*dawr_mj.COMPENSATORS, "unsaturated"]


@pytest.mark.slow
def test_the_same_scenario_gives_byte_identical_traces(runs):
    a = runs("paper_position.yaml", *POSITION) / "traces.parquet"
    b = runs("paper_position.yaml", *POSITION, again=1) / "traces.parquet"
    assert a.read_bytes() == b.read_bytes()
    other = runs("paper_position.yaml", *POSITION, *SENSING) / "traces.parquet"
    assert a.read_bytes() != other.read_bytes()  # the comparison can tell two runs apart


@pytest.mark.slow
def test_a_task_space_run_has_output_named_and_joint_named_columns(cli_run):
    out, proc = cli_run(*FORCE_WALL_RUN)  # with its recording: tests/control/test_task_space.py reads it
    assert proc.returncode == 0, proc.stderr
    table = pq.read_table(out / "traces.parquet")
    outcome = _outcome("panda_force_wall.yaml", *FORCE_WALL, sensitivity=True)
    twin = outcome.result.twin
    assert twin.output_names == ["f_e", "t1", "t2", "rx", "ry", "rz"]
    assert twin.joint_names == [f"panda_joint{k}" for k in range(1, 8)]
    assert {"y.f_e", "x_aw_vel.rz", "q.panda_joint1", "sat_u.panda_joint7"} <= set(table.column_names)
    _assert_wide_equals_traces(table, outcome)
    units = json.loads(table.schema.metadata[b"units"])
    assert units["y.f_e"] == "N" and units["x_c.f_e"] == "N s" and units["y.t1"] == "m"
    assert units["y.rx"] == "rad" and units["q.panda_joint4"] == "rad" and units["u.panda_joint4"] == "N m"
    assert np.any(table.column("f_wall").to_numpy() > 1.0)  # the hand presses on the wall


@pytest.mark.slow
def test_imperfect_sensing_adds_the_measured_columns(runs):
    out = runs("paper_position.yaml", *POSITION, *SENSING)
    table = pq.read_table(out / "traces.parquet")
    outcome = _outcome("paper_position.yaml", *POSITION, *SENSING)
    assert outcome.result.twin.measured is not None
    _assert_wide_equals_traces(table, outcome, measured=True)
    q, sensed = table.column("q.slider").to_numpy(), table.column("q_measured.slider").to_numpy()
    assert 0 < np.max(np.abs(sensed - q)) < 1e-3  # noise of 1e-4 m on the true position
    assert json.loads(table.schema.metadata[b"units"])["q_measured.slider"] == "m"


@pytest.mark.slow
def test_a_diverged_row_holds_only_the_samples_it_recorded(runs):
    out = runs("paper_position.yaml", *UNSTABLE)
    table = pq.read_table(out / "traces.parquet")
    outcome = _outcome("paper_position.yaml", *UNSTABLE)
    daw, none = outcome.result.traces["daw"], outcome.result.traces["none"]
    assert daw.status == "diverged" and none.status == "ok" and 0 < daw.t.size < none.t.size == 4500
    _assert_wide_equals_traces(table, outcome)
    labels = np.array(table.column("row").to_pylist())
    assert np.sum(labels == "daw") == daw.t.size and np.sum(labels == "none") == 4500
    assert table.column("time").to_numpy()[labels == "daw"][-1] == daw.t[-1] < daw.diverged_at
    rows = {row["row"]: row for row in json.loads(table.schema.metadata[b"rows"])}
    assert rows["daw"]["status"] == "diverged" and rows["daw"]["samples"] == daw.t.size
    assert rows["daw"]["diverged_at"] == daw.diverged_at and "unstable" in rows["daw"]["reason"]
    assert rows["none"] == {"row": "none", "saturated": True, "status": "ok", "samples": 4500}


@pytest.mark.slow
def test_the_long_form_has_n_times_signals_rows_and_pivots_back_to_the_arrays():
    outcome = _outcome("panda_force_wall.yaml", *FORCE_WALL, sensitivity=True)
    result = outcome.result
    long = traces_long(result)
    assert long.column_names == ["time", "row", "output", "signal", "value"]
    wide = traces_table(result)
    signals = wide.num_columns - 2
    assert signals == 7 * 6 + 5 * 7 + 1
    rows = [*result.traces.items(), ("unsaturated", result.twin)]
    assert long.num_rows == sum(trace.t.size * signals for _, trace in rows)
    frame = long.to_pandas()
    for label, trace in rows:
        mine = frame[frame["row"] == label]
        assert len(mine) == trace.t.size * signals
        for signal, read in [*OUTPUT_SIGNALS.items(), *JOINT_SIGNALS.items()]:
            names = trace.output_names if signal in OUTPUT_SIGNALS else trace.joint_names
            table = mine[mine["signal"] == signal].pivot(index="time", columns="output", values="value")
            assert list(table.index) == list(trace.t)
            assert np.array_equal(table[names].to_numpy(), read(trace)), (label, signal)
        f_wall = mine[mine["signal"] == "f_wall"]
        assert set(f_wall["output"]) == {""}
        assert np.array_equal(f_wall["value"].to_numpy(), trace.f_wall)


@pytest.mark.slow
def test_to_pandas_is_the_long_form_with_categoricals():
    outcome = _outcome("paper_position.yaml", *POSITION)
    frame = outcome.to_pandas()
    assert list(frame.columns) == ["time", "row", "output", "signal", "value"]
    assert frame["time"].dtype == np.float64 and frame["value"].dtype == np.float64
    for column in ("row", "output", "signal"):
        assert isinstance(frame[column].dtype, pd.CategoricalDtype), column
    assert list(frame["row"].cat.categories) == ["none", "daw", "unsaturated"]
    assert list(frame["signal"].cat.categories) == [*OUTPUT_SIGNALS, *JOINT_SIGNALS, "f_wall"]
    assert list(frame["output"].cat.categories) == ["slider", ""]
    expected = traces_long(outcome.result)
    assert len(frame) == expected.num_rows == 3 * 5000 * 13
    assert np.array_equal(frame["value"].to_numpy(), expected.column("value").to_numpy())
    assert frame.equals(outcome.to_pandas())
    y = frame[(frame["row"] == "daw") & (frame["signal"] == "x_aw_pos")]["value"].to_numpy()
    assert np.array_equal(y, outcome.result.traces["daw"].x_aw[:, 0, 0])


@pytest.mark.slow
def test_metrics_frame_and_metrics_dict_match_metrics_json(cli_run):
    out, _ = cli_run(*FORCE_WALL_RUN)
    document = json.loads((out / "metrics.json").read_text())
    outcome = _outcome("panda_force_wall.yaml", *FORCE_WALL, sensitivity=True)  # as `run` measures it
    assert outcome.metrics_dict() == document
    frame = outcome.metrics_frame()
    assert list(frame.columns) == ["row", "output", "status", *METRICS]
    labels = [*document["compensators"], "unsaturated"]
    assert len(frame) == len(labels) * len(document["outputs"]) == 3 * 6
    assert list(frame["row"]) == [label for label in labels for _ in document["outputs"]]
    assert list(frame["output"]) == document["outputs"] * len(labels)
    checked = 0
    for record in frame.to_dict("records"):
        entry = document["unsaturated"] if record["row"] == "unsaturated" else \
            document["compensators"][record["row"]]
        assert record["status"] == entry["status"]
        for metric in METRICS:
            stored = entry[metric][record["output"]]
            if stored is None:
                assert np.isnan(record[metric]), (record["row"], metric)
            else:
                assert record[metric] == stored, (record["row"], record["output"], metric)
                checked += 1
    assert checked > len(frame) * len(METRICS) // 2


@pytest.mark.slow
def test_every_trace_array_has_named_axes_with_labels_of_its_shape():
    trace = _outcome("panda_force_wall.yaml", *FORCE_WALL, sensitivity=True).result.traces["daw"]
    assert set(TRACE_AXES) == {"t", "q", "qd", "y", "dy", "y_d", "e", "x_c", "x_aw", "u", "sat_u",
                               "f_wall", "d"}
    for name, axes in TRACE_AXES.items():
        labels = trace.axis_labels(name)
        assert len(labels) == len(axes) == getattr(trace, name).ndim, name
        assert tuple(len(along) for along in labels) == getattr(trace, name).shape, name
    times, parts, outputs = trace.axis_labels("x_aw")
    assert times == trace.t.tolist() and parts == ["pos", "vel"] and outputs == trace.output_names
    assert trace.axis_labels("u")[1] == [f"panda_joint{k}" for k in range(1, 8)]
    assert TRACE_AXES["q"] == ("time", "joint") and TRACE_AXES["f_wall"] == ("time",)
    with pytest.raises(KeyError, match="Trace has no array 'qdd'; arrays: t, q, qd, y, dy"):
        trace.axis_labels("qdd")


@pytest.mark.slow
def test_the_tables_need_no_pandas_until_a_frame_is_asked_for():
    code = (
        "import sys\n"
        "class NoPandas:  # as if pandas were not installed: importing it fails as pip's absence would\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] == 'pandas':\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, NoPandas())\n"
        "from dawr_mj.runners.run import run_scenario\n"
        "from dawr_mj.spec.loading import load_scenario\n"
        "from dawr_mj.sim.tables import traces_long, traces_parquet\n"
        f"path = {str(SCENARIOS / 'paper_position.yaml')!r}\n"
        "o = run_scenario(load_scenario(path, ['duration=2', 'disturbances.0.end=1.5']))\n"
        "print(len(traces_parquet(o.result)) > 0, traces_long(o.result).num_rows)\n"
        "try:\n"
        "    o.to_pandas()\n"
        "except ImportError as exc:\n"
        "    print(exc)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        f"True {3 * 2000 * 13}",
        "this needs pandas, an optional dependency of dawr_mj: pip install 'dawr_mj[pandas]'",
    ]
