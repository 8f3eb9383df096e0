"""Recordings read back with rerun's own reader hold the runs' own samples, thinned within the
stated tolerance: every value sent is the trace's, at its time, and the viewer's line (time series)
or held pose (3D) is within the tolerance of every sample of the trace."""

import dataclasses
import os
from importlib.metadata import distribution
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pyarrow as pa
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from dawr_mj.conventions import TWIN
from dawr_mj.io.recording import (
    RECORDING_FILE,
    SERIES_TOLERANCE,
    TIMELINE,
    VIEW_PERIOD,
    RecordingLayout,
    end_effector_frame,
    measure_overhead,
    write_recording,
)
from dawr_mj.io.recording.scene import JOINT_TOLERANCE
from dawr_mj.robot.registry import MODELS_DIR
from dawr_mj.runners.run import run_scenario
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import SCENARIOS, paper_outcome, two_link_urdf

SIGNALS = ("q", "q_d", "e", "x_c", "x_aw/pos", "x_aw/vel", "u", "sat_u", "d")


def read_entities(path) -> dict[str, dict]:
    """Every entity of the first recording in `path`: its temporal rows and its static components.

    Returns {entity: {"time": ns (n,), COMPONENT: [row values], "static": {COMPONENT: value}}},
    the temporal rows of all chunks joined and sorted by `sim_time`.
    """
    entities: dict[str, dict] = {}
    for chunk in RrdReader(path).stream():
        entry = entities.setdefault(chunk.entity_path, {"static": {}, "rows": []})
        batch = chunk.to_record_batch()
        columns = {name: batch.column(name) for name in batch.schema.names if name != "rerun.controls.RowId"}
        if chunk.is_static:
            entry["static"].update({name: values.to_pylist()[-1] for name, values in columns.items()})
        else:
            times = columns.pop(TIMELINE).cast(pa.int64()).to_pylist()  # [ns]
            values = [column.to_pylist() for column in columns.values()]
            rows = zip(times, *values, strict=True)
            entry["rows"] += [dict(zip(columns, row, strict=True), time=t) for t, *row in rows]
    for entry in entities.values():
        entry["rows"].sort(key=lambda row: row["time"])
    return entities


REFERENCE_OF = {"q_d": "q", "f_d": "f_e", "y_d": "y"}
"""The reference is drawn in its output's entity, as the series `reference`."""


def locate(address: str) -> tuple[str, str, int]:
    """(entity, series name, which of the series so named) of a signal named `RUN/GROUP/LEAF` (a
    run's signal) or `limits/JOINT/upper|lower`: one entity per panel, one series per run."""
    run, group, leaf = address.split("/", 2)
    if run == "limits":
        return f"{group}/effort", "effort limit", ("upper", "lower").index(leaf)
    if leaf in REFERENCE_OF:  # recorded once, with the twin (no series "RUN reference")
        return f"{group}/{REFERENCE_OF[leaf]}", "reference" if run == TWIN else f"{run} reference", 0
    if leaf in ("u", "sat_u"):
        return f"{group}/effort", f"{run} {'u' if leaf == 'u' else 'sat(u)'}", 0
    if leaf.endswith("_measured"):
        return f"{group}/{leaf}", f"{run} measured", 0
    return f"{group}/{leaf}", run, 0


def instance(entities, address: str) -> tuple[str, int] | None:
    """The entity holding the series `address` (see `locate`) and its index there, or None."""
    entity, name, nth = locate(address)
    if f"/{entity}" not in entities:
        return None
    names = entities[f"/{entity}"]["static"]["SeriesLines:names"]
    found = [i for i, n in enumerate(names) if n == name]
    return (f"/{entity}", found[nth]) if len(found) > nth else None


def series(entities, address) -> tuple[np.ndarray, np.ndarray]:
    """Sample times [ns] and values of one series: its entity's rows that hold it."""
    entity, i = instance(entities, address)
    rows = [r for r in entities[entity]["rows"] if len(r["Scalars:scalars"]) > i]
    return np.array([r["time"] for r in rows]), np.array([r["Scalars:scalars"][i] for r in rows])


def assert_follows(entities, entity, t, values, *, fraction=SERIES_TOLERANCE) -> np.ndarray:
    """The series `entity` holds samples of (t, values) unchanged, the first and the last among them,
    and the line through them is within `fraction` of the values' range of every sample. Returns
    the indices of the samples sent."""
    times, stored = series(entities, entity)
    full = sim_time_ns(t)
    index = np.searchsorted(full, times)
    assert np.array_equal(full[np.minimum(index, len(full) - 1)], times), f"{entity}: a time not sampled"
    np.testing.assert_array_equal(stored, values[index], err_msg=entity)
    assert index[0] == 0 and index[-1] == len(t) - 1, entity
    drawn = np.interp(t, t[index], stored)
    slack = 1e-12 * max(1.0, float(np.abs(values).max()))  # np.interp rounds unlike the thinning's chord
    assert np.abs(drawn - values).max() <= fraction * np.ptp(values) + slack, entity
    return index


def held(sent_times: np.ndarray, sent: np.ndarray, times: np.ndarray) -> np.ndarray:
    """What a latest-at query returns at `times` [ns] from samples sent at `sent_times` [ns]."""
    return sent[np.searchsorted(sent_times, times, side="right") - 1]


def view_stride(trace) -> int:
    """The documented 3D sampling: every VIEW_PERIOD, or every step if steps are longer."""
    return max(1, round(VIEW_PERIOD / (trace.t[1] - trace.t[0])))


def sim_time_ns(t: np.ndarray) -> np.ndarray:
    """The timeline holds durations in whole nanoseconds: t_k rounded."""
    return np.round(t * 1e9).astype(np.int64)


@pytest.fixture(scope="module")
def position(tmp_path_factory):
    outcome = paper_outcome("paper_position")
    path = write_recording(outcome, tmp_path_factory.mktemp("position") / RECORDING_FILE)
    return outcome, path, read_entities(path)


@pytest.fixture(scope="module")
def force(tmp_path_factory):
    # 1.5 s of sec. 5.2 (0.1 ms steps): in contact from the start, saturated on [1, 1.4) s
    overrides = ["duration=1.5", "disturbances.0.end=1.4"]
    outcome = run_scenario(load_scenario(SCENARIOS / "paper_force.yaml", overrides))
    path = write_recording(outcome, tmp_path_factory.mktemp("force") / RECORDING_FILE)
    return outcome, path, read_entities(path)


def test_position_signals_equal_the_traces(position):
    outcome, _, entities = position
    result = outcome.result
    traces = {**result.traces, "unsaturated": result.twin}
    assert set(traces) == {"none", "daw", "unsaturated"}
    for run, trace in traces.items():
        expected = {
            "q": trace.q[:, 0], "q_d": trace.y_d[:, 0], "e": trace.e[:, 0], "x_c": trace.x_c[:, 0],
            "x_aw/pos": trace.x_aw[:, 0, 0], "x_aw/vel": trace.x_aw[:, 1, 0],
            "u": trace.u[:, 0], "sat_u": trace.sat_u[:, 0], "d": trace.d[:, 0],
        }
        for leaf in SIGNALS:
            if recorded_for(run, leaf):
                assert_follows(entities, f"{run}/slider/{leaf}", trace.t, expected[leaf])
            else:
                assert instance(entities, f"{run}/slider/{leaf}") is None
    # what is recorded once stands for every run: the reference is the same, the twin's x_aw zero
    for trace in result.traces.values():
        np.testing.assert_array_equal(trace.y_d, result.twin.y_d)
    assert not result.twin.x_aw.any()


def recorded_for(run: str, leaf: str) -> bool:
    """The reference is recorded with the twin only, x_aw for the compensated runs only."""
    if leaf in ("q_d", "f_d", "y_d"):
        return run == TWIN
    return not (leaf.startswith("x_aw") and run == TWIN)


def test_thinning_keeps_what_moves_and_drops_what_does_not(position):
    """The q panel (three smooth responses and the held reference, sent at shared times) costs a
    few samples; the chattering u of the saturated run keeps its chatter (every sample of it); the
    whole recording sends a fraction of the samples."""
    outcome, _, entities = position
    none = outcome.result.traces["none"]
    reference = series(entities, "unsaturated/slider/q_d")[0]
    assert len(reference) < len(none.t) / 10
    index = assert_follows(entities, "none/slider/u", none.t, none.u[:, 0])
    steps = np.abs(np.diff(none.u[:, 0]))
    chatter = np.flatnonzero(steps > 0.5 * steps.max())  # the largest jumps of u, step to step
    assert np.isin(chatter, index).all() and np.isin(chatter + 1, index).all()
    sent = sum(len(series(entities, f"{run}/slider/{leaf}")[0])
               for run in ("none", "daw", "unsaturated") for leaf in SIGNALS if recorded_for(run, leaf))
    assert sent < 0.5 * 3 * len(SIGNALS) * len(none.t)


def test_zero_tolerance_sends_every_sample_off_a_straight_line(tmp_path):
    outcome = paper_outcome("paper_position")
    entities = read_entities(write_recording(outcome, tmp_path / RECORDING_FILE, tolerance=0.0))
    none = outcome.result.traces["none"]
    index = assert_follows(entities, "none/slider/x_c", none.t, none.x_c[:, 0], fraction=0.0)
    curved = np.flatnonzero(np.abs(np.diff(none.x_c[:, 0], 2)) > 1e-9) + 1  # off its neighbours' line
    assert np.isin(curved, index).all()


def test_imperfect_sensing_records_the_readings_beside_the_truth(tmp_path):
    overrides = ["duration=4.5", "sensing={position_noise: 1.0e-4, delay: 2}"]
    outcome = run_scenario(load_scenario(SCENARIOS / "paper_position.yaml", overrides))
    entities = read_entities(write_recording(outcome, tmp_path / RECORDING_FILE))
    for run, trace in {**outcome.result.traces, "unsaturated": outcome.result.twin}.items():
        leaves = (("q", trace.q), ("q_measured", trace.measured[0]), ("qd_measured", trace.measured[1]))
        for leaf, values in leaves:
            assert_follows(entities, f"{run}/slider/{leaf}", trace.t, values[:, 0])
    exact = paper_outcome("paper_position")
    assert all(trace.measured is None for trace in exact.result.traces.values())


def test_position_run_differs_between_compensators(position):
    """The stored x_c is each run's own: windup without DAW, not with it (sec. 5.1)."""
    _, _, entities = position
    _, xc_none = series(entities, "none/slider/x_c")
    _, xc_daw = series(entities, "daw/slider/x_c")
    assert np.abs(xc_none).max() > 3 * np.abs(xc_daw).max()


def test_position_has_no_wall_entities(position):
    _, _, entities = position
    assert not [e for e in entities if "wall" in e or "contact_force" in e]


def test_series_are_styled_per_run(position):
    """One entity per panel, a series per run, each named and coloured (the reference, the effort
    limits beside them)."""
    outcome, _, entities = position
    style = entities["/slider/x_c"]["static"]
    assert style["SeriesLines:names"] == ["none", "daw", "unsaturated"]
    colors = style["SeriesLines:colors"]
    assert len(set(colors)) == 3
    layout = RecordingLayout.of(outcome)
    assert colors == [int.from_bytes(bytes([*layout.color(r), 255]), "big") for r in layout.runs]
    assert entities["/slider/q"]["static"]["SeriesLines:names"] == ["none", "daw", "unsaturated", "reference"]
    assert entities["/slider/effort"]["static"]["SeriesLines:names"] == [
        "none u", "none sat(u)", "daw u", "daw sat(u)", "unsaturated u", "unsaturated sat(u)",
        "effort limit", "effort limit",
    ]
    assert entities["/slider/x_aw/pos"]["static"]["SeriesLines:names"] == ["none", "daw"]
    # the chattering u keeps its band when zoomed out, as in the PNGs (rerun's default averages it)
    minmax = int(rr.components.AggregationPolicy.MinMax.value)
    for entity in ("effort", "q", "x_c"):
        assert entities[f"/slider/{entity}"]["static"]["SeriesLines:aggregation_policy"] == [minmax], entity


def test_joint_transforms_follow_q(position):
    """The slider's joint transform moves the carriage frame by q along the URDF's x axis."""
    outcome, _, entities = position
    trace = outcome.result.traces["daw"]
    rows = entities["/daw/scene/joints"]["rows"]
    stride = view_stride(trace)
    assert stride == 5  # 5 ms of 1 ms steps
    view_times, view_q = sim_time_ns(trace.t[::stride]), trace.q[::stride, 0]
    times = np.array([r["time"] for r in rows])
    assert np.isin(times, view_times).all() and times[0] == view_times[0] and len(times) < len(view_times)
    assert {r["Transform3D:parent_frame"][0] for r in rows} == {"daw/base"}
    assert {r["Transform3D:child_frame"][0] for r in rows} == {"daw/carriage"}
    translation = np.array([r["Transform3D:translation"][0] for r in rows])
    np.testing.assert_allclose(translation[:, 0], view_q[np.isin(view_times, times)], atol=1e-7)  # float32
    np.testing.assert_array_equal(translation[:, 1:], 0.0)
    # the pose the viewer holds between samples is within the joint tolerance of every view sample
    shown = held(times, translation[:, 0], view_times)
    assert np.abs(shown - view_q).max() <= JOINT_TOLERANCE + 1e-7


def test_urdf_geometry_and_frames(position):
    """The carriage box of the URDF, in the run's carriage frame, mounted on the run's scene."""
    _, _, entities = position
    for run in ("none", "daw", "unsaturated"):
        visual = entities[f"/{run}/skill_assist_slider/visual_geometries/carriage/visual_0"]["static"]
        assert visual["CoordinateFrame:frame"] == [f"{run}/carriage"]
        np.testing.assert_allclose(visual["Boxes3D:half_sizes"], [[0.05, 0.05, 0.025]], rtol=1e-6)
        mount = entities[f"/{run}/scene/mount"]["static"]
        assert mount["Transform3D:parent_frame"] == [f"tf#/{run}/scene"]
        assert mount["Transform3D:child_frame"] == [f"{run}/base"]
        assert not [e for e in entities if e.startswith(f"/{run}/skill_assist_slider/collision_geometries")]
    offsets = [entities[f"/{run}/scene"]["static"]["Transform3D:translation"][0] for run in ("none", "daw")]
    assert offsets[0][1] != offsets[1][1]  # side by side, not on top of each other


def test_end_effector_path_is_forward_kinematics(position):
    outcome, _, entities = position
    trace = outcome.result.traces["none"]
    model = outcome.experiment.model.model
    data = model.createData()
    frame = model.getFrameId("carriage")
    rows = entities["/none/scene/end_effector"]["rows"]
    view_times = sim_time_ns(trace.t[:: view_stride(trace)])
    sent = np.isin(view_times, [r["time"] for r in rows])
    assert sent.sum() == len(rows) > 10
    expected = []
    for q in trace.q[:: view_stride(trace)][sent]:
        pin.framesForwardKinematics(model, data, q)
        expected.append(data.oMf[frame].translation.copy())
    points = np.array([r["Points3D:positions"][0] for r in rows])
    np.testing.assert_allclose(points, expected, atol=1e-7)
    path = np.array(entities["/none/scene/end_effector"]["static"]["LineStrips3D:strips"][0])
    np.testing.assert_allclose(path, expected, atol=1e-7)


def test_blueprint_and_name_are_embedded(position):
    outcome, path, entities = position
    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    assert [b.application_id for b in reader.blueprints()] == ["dawr_mj"]
    assert entities["/__properties"]["static"]["RecordingInfo:name"] == ["paper_position"]
    info = entities["/info"]["static"]["TextDocument:text"][0]
    assert "paper_position" in info and "daw" in info and "J (eq. 12)" in info


EFFORT = "u (pale) vs sat(u), limits +-u_max"
"""An effort panel's title, before its unit."""


def _views(outcome) -> list:
    """Every view of the outcome's blueprint, depth first."""
    import rerun.blueprint as rrb

    from dawr_mj.io.recording import build_blueprint

    blueprint = build_blueprint(RecordingLayout.of(outcome))
    views, pending = [], list(blueprint.root_container.contents)
    while pending:
        item = pending.pop(0)
        if isinstance(item, rrb.View):
            views.append(item)
        else:
            pending[:0] = item.contents
    return views


@pytest.mark.parametrize(
    ("case", "panels"),
    [
        ("position", ["slider: q vs q_d [m]", "slider: x_c [m s]", f"slider: {EFFORT} [N]", "slider: e [m]",
                      "slider: x_aw pos [m]", "slider: x_aw vel [m/s]", "slider: d [N]"]),
        ("force", ["wall: f_e vs f_d [N]", "wall: x_c [N s]", f"slider: {EFFORT} [N]", "wall: e [N]",
                   "wall: x_aw pos [N]", "wall: x_aw vel [N/s]", "slider: d [N]"]),
    ],
)
def test_blueprint_panels_name_logged_entities(case, panels, request):
    """The panels overlay every run, and each entity they list was logged (a typo plots nothing)."""
    outcome, _, entities = request.getfixturevalue(case)
    views = _views(outcome)
    assert [v.class_identifier for v in views[:3]] == ["3D", "TextDocument", "TextLog"]
    plots = [v for v in views if v.class_identifier == "TimeSeries"]
    assert [v.name for v in plots] == panels
    for view in plots:
        for expression in view.contents:
            assert expression in entities, f"{view.name}: {expression}"
        # the twin has no compensator, so no x_aw of its own
        runs = ("none", "daw") if "x_aw" in view.name else ("none", "daw", "unsaturated")
        names = [n for e in view.contents for n in entities[e]["static"]["SeriesLines:names"]]
        for run in runs:
            assert run in names or f"{run} u" in names, f"{view.name}: {run}"
    effort = next(v for v in plots if v.name == f"slider: {EFFORT} [N]")
    assert entities[effort.contents[0]]["static"]["SeriesLines:names"].count("effort limit") == 2
    three_d = views[0].contents
    assert all(any(e.startswith(c.removesuffix("**")) for c in three_d) for e in entities if "/scene/" in e)


def test_force_output_and_wall(force):
    outcome, _, entities = force
    result = outcome.result
    traces = {**result.traces, "unsaturated": result.twin}
    for run, trace in traces.items():
        for leaf, values in {
            "f_e": trace.y[:, 0], "f_d": trace.y_d[:, 0], "e": trace.e[:, 0], "x_c": trace.x_c[:, 0],
            "x_aw/pos": trace.x_aw[:, 0, 0], "x_aw/vel": trace.x_aw[:, 1, 0], "f_wall": trace.f_wall,
        }.items():
            if recorded_for(run, leaf):
                assert_follows(entities, f"{run}/wall/{leaf}", trace.t, values)
        assert_follows(entities, f"{run}/slider/q", trace.t, trace.q[:, 0])
        assert "/slider/q_d" not in entities  # the reference belongs to the force output
    assert instance(entities, "unsaturated/slider/q_d") is None


def test_contact_force_arrows(force):
    """Sampled every 5 ms (50 steps of 0.1 ms); each arrow is f_wall along the wall normal."""
    outcome, _, entities = force
    wall = outcome.experiment.plant.wall
    scales = []
    stride = view_stride(outcome.result.twin)
    assert stride == 50
    for run, trace in {**outcome.result.traces, "unsaturated": outcome.result.twin}.items():
        rows = entities[f"/{run}/scene/contact_force"]["rows"]
        sent = np.isin(sim_time_ns(trace.t[::stride]), [r["time"] for r in rows])
        assert sent.sum() == len(rows) and sent[0]
        f_wall, q = trace.f_wall[::stride][sent], trace.q[::stride, 0][sent]
        vectors = np.array([r["Arrows3D:vectors"][0] for r in rows])
        np.testing.assert_array_equal(vectors[:, 1:], 0.0)
        loaded = f_wall > 1.0
        assert loaded.sum() > 20
        scales += list(vectors[loaded, 0] / (f_wall[loaded] * wall.normal[0]))
        origins = np.array([r["Arrows3D:origins"][0] for r in rows])
        # the contact sphere (centre 0.04 m ahead of the carriage, radius 0.01 m) meets the wall there
        np.testing.assert_allclose(origins[:, 0], q + 0.05, atol=1e-6)
        # between samples the viewer holds an arrow within a thousandth of the largest force
        shown = held(np.array([r["time"] for r in rows]), vectors[:, 0] / scales[-1] / wall.normal[0],
                     sim_time_ns(trace.t[::stride]))
        assert np.abs(shown - trace.f_wall[::stride]).max() <= 1.01e-3 * np.ptp(trace.f_wall) + 1e-6
    assert min(scales) > 0
    np.testing.assert_allclose(scales, scales[0], rtol=1e-5)  # one scale for every run


def test_write_is_atomic_and_replaces(tmp_path):
    outcome = paper_outcome("paper_position")
    target = tmp_path / RECORDING_FILE
    target.write_bytes(b"old")
    write_recording(outcome, target)
    assert os.listdir(tmp_path) == [RECORDING_FILE]
    assert target.read_bytes()[:3] == b"RRF"


def test_failed_write_keeps_the_old_recording(tmp_path):
    """A write that fails half-way (here: a trace with text in x_c) leaves no temporary file behind."""
    outcome = paper_outcome("paper_position")
    twin = outcome.result.twin
    broken = dataclasses.replace(twin, x_c=np.full(twin.x_c.shape, "NaN?", dtype=object))
    bad = dataclasses.replace(outcome, result=dataclasses.replace(outcome.result, twin=broken))
    target = tmp_path / RECORDING_FILE
    target.write_bytes(b"previous recording")
    with pytest.raises(ValueError):
        write_recording(bad, target)
    assert os.listdir(tmp_path) == [RECORDING_FILE]
    assert target.read_bytes() == b"previous recording"


def _diverged(trace, steps: int):
    """`trace` as the simulation leaves a run that diverged after `steps` steps: arrays cut there."""
    arrays = ("t", "q", "qd", "y", "dy", "y_d", "x_c", "x_aw", "u", "sat_u", "f_wall", "d")
    cut = {name: getattr(trace, name)[:steps] for name in arrays}
    return dataclasses.replace(trace, **cut, status="diverged", diverged_at=steps * 1e-3, reason="non-finite")


@pytest.mark.parametrize("steps", [0, 10])
def test_a_diverged_run_is_recorded_up_to_its_end(tmp_path, steps):
    outcome = paper_outcome("paper_position")
    traces = {**outcome.result.traces, "daw": _diverged(outcome.result.traces["daw"], steps)}
    diverged = dataclasses.replace(outcome, result=dataclasses.replace(outcome.result, traces=traces))
    entities = read_entities(write_recording(diverged, tmp_path / RECORDING_FILE))
    if steps:  # the run's data ends where it diverged; the others run to the end
        assert_follows(entities, "daw/slider/x_c", traces["daw"].t, traces["daw"].x_c[:, 0])
    else:
        assert instance(entities, "daw/slider/x_c") is None
    none = outcome.result.traces["none"]
    assert_follows(entities, "none/slider/x_c", none.t, none.x_c[:, 0])
    info = entities["/info"]["static"]["TextDocument:text"][0]
    assert f"**daw diverged at t = {steps * 1e-3:.6g} s**: non-finite" in info


ARM_URDF = two_link_urdf(
    upper='<visual><origin xyz="0 0 0.15"/>'
    '<geometry><cylinder radius="0.03" length="0.3"/></geometry></visual>',
    fore='<visual><geometry><mesh filename="package://two_link_description/meshes/fore.stl"/>'
    "</geometry></visual>",
)


def _stl(triangles: np.ndarray) -> bytes:
    """Binary STL of (n, 3, 3) vertices: header, count, then normal, vertices, attribute each."""
    out = bytearray(b"\0" * 80) + np.uint32(len(triangles)).tobytes()
    for tri in triangles:
        normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        record = np.concatenate([normal / np.linalg.norm(normal), tri.ravel()]).astype("<f4")
        out += record.tobytes() + b"\0\0"
    return bytes(out)


# A thin tetrahedron along the forearm, 0.2 m long
_TIP = np.array([[-0.02, -0.02, 0.0], [0.02, -0.02, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.2]])
FOREARM_STL = _stl(_TIP[[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]])


def _light(stl: bytes) -> bytes:
    """The light glTF copy `dawr_mj.io.viewer_meshes` makes of an STL file's bytes."""
    import tempfile

    from dawr_mj.io.viewer_meshes import light_glb

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "mesh.stl"
        path.write_bytes(stl)
        return light_glb(path)


FOREARM_GLB = _light(FOREARM_STL)


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    """A two-link arm laid out like a ROS package, its forearm a mesh named by a package:// URI."""
    folder = tmp_path_factory.mktemp("arm")
    package = folder / "two_link_description"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "urdf" / "two_link.urdf").write_text(ARM_URDF)
    (package / "meshes" / "fore.stl").write_bytes(FOREARM_STL)
    doc = {
        "name": "two_link_step",
        "duration": 0.3,
        "robot": {"urdf": str(package / "urdf" / "two_link.urdf"), "initial_q": [0.2, -0.4]},
        "plant": {"timestep": 0.002, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "acceleration", "kp": 400.0, "kd": 40.0, "ki": 800.0}},
        "reference": {"step": [0.5, 0.3]},
        "disturbances": [{"joint": "elbow", "value": 15.0, "start": 0.05, "end": 0.2}],
        "compensators": ["none", "daw"],
    }
    outcome = run_scenario(validate_scenario(doc, file="two_link.yaml"))
    path = write_recording(outcome, folder / RECORDING_FILE)
    return outcome, read_entities(path)


def test_arm_joints_rotate_by_q(arm):
    """Each revolute joint's transform is the rotation by q about its axis, after its origin."""
    outcome, entities = arm
    trace = outcome.result.traces["daw"]
    stride = view_stride(trace)
    q = trace.q[::stride]
    every = entities["/daw/scene/joints"]["rows"]  # the arm's joints in one entity, by child frame
    assert {r["Transform3D:child_frame"][0] for r in every} == {"daw/upper", "daw/fore"}
    for j, (joint, origin) in enumerate([("shoulder", 0.0), ("elbow", 0.3)]):
        child = "daw/upper" if joint == "shoulder" else "daw/fore"
        rows = [r for r in every if r["Transform3D:child_frame"][0] == child]
        sent = np.isin(sim_time_ns(trace.t[::stride]), [r["time"] for r in rows])
        assert sent.sum() == len(rows) > 10
        quat = np.array([r["Transform3D:quaternion"][0] for r in rows])  # x y z w
        np.testing.assert_allclose(quat[:, 1], np.sin(q[sent, j] / 2), atol=1e-6)
        np.testing.assert_allclose(quat[:, 3], np.cos(q[sent, j] / 2), atol=1e-6)
        np.testing.assert_allclose(quat[:, [0, 2]], 0.0, atol=1e-7)
        translation = np.array([r["Transform3D:translation"][0] for r in rows])
        np.testing.assert_allclose(translation, [[0, 0, origin]] * len(rows), atol=1e-7)
    # fixed: the URDF loader's static transform stays, nothing is sent over time for it
    assert not [r for r in every if r["Transform3D:child_frame"][0] not in ("daw/upper", "daw/fore")]


def test_arm_signals_per_joint_and_end_effector(arm):
    outcome, entities = arm
    trace = outcome.result.twin
    for j, joint in enumerate(["shoulder", "elbow"]):
        assert_follows(entities, f"unsaturated/{joint}/x_c", trace.t, trace.x_c[:, j])
        assert_follows(entities, f"unsaturated/{joint}/sat_u", trace.t, trace.sat_u[:, j])
    # the end effector is the deepest body frame, the tool 0.2 m past the elbow
    rows = entities["/unsaturated/scene/end_effector"]["rows"]
    sent = np.isin(sim_time_ns(trace.t[:: view_stride(trace)]), [r["time"] for r in rows])
    q1, q2 = trace.q[:: view_stride(trace), 0][sent], trace.q[:: view_stride(trace), 1][sent]
    expected_x = 0.3 * np.sin(q1) + 0.2 * np.sin(q1 + q2)
    expected_z = 0.3 * np.cos(q1) + 0.2 * np.cos(q1 + q2)
    points = np.array([r["Points3D:positions"][0] for r in rows])
    np.testing.assert_allclose(points[:, 0], expected_x, atol=1e-6)
    np.testing.assert_allclose(points[:, 2], expected_z, atol=1e-6)
    geometry = [e for e in entities if e.startswith("/unsaturated/two_link/visual_geometries/")]
    assert len(geometry) == 2


def test_arm_mesh_is_found_through_its_package(arm):
    """The package:// mesh reaches rerun's URDF loader by the path `dawr_mj.robot.meshes` resolved it to
    (a copy of the URDF names it), without touching the environment (ROS_PACKAGE_PATH)."""
    _, entities = arm
    meshes = [e for e in entities if "Asset3D:blob" in entities[e]["static"]]
    runs = ("none", "daw", "unsaturated")
    assert meshes == [f"/{run}/two_link/visual_geometries/fore/visual_0" for run in runs]
    for entity in meshes:
        assert bytes(entities[entity]["static"]["Asset3D:blob"][0]) == FOREARM_GLB
        assert entities[entity]["static"]["CoordinateFrame:frame"] == [entity.split("/")[1] + "/fore"]
    assert "ROS_PACKAGE_PATH" not in os.environ


def test_the_viewer_gets_each_meshs_light_copy(arm, tmp_path):
    """The embedded mesh is the light glTF copy of the URDF's STL (`dawr_mj.io.viewer_meshes`), the
    same bytes for every arm; without `light`, the URDF copy names the file itself."""
    from dawr_mj.io.recording.viewer_urdf import viewer_urdf

    outcome, entities = arm
    meshes = [entities[e]["static"] for e in entities if "Asset3D:blob" in entities[e]["static"]]
    assert {bytes(m["Asset3D:blob"][0]) for m in meshes} == {FOREARM_GLB} and FOREARM_GLB[:4] == b"glTF"
    assert {m["Asset3D:media_type"][0] for m in meshes} == {"model/gltf-binary"}
    exp = outcome.experiment
    for light in (True, False):
        with viewer_urdf(exp.plant.urdf, exp.meshes, light=light) as copy:
            names = [m.get("filename") for m in ElementTree.parse(copy).getroot().iter("mesh")]
        assert len(names) == 1 and names[0].endswith(".glb" if light else "fore.stl")


def test_arm_blueprint_has_a_tab_per_joint(arm):
    import rerun.blueprint as rrb

    from dawr_mj.io.recording import build_blueprint

    outcome, _ = arm
    blueprint = build_blueprint(RecordingLayout.of(outcome))
    right = blueprint.root_container.contents[1]
    assert isinstance(right, rrb.Tabs)
    assert [tab.name for tab in right.contents] == ["shoulder", "elbow"]


def test_measure_overhead_reports_both_times():
    outcome = paper_outcome("paper_position")
    cost = measure_overhead(outcome)
    assert cost.run_seconds > 0 and cost.recording_seconds > 0
    assert cost.ratio == pytest.approx((cost.run_seconds + cost.recording_seconds) / cost.run_seconds)
    assert cost.file_bytes > 100_000


@pytest.mark.parametrize(
    ("urdf", "frame"),
    [
        ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
        ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    ],
)
def test_end_effector_is_the_tool_frame_of_an_arm(urdf, frame):
    """The finger links of the panda hang deeper than its tool point; the name decides."""
    share = distribution("example-robot-data").locate_file("cmeel.prefix/share")
    robots = Path(share) / "example-robot-data" / "robots"
    model = pin.buildModelFromUrdf(str(robots / urdf))
    assert model.frames[end_effector_frame(model)].name == frame


def test_end_effector_falls_back_to_the_deepest_body():
    model = pin.buildModelFromUrdf(str(MODELS_DIR / "slider" / "slider.urdf"))
    assert model.frames[end_effector_frame(model)].name == "carriage"


def test_a_multi_joint_recording_opens_on_the_joint_that_saturates_longest():
    import rerun.blueprint as rrb

    from dawr_mj.io.recording import build_blueprint
    from dawr_mj.io.recording.layout import most_saturated
    from tests.io.figures.test_overlay import _trace

    t = np.linspace(0.0, 5.0, 200)
    trace = _trace("none", t, True, 1.0)  # u = 3 y clipped to +-2: both joints clamp at times
    held = dataclasses.replace(trace, sat_u=trace.sat_u.copy())
    held.sat_u[:, 0] = held.u[:, 0]  # the shoulder never clamps; the elbow does
    assert most_saturated({"none": held}, ("shoulder", "elbow")) == "elbow"
    free = dataclasses.replace(trace, sat_u=trace.u.copy())
    assert most_saturated({"none": free}, ("shoulder", "elbow")) is None

    def tabs(opening):
        layout = RecordingLayout(runs=("none", TWIN), joints=("shoulder", "elbow"),
                                 outputs=("shoulder", "elbow"), y_name="q", yd_name="q_d", has_wall=False,
                                 robot="r", opening=opening)
        right = build_blueprint(layout).root_container.contents[1]
        assert isinstance(right, rrb.Tabs)
        return right

    assert tabs("elbow").active_tab == rrb.Tabs(rrb.Spatial3DView(), active_tab=1).active_tab
    assert tabs(None).active_tab == rrb.Tabs(rrb.Spatial3DView(), active_tab=0).active_tab


def _rgba(rgb) -> int:
    """Rerun's packed colour, 0xRRGGBBAA."""
    r, g, b = rgb
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


def test_effort_limits_and_events_are_recorded(position):
    outcome, _, entities = position
    limit = float(outcome.experiment.plant.effort_limit[0])
    t_end = sim_time_ns(outcome.result.twin.t)[-1]
    for leaf, sign in (("upper", 1.0), ("lower", -1.0)):
        times, values = series(entities, f"limits/slider/{leaf}")  # flat, sent with u and sat(u)
        assert times[0] == 0 and times[-1] == t_end
        np.testing.assert_array_equal(values, sign * limit)
    events = entities["/events"]["rows"]
    assert [(r["time"], r["TextLog:text"][0]) for r in events] == [
        (1_000_000_000, "disturbance on: joint_force on slider"),
        (4_000_000_000, "disturbance off: joint_force on slider"),
    ]
    info = entities["/info"]["static"]["TextDocument:text"][0]
    assert "joint_force on slider on [1, 4) s" in info and "traces.parquet" in info
    # where the signals are: one entity per panel, a series per run
    assert "`slider/q`: every run's q and the `reference` q_d" in info and "`slider/x_aw/pos`" in info


def test_each_arm_is_tinted_with_its_runs_colour(position, arm):
    outcome, _, entities = position
    layout = RecordingLayout.of(outcome)
    tints = set()
    for run in layout.runs:
        visual = entities[f"/{run}/skill_assist_slider/visual_geometries/carriage/visual_0"]["static"]
        assert visual["Boxes3D:colors"] == [_rgba(layout.tint(run))]
        tints.add(layout.tint(run))
    assert len(tints) == len(layout.runs)
    arm_outcome, arm_entities = arm
    arm_layout = RecordingLayout.of(arm_outcome)
    for run in arm_layout.runs:  # a mesh: the tint multiplies the mesh's own colours
        mesh = arm_entities[f"/{run}/two_link/visual_geometries/fore/visual_0"]["static"]
        assert mesh["Asset3D:albedo_factor"] == [_rgba(arm_layout.tint(run))]


@pytest.mark.parametrize("case", ["position", "arm"])
def test_the_camera_sees_every_arm_whole(case, request):
    """Every frame of every arm, at every view sample, lies inside the eye's field of view (as high
    as FIELD_OF_VIEW, VIEW_ASPECT times as wide: the blueprint's 3D strip)."""
    from dawr_mj.io.recording.scene import FIELD_OF_VIEW, VIEW_ASPECT, SceneGeometry

    outcome = request.getfixturevalue(case)[0]
    traces = {**outcome.result.traces, TWIN: outcome.result.twin}
    scene = SceneGeometry.of(outcome, traces, view_period=VIEW_PERIOD)
    eye, target = scene.camera(len(traces))
    back = (eye - target) / np.linalg.norm(eye - target)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    model = outcome.experiment.model.model
    data = model.createData()
    for i, trace in enumerate(traces.values()):
        offset = np.array(scene.offset(i, len(traces)))
        for q in trace.q[:: view_stride(trace) * 10]:
            pin.framesForwardKinematics(model, data, q)
            for frame in data.oMf:
                c = frame.translation + offset - eye
                depth = -(c @ back)
                assert depth > 0
                assert abs(c @ right) / depth <= VIEW_ASPECT * np.tan(FIELD_OF_VIEW / 2)
                assert abs(c @ up) / depth <= np.tan(FIELD_OF_VIEW / 2)
    views = _views(outcome)
    assert views[0].class_identifier == "3D"


def test_a_tinted_copy_colours_every_visual_and_keeps_its_texture(tmp_path):
    """Each visual gets a material of its own with the tint (a robot-wide material of the old name
    would win over it) and keeps the texture its old material had; the loader reads every channel
    value back exactly."""
    from dawr_mj.io.recording.viewer_urdf import tinted

    urdf = tmp_path / "r.urdf"
    urdf.write_text(
        '<robot name="r"><material name="wood"><color rgba="0.5 0.3 0.1 1"/>'
        '<texture filename="/textures/wood.png"/></material>'
        '<link name="a"><visual><geometry><box size="1 1 1"/></geometry>'
        '<material name="wood"/></visual></link>'
        '<link name="b"><visual><geometry><box size="1 1 1"/></geometry></visual></link>'
        '<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>'
    )
    for rgb in [(0, 1, 2), (127, 128, 129), (253, 254, 255)]:
        copy = tinted(urdf, rgb, "run")
        root = ElementTree.parse(copy).getroot()
        materials = [v.find("material") for v in root.iter("visual")]
        names = {m.get("name") for m in materials}
        assert len(names) == 2 and "wood" not in names
        assert materials[0].find("texture").get("filename") == "/textures/wood.png"
        colours = {}
        for chunk in rr.urdf.UrdfTree.from_file_path(copy, entity_path_prefix="x").stream():
            batch = chunk.to_record_batch()
            if "Boxes3D:colors" in batch.schema.names:
                colours[chunk.entity_path] = batch.column("Boxes3D:colors").to_pylist()[0]
        assert list(colours.values()) == [[_rgba(rgb)]] * 2


@pytest.fixture(scope="module")
def push(tmp_path_factory):
    """panda_push cut short: 120 N on the hand on [0.2, 0.6) s, joint 6 at its limit meanwhile."""
    overrides = ["duration=0.9", "disturbances.0.start=0.2", "disturbances.0.end=0.6"]
    outcome = run_scenario(load_scenario(SCENARIOS / "panda_push.yaml", overrides))
    path = write_recording(outcome, tmp_path_factory.mktemp("push") / RECORDING_FILE)
    return outcome, path, read_entities(path)


def _view_samples(trace) -> tuple[np.ndarray, slice]:
    """The 3D scene's sample times [ns] and the slice of the trace's samples they are."""
    sample = slice(None, None, view_stride(trace))
    return sim_time_ns(trace.t[sample]), sample


def _latest(entity: dict, component: str, times: np.ndarray) -> list:
    """What a latest-at query of `component` returns at each of `times` [ns] ([] before any row)."""
    rows = [r for r in entity["rows"] if component in r]
    stamps = np.array([r["time"] for r in rows])
    index = np.searchsorted(stamps, times, side="right") - 1
    return [rows[i][component] if i >= 0 else [] for i in index]


@pytest.mark.slow  # the push fixture builds, runs and records a 7-joint arm: about 5 s
def test_the_push_is_an_arrow_onto_the_hand_only_while_it_acts(push):
    """Each run's arrow ends at the point of the hand the force acts on, points along the force,
    says it, and is drawn at the view samples inside the window only (an empty batch elsewhere)."""
    from dawr_mj.io.figures.palette import DISTURBANCE
    from dawr_mj.io.recording.scene import SceneGeometry

    outcome, _, entities = push
    traces = {**outcome.result.traces, TWIN: outcome.result.twin}
    scene = SceneGeometry.of(outcome, traces, view_period=VIEW_PERIOD)
    wrench = outcome.experiment.wrenches[0]
    frame = outcome.experiment.model.model.getFrameId(wrench.body)
    for run, trace in traces.items():
        entity = entities[f"/{run}/scene/push"]
        assert entity["static"]["Arrows3D:colors"] == [_rgba(DISTURBANCE)]
        times, sample = _view_samples(trace)
        origins = _latest(entity, "Arrows3D:origins", times)
        vectors = _latest(entity, "Arrows3D:vectors", times)
        labels = _latest(entity, "Arrows3D:labels", times)
        acting = (trace.t[sample] >= wrench.start - 1e-12) & (trace.t[sample] < wrench.end - 1e-12)
        assert acting.any() and not acting.all()
        assert [len(o) for o in origins] == [int(a) for a in acting], run
        # the arrow is sent again only where the arm was: it ends where the hand was then
        poses = held(*series_of_joints(entities, run, trace), times)
        for k in np.flatnonzero(acting):
            tip = np.array(origins[k][0]) + np.array(vectors[k][0])
            hand = scene.point_of(frame, np.asarray(wrench.point), poses[k][None, :])[0]
            np.testing.assert_allclose(tip, hand, atol=1e-5)
            direction = np.array(vectors[k][0]) / np.linalg.norm(vectors[k][0])
            np.testing.assert_allclose(direction, wrench.force / np.linalg.norm(wrench.force), atol=1e-6)
            assert labels[k] == ["push 120 N"]


def series_of_joints(entities, run, trace) -> tuple[np.ndarray, np.ndarray]:
    """The joint values the 3D view holds for `run` (rebuilt from the times its joint transforms
    were sent: each sent sample is the trace's own q there), as (times [ns], q rows)."""
    rows = entities[f"/{run}/scene/joints"]["rows"]
    stamps = np.unique([r["time"] for r in rows])
    full = sim_time_ns(trace.t)
    return stamps, trace.q[np.searchsorted(full, stamps)]


@pytest.mark.slow  # the push fixture builds, runs and records a 7-joint arm: about 5 s
def test_saturated_joints_are_marked_only_while_their_actuator_is_at_its_limit(push):
    """At every view sample a run's marks are the origins of exactly the joints with u != sat(u)
    there; the twin, which never saturates, has none."""
    from dawr_mj.io.recording.scene import SATURATED, SceneGeometry

    outcome, _, entities = push
    traces = {**outcome.result.traces, TWIN: outcome.result.twin}
    scene = SceneGeometry.of(outcome, traces, view_period=VIEW_PERIOD)
    assert f"/{TWIN}/scene/saturated" not in entities
    for run, trace in outcome.result.traces.items():
        entity = entities[f"/{run}/scene/saturated"]
        assert entity["static"]["Points3D:colors"] == [_rgba(SATURATED)]
        times, sample = _view_samples(trace)
        at_limit = trace.u[sample] != trace.sat_u[sample]
        assert at_limit.any() and not at_limit.all(), run
        marks = _latest(entity, "Points3D:positions", times)
        assert [len(m) for m in marks] == list(at_limit.sum(axis=1)), run
        poses = held(*series_of_joints(entities, run, trace), times)
        for k in np.flatnonzero(at_limit.any(axis=1)):
            origins = scene.joint_origins(poses[k][None, :])[0]
            np.testing.assert_allclose(marks[k], origins[at_limit[k]], atol=1e-5)


def test_every_panel_marks_the_disturbance_window_below_its_lines(position):
    """Each time-series entity has a bar over the window [start, end), under its lowest value (an
    effort panel's at -1.25 u_max, inside its axis), and its panel shows it."""
    outcome, _, entities = position
    window = outcome.experiment.scenario.disturbances[0]
    limit = float(outcome.experiment.plant.effort_limit[0])
    plotted = [e for e, entry in entities.items() if "Scalars:scalars" in str(entry["rows"][:1])
               and not e.endswith("/disturbance")]
    assert "/slider/q" in plotted and "/slider/effort" in plotted
    for entity in plotted:
        bar = entities[f"{entity}/disturbance"]
        assert [r["time"] for r in bar["rows"]] == list(sim_time_ns(np.array([window.start, window.end])))
        level = {v for r in bar["rows"] for v in r["Scalars:scalars"]}
        assert len(level) == 1, entity
        lowest = min(v for r in entities[entity]["rows"] for v in r["Scalars:scalars"])
        if entity == "/slider/effort":
            assert level == {-1.25 * limit}
        else:
            assert level.pop() < lowest, entity
        assert bar["static"]["SeriesLines:names"] == ["disturbance on: joint_force on slider"]
    for view in _views(outcome):
        if view.class_identifier == "TimeSeries":
            panels = [e for e in view.contents if not e.endswith("disturbance")]
            assert all(f"{e}/disturbance" in view.contents for e in panels), view.name


@pytest.mark.slow  # the push fixture builds, runs and records a 7-joint arm: about 5 s
def test_the_blueprint_gives_the_window_to_the_plots_and_selects_the_push(push):
    """Read back from the file: the blueprint and selection panels start collapsed, the time panel
    small, paused, on sim_time, with the disturbance window selected."""
    import rerun.blueprint as rrb

    _, path, _ = push
    reader = RrdReader(path)
    panels = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        if chunk.entity_path.endswith("_panel"):
            row = chunk.to_record_batch().to_pylist()[-1]
            fields = {k.split(":")[1]: v[0] for k, v in row.items() if ":" in k}
            panels.setdefault(chunk.entity_path, {}).update(fields)
    collapsed = rrb.components.PanelState.Collapsed.value
    assert panels["/blueprint_panel"]["state"] == collapsed
    assert panels["/selection_panel"]["state"] == collapsed
    assert panels["/time_panel"] == {
        "state": collapsed, "timeline": TIMELINE, "play_state": rrb.components.PlayState.Paused.value,
        "time_selection": {"min": 200_000_000, "max": 600_000_000},
    }


@pytest.mark.slow  # the push fixture builds, runs and records a 7-joint arm: about 5 s
def test_the_panels_say_their_units_and_only_the_output_shows_a_legend(push):
    """The output's panel names every run in its legend, in a right corner (the push starts on the
    left); the others hide theirs. An effort axis spans +-1.3 u_max, as the figures' do."""
    import rerun.blueprint as rrb

    from dawr_mj.io.recording import build_blueprint

    outcome, _, _ = push
    blueprint = build_blueprint(RecordingLayout.of(outcome))
    plots = blueprint.root_container.contents[1]
    assert plots.active_tab == rrb.Tabs(rrb.Spatial3DView(), active_tab=5).active_tab  # panda_joint6
    views = [v for v in _views(outcome) if v.class_identifier == "TimeSeries"]
    limit = float(outcome.experiment.plant.effort_limit[5])
    for view in views:
        if view.name.startswith("panda_joint6"):
            assert view.name.endswith(("[rad]", "[rad s]", "[rad/s]", "[N m]")), view.name
        legend = view.properties["PlotLegend"]
        shown = ": q vs q_d" in view.name  # each joint tab's output panel
        assert legend.visible.as_arrow_array().to_pylist() == [shown], view.name
        if shown:
            assert legend.corner.as_arrow_array().to_pylist() == [rrb.Corner2D.RightTop.value]
        if "u (pale)" in view.name and view.name.startswith("panda_joint6"):
            axis = view.properties["ScalarAxis"].range.as_arrow_array().to_pylist()
            assert axis == [[-1.3 * limit, 1.3 * limit]]
