"""Figures: PNG files of the promised pixel size, the same bytes for the same traces, written by
`run` and `compare`. (The grid, `--joints`, small multiples, formats and presets: test_figures_*.py.)"""

import dataclasses
import json
import struct

import numpy as np
import pytest

from dawr_mj.compensators import COMPENSATORS
from dawr_mj.io.figures.options import PRESETS
from dawr_mj.io.figures.overlay import BUCKETS, _envelope, write_figures
from dawr_mj.sim.trace import RunResult, Trace
from dawr_mj.spec.loading import validate_scenario
from tests.conftest import SCENARIOS, paper_document, paper_outcome, run_cli

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR", path
    return struct.unpack(">II", data[16:24])


@pytest.mark.slow
def test_paper_figures_are_pngs_of_the_promised_size_and_deterministic(tmp_path):
    outcome = paper_outcome("paper_position")
    limit = outcome.experiment.plant.effort_limit
    first = write_figures(outcome.result, tmp_path / "a", effort_limit=limit)
    assert [p.name for p in first] == ["overlay.png", "none.png", "daw.png"]
    assert PRESETS["screen"].figure_size(1, 3) == (8.0, 9.0)  # 100 dpi
    for path in first:
        assert _png_size(path) == (800, 900)
    second = write_figures(outcome.result, tmp_path / "b", effort_limit=limit)
    assert [p.read_bytes() for p in first] == [p.read_bytes() for p in second]
    assert not list((tmp_path / "a").glob(".*.tmp"))  # nothing left of the atomic writes


def _trace(label, t, saturated, scale):
    n = t.size
    y = np.stack([np.sin(t) * scale, np.cos(t) * scale], axis=1)
    u = 3.0 * y
    return Trace(
        label=label, saturated=saturated, t=t, q=y.copy(), qd=np.zeros((n, 2)), y=y, dy=np.zeros((n, 2)),
        y_d=np.zeros((n, 2)), x_c=0.1 * y, x_aw=np.zeros((n, 2, 2)), u=u, sat_u=np.clip(u, -2.0, 2.0),
        f_wall=np.zeros(n), d=np.zeros((n, 2)), output_names=["shoulder", "elbow"],
        joint_names=["shoulder", "elbow"],
    )


def test_a_column_per_output(tmp_path):
    t = np.linspace(0.0, 5.0, 200)
    result = RunResult(
        scenario=validate_scenario(paper_document()),  # for its name and disturbance window
        traces={"none": _trace("none", t, True, 1.0)}, twin=_trace("unsaturated", t, False, 0.5),
        release_time=None, timestep=t[1] - t[0],
    )
    paths = write_figures(result, tmp_path, effort_limit=np.array([2.0, 2.0]))
    assert [_png_size(p) for p in paths] == [(1600, 900), (1600, 900)]


def test_long_lines_keep_their_extremes_when_thinned():
    t = np.arange(100_000) * 1e-4
    v = np.sin(40 * t) + (np.arange(t.size) % 2)  # chattering, as u does on a stuck slider
    v[54_321] = 7.0  # one spike
    tt, vv = _envelope(t, v)
    assert tt.size == 2 * BUCKETS and np.all(np.diff(tt) >= 0)
    assert vv.max() == 7.0 and vv.min() == v.min()
    short = np.arange(10.0)
    assert _envelope(short, short)[1] is short


def _envelope_oracle(t, v):
    """The envelope written plainly: per bucket, the first minimum and first maximum, in order."""
    edges = np.linspace(0, t.size, BUCKETS + 1).astype(int)
    picks = []
    for start, stop in zip(edges[:-1], edges[1:], strict=True):
        chunk = v[start:stop]
        lo, hi = np.min(chunk), np.max(chunk)
        i, k = start + int(np.argmax(chunk == lo)), start + int(np.argmax(chunk == hi))
        picks += sorted((i, k))
    return t[picks], v[picks]


@pytest.mark.parametrize("n", [3001, 10_007, 100_000])
def test_the_envelope_picks_the_samples_the_plain_loop_picks(n):
    rng = np.random.default_rng(n)
    t = np.arange(n) * 1e-3
    v = np.round(rng.normal(size=n), 1)  # ties: the first of equal extremes is kept
    v[n // 3 : n // 3 + 40] = np.nan  # a NaN bucket (a diverged row's tail)
    v[n // 2] = np.inf
    for got, want in zip(_envelope(t, v), _envelope_oracle(t, v), strict=True):
        np.testing.assert_array_equal(got, want)


@pytest.mark.slow
def test_run_writes_the_figures_beside_metrics_json(cli_run):
    out, result = cli_run("run", str(SCENARIOS / "paper_position.yaml"), "--no-rerun")  # shared: test_cli
    assert result.returncode == 0, result.stderr
    for name in ("metrics.json", "overlay.png", "none.png", "daw.png"):
        assert f"wrote {out / name}" in result.stdout
    assert _png_size(out / "overlay.png") == (800, 900)


@pytest.mark.slow
def test_compare_runs_every_compensator_with_the_scenarios_parameters(tmp_path):
    result = run_cli(
        "compare", str(SCENARIOS / "paper_position.yaml"), "--out", str(tmp_path),
        "--set", "compensators=[none, {name: clamp, limit: 0.01}]",
    )
    assert result.returncode == 0, result.stderr
    table = result.stdout.splitlines()
    header = next(i for i, line in enumerate(table) if line.startswith("law "))
    laws = list(COMPENSATORS)  # every built-in: none, daw, conditional, backcalc, clamp, ...
    rows = [line.split()[0] for line in table[header + 3:header + 5 + len(laws)] if not line.startswith("-")]
    assert rows == [*laws, "unsaturated"]  # the headline: units, a rule, the laws, a rule, the twin
    j = {line.split()[0]: line.split()[2] for line in table[header + 3:header + 4 + len(laws)]}
    # daw's and mraw's J are round-off zeros beside none's (Theorem 1): they tie for the best
    assert j["daw"].endswith("*") and j["mraw"].endswith("*") and float(j["daw"].rstrip("*")) < 1e-20
    doc = json.loads((tmp_path / "metrics.json").read_text())
    assert list(doc["compensators"]) == laws
    assert doc["compensators"]["clamp"]["peak_abs_xc"] == pytest.approx(0.01, rel=1e-12)  # --set's limit
    for name in laws:
        assert _png_size(tmp_path / f"{name}.png") == (800, 900)
    # y, x_c and one effort panel per law (small multiples), each 300 px
    assert _png_size(tmp_path / "overlay.png") == (800, 300 * (2 + len(laws)))


def test_compare_bad_set_is_bad_input(tmp_path):
    result = run_cli("compare", str(SCENARIOS / "paper_position.yaml"), "--set", "compensators=[pid]")
    assert result.returncode == 2
    assert "field 'compensators.0': got 'pid'; a compensator name, one of: none, daw" in result.stderr
    assert "Traceback" not in result.stderr


def _result(traces: dict, twin):
    t = twin.t
    return RunResult(scenario=validate_scenario(paper_document()), traces=traces, twin=twin,
                     release_time=None, timestep=t[1] - t[0])


def _with_units(trace):
    return dataclasses.replace(trace, output_units=["m", "rad"], joint_units=["m", "rad"])


def test_every_axis_has_its_unit_and_the_effort_panel_says_what_its_lines_are():
    from dawr_mj.io.figures.overlay import _draw

    t = np.linspace(0.0, 5.0, 200)
    result = _result({"none": _with_units(_trace("none", t, True, 1.0))},
                     _with_units(_trace("unsaturated", t, False, 0.5)))
    fig = _draw(result, list(result.traces.values()), "none", np.array([2.0, 2.0]))
    labels = {ax.get_label(): ax.get_ylabel() for ax in fig.axes}
    # in words, with units; the cells' titles name the outputs
    assert labels["y.0"] == "position\n$y$ [m]" and labels["y.1"] == "angle\n$y$ [rad]"
    assert labels["x_c.0"] == "integrator\n$x_c$ [m s]"
    assert labels["x_c.1"] == "integrator\n$x_c$ [rad s]"
    assert labels["u.0"] == "effort\n$u$ [N]" and labels["u.1"] == "effort\n$u$ [N m]"
    assert {ax.get_xlabel() for ax in fig.axes} - {""} == {"time $t$ [s]"}
    assert [ax.get_title() for ax in fig.axes if ax.get_title()] == ["shoulder", "elbow"]
    (legend,) = fig.legends  # one legend for the figure, its effort entries among the laws'
    entries = [text.get_text() for text in legend.get_texts()]
    assert entries[-4:] == ["$u$ commanded", "sat$(u)$ applied", "effort limit", "disturbance"]


def test_a_scenarios_figures_share_the_overlays_y_limits_and_name_the_laws_drawn():
    from dawr_mj.io.figures.overlay import draw_figures

    t = np.linspace(0.0, 5.0, 200)
    result = _result({"none": _trace("none", t, True, 3.0), "daw": _trace("daw", t, True, 0.2)},
                     _trace("unsaturated", t, False, 0.5))
    figures = draw_figures(result, effort_limit=np.array([2.0, 2.0]))
    assert list(figures) == ["overlay", "none", "daw"]
    assert figures["overlay"].legends[0].get_title().get_text() == "paper_position (none, daw)"
    assert figures["none"].legends[0].get_title().get_text() == "paper_position (none)"
    limits = {name: {ax.get_label(): ax.get_ylim() for ax in fig.axes if "." in ax.get_label()}
              for name, fig in figures.items()}
    assert len(limits["overlay"]) == 6  # 3 panels x 2 outputs
    # daw swings 15 times less than none, yet its panels keep the overlay's (none's) range
    assert limits["daw"] == limits["none"] == limits["overlay"]


def test_a_law_whose_x_c_is_the_twins_says_so_where_the_lines_coincide():
    from dawr_mj.io.figures.overlay import _draw

    t = np.linspace(0.0, 5.0, 200)
    twin = _trace("unsaturated", t, False, 0.5)
    same = dataclasses.replace(_trace("daw", t, True, 1.0), x_c=twin.x_c.copy())
    other = _trace("none", t, True, 1.0)
    notes = {}
    for trace in (same, other):
        fig = _draw(_result({trace.label: trace}, twin), [trace], trace.label, None)
        notes[trace.label] = [text.get_text() for ax in fig.axes if ax.get_label().startswith("x_c")
                              for text in ax.texts]
    assert all("= twin's (Theorem 1)" in note for note in notes["daw"])
    assert len(notes["daw"]) == 2 and notes["none"] == []


def test_the_effort_axis_spans_1_3_limits_and_notes_where_u_peaks_beyond_it():
    from dawr_mj.io.figures.overlay import EFFORT_SPAN, _draw

    t = np.linspace(0.0, 5.0, 200)
    wild, tame = _with_units(_trace("none", t, True, 10.0)), _with_units(_trace("daw", t, True, 0.5))
    result = _result({"none": wild, "daw": tame}, _with_units(_trace("unsaturated", t, False, 0.5)))
    fig = _draw(result, list(result.traces.values()), "none, daw", np.array([2.0, 2.0]))
    for ax in (ax for ax in fig.axes if ax.get_label().startswith("u.")):
        assert ax.get_ylim() == pytest.approx((-EFFORT_SPAN * 2.0, EFFORT_SPAN * 2.0))
        notes = [text.get_text() for text in ax.texts]
        assert len(notes) == 1 and notes[0].startswith("none: $u$ peak ")  # daw stays inside
    shoulder = [text.get_text() for ax in fig.axes if ax.get_label() == "u.0" for text in ax.texts][0]
    k = int(np.argmax(np.abs(wild.u[:, 0])))
    assert shoulder == f"none: $u$ peak {wild.u[k, 0]:.3g} N, {t[k]:.3g} s"


def test_the_legend_draws_the_reference_dotted_the_twin_dash_dot_and_u_as_its_panels_do():
    from matplotlib.colors import to_rgba

    from dawr_mj.io.figures.overlay import TWIN_NAME, _draw

    t = np.linspace(0.0, 5.0, 200)
    result = _result({"daw": _trace("daw", t, True, 1.0)}, _trace("unsaturated", t, False, 0.5))
    fig = _draw(result, [result.traces["daw"]], "daw", np.array([2.0, 2.0]))
    (legend,) = fig.legends
    entries = dict(zip([text.get_text() for text in legend.get_texts()], legend.legend_handles, strict=True))
    assert entries["reference $y_d$"].get_linestyle() == ":"  # the paper's dotted reference
    assert entries[TWIN_NAME].get_linestyle() == "-."
    y_panel = next(ax for ax in fig.axes if ax.get_label() == "y.0")
    styles = {line.get_label(): line.get_linestyle() for line in y_panel.get_lines()}
    assert styles["unsaturated"] == "-." and styles["daw"] == "-" and ":" in styles.values()
    u_panel = next(ax for ax in fig.axes if ax.get_label() == "u.0")
    (band,) = u_panel.collections  # u commanded: a band, and its swatch a patch of the same colour
    swatch = entries["$u$ commanded"]
    assert to_rgba(swatch.get_facecolor()) == pytest.approx(to_rgba(band.get_facecolor()[0]))
    applied = next(line for line in u_panel.get_lines() if line.get_linestyle() == "-")
    assert swatch.get_facecolor()[:3] == pytest.approx(to_rgba(applied.get_color())[:3])
    line = entries["sat$(u)$ applied"]
    assert (line.get_color(), line.get_linestyle(), line.get_marker()) == (
        applied.get_color(), applied.get_linestyle(), applied.get_marker())
