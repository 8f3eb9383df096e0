"""`dawr-mj sweep` options: --set, --limit, --dry-run, and the table's order, through the real CLI."""

import json
import re

import pyarrow.parquet as pq
import pytest

from dawr_mj.runners.sweep.runner import plan_sweep, run_sweep
from dawr_mj.runners.sweep.spec import load_sweep
from tests.conftest import run_cli, run_cli_on_terminal
from tests.runners.sweep.test_runner import write_spec

# listed against the grain (descending values, daw before none): the table must not follow the listing
GRID = {"plant.friction.coulomb": [30.0, 20.0], "disturbances.0.value": [98.0, 80.0]}
KI = "controller.gains.ki=2000"


def _spec(folder, grid=GRID, **body):
    return write_spec(folder, {"compensators": ["daw", "none"], "grid": grid, **body})


def _rows(path):
    return pq.read_table(path / "results.parquet").to_pylist()


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The 2 x 2 sweep run whole by the CLI (2 workers): its spec and its folder."""
    folder = tmp_path_factory.mktemp("full")
    spec = _spec(folder)
    proc = run_cli("sweep", str(spec), "--out", str(folder / "out"), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    return spec, folder / "out"


@pytest.mark.slow
def test_the_table_follows_the_axes_then_the_compensators(full):
    _, out = full
    rows = _rows(out)
    keys = [(r["plant.friction.coulomb"], r["disturbances.0.value"], r["compensator"]) for r in rows]
    # first axis slowest, each axis ascending; compensators as the spec lists them, the twin last
    assert keys == [(c, d, comp) for c in (20.0, 30.0) for d in (80.0, 98.0)
                    for comp in ("daw", "none", "unsaturated")]
    assert all(r["status"] == "ok" for r in rows)


@pytest.mark.slow
def test_limit_then_resume_gives_the_table_of_the_whole_sweep(full, tmp_path):
    spec, reference = full
    out = tmp_path / "out"
    proc = run_cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--limit", "2")
    assert proc.returncode == 0, proc.stderr
    assert "2 of 4 points (0 already done, 2 run" in proc.stdout
    assert BAR not in proc.stderr  # stderr is a pipe here: no bar drawn into it
    # the first two points in the spec's order: coulomb 30 (listed first) with both disturbances
    assert [(r["plant.friction.coulomb"], r["disturbances.0.value"]) for r in _rows(out)][::3] == [
        (30.0, 80.0), (30.0, 98.0)]
    proc = run_cli("sweep", str(spec), "--out", str(out), "--workers", "1", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "4 points (2 already done, 2 run" in proc.stdout
    assert (out / "results.parquet").read_bytes() == (reference / "results.parquet").read_bytes()
    # a limit shortens what runs, it never drops finished points from the table
    proc = run_cli("sweep", str(spec), "--out", str(out), "--resume", "--limit", "1")
    assert proc.returncode == 0 and "1 of 4 points (1 already done, 0 run" in proc.stdout, proc.stderr
    assert (out / "results.parquet").read_bytes() == (reference / "results.parquet").read_bytes()


BAR = "%|"
"""What tqdm's bar of runs draws (`spec: 50%|#####     | 1/2 [...]`)."""


@pytest.mark.slow
def test_the_bar_of_runs_is_drawn_on_a_terminal_only_and_not_with_quiet(tmp_path):
    spec = _spec(tmp_path)
    shown = run_cli_on_terminal("sweep", str(spec), "--out", str(tmp_path / "shown"), "--workers", "1",
                                "--limit", "1")
    quiet = run_cli_on_terminal("sweep", str(spec), "--out", str(tmp_path / "quiet"), "--workers", "1",
                                "--limit", "1", "--quiet")
    assert shown.returncode == quiet.returncode == 0, shown.stderr + quiet.stderr
    assert BAR in shown.stderr and "1/1" in shown.stderr
    assert BAR not in quiet.stderr


@pytest.fixture(scope="module")
def with_set(full, tmp_path_factory):
    """The same sweep run by the CLI with `--set controller.gains.ki=2000`: its folder."""
    spec, _ = full
    out = tmp_path_factory.mktemp("with_set") / "out"
    proc = run_cli("sweep", str(spec), "--out", str(out), "--workers", "2", "--set", KI)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.slow
def test_set_changes_every_run_as_the_specs_own_set_would(full, with_set, tmp_path):
    _, reference = full
    plain, changed = _rows(reference), _rows(with_set)
    assert [r["compensator"] for r in changed] == [r["compensator"] for r in plain]
    assert all(a["overshoot"] != b["overshoot"] for a, b in zip(plain, changed, strict=True))
    in_spec = load_sweep(_spec(tmp_path, set={"duration": 5.0, "controller.gains.ki": 2000}))
    report = run_sweep(in_spec, out=tmp_path / "in_spec", workers=1, progress=False)
    assert (report.out / "results.parquet").read_bytes() == (with_set / "results.parquet").read_bytes()
    assert json.loads((with_set / "sweep.json").read_text())["set"] == [KI]


@pytest.mark.slow
def test_a_resume_must_repeat_the_set(full, with_set):
    spec, _ = full
    for other in ([], ["--set", "controller.gains.ki=3000"]):  # the fingerprint holds --set
        proc = run_cli("sweep", str(spec), "--out", str(with_set), "--resume", *other)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert "--set, the compensators, the axes or the harness's metrics changed" in proc.stderr
    proc = run_cli("sweep", str(spec), "--out", str(with_set), "--resume", "--set", KI)
    assert proc.returncode == 0 and "(4 already done, 0 run" in proc.stdout, proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("override", "section"), [
    ("disturbances.0.value=50", "grid"),
    ("plant.friction.viscous=40", "random.uniform"),
    ("plant.friction.coulomb.extra=1", "grid"),  # a field inside an axis's value
])
@pytest.mark.parametrize("dry", [[], ["--dry-run"]])
def test_set_on_an_axis_is_refused(tmp_path, override, section, dry):
    random = {"seed": 1, "n": 2, "uniform": {"plant.friction.viscous": [40.0, 50.0]}}
    spec = _spec(tmp_path, random=random)
    proc = run_cli("sweep", str(spec), "--out", str(tmp_path / "out"), "--set", override, *dry)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    axis = re.split(r"[=]|\.extra", override)[0]
    assert proc.stderr == (f"error: {spec}: field '--set': got '{override}'; a key that is not an axis: "
                           f"every point sets '{axis}' (under '{section}'), which would replace it; "
                           "drop the --set or the axis\n")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--limit", "0"], "dawr-mj sweep: error: argument --limit: got '0'; a positive whole number"),
    (["--limit", "x"], "dawr-mj sweep: error: argument --limit: got 'x'; a positive whole number"),
    (["--batch", "0"], "dawr-mj sweep: error: argument --batch: got '0'; a positive whole number"),
    (["--batch", "2.5"], "dawr-mj sweep: error: argument --batch: got '2.5'; a positive whole number"),
    (["--set", "nokey"], "field '--set': got 'nokey'; use the form key.path=value"),
])
def test_bad_option_values_are_one_line_and_exit_2(tmp_path, args, message):
    proc = run_cli("sweep", str(_spec(tmp_path)), "--out", str(tmp_path / "out"), *args)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    (line,) = [line for line in proc.stderr.splitlines() if "error" in line]  # argparse's usage aside
    assert line.endswith(message), proc.stderr
    assert not (tmp_path / "out").exists()


def test_dry_run_lists_the_points_and_an_estimate_and_writes_nothing(tmp_path):
    spec = _spec(tmp_path)
    out = tmp_path / "out"
    proc = run_cli("sweep", str(spec), "--out", str(out), "--dry-run", "--limit", "3",
                   "--set", "duration=4.5", "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    points = load_sweep(spec).points()[:3]
    values = [(30.0, 98.0), (30.0, 80.0), (20.0, 98.0)]  # the spec's order, not the table's
    assert lines[:3] == [f"{i}  {p.id}  plant.friction.coulomb={c}  disturbances.0.value={d}"
                         for i, (p, (c, d)) in enumerate(zip(points, values, strict=True))]
    assert lines[3] == "3 of 4 points, 3 rows each (daw, none, unsaturated), 4500 plant steps per point"
    estimate = re.fullmatch(r"estimate: about (\S+) s of compute, about (\S+) s on 2 workers \(plus their "
                            r"start-up\)", lines[4])
    assert estimate and 0 < float(estimate[2]) < float(estimate[1]) < 60, lines[4]
    assert re.fullmatch(r"  from a pilot run here: 2000 plant steps of the base scenario at \S+ us per row "
                        r"and step, \S+ s to build it; nothing else was run or written", lines[5]), lines[5]
    assert len(lines) == 6 and not out.exists()


def test_the_pilot_runs_points_that_batch_as_one_batch_of_a_chunks_size(tmp_path):
    grid = {"plant.friction.coulomb": {"start": 10.0, "stop": 40.0, "num": 24},
            "disturbances.0.value": [80.0, 98.0]}
    batching = load_sweep(_spec(tmp_path, grid=grid, set={"duration": 5.0}))
    plan = plan_sweep(batching, workers=1)
    assert plan.pilot_points == 24  # the first of two chunks: 48 points on one worker
    assert "as 24 points in one batch at" in plan.summary().splitlines()[-1]
    alone = load_sweep(_spec(tmp_path, grid={"sensing.delay": list(range(48))}, set={"duration": 5.0}))
    assert plan_sweep(alone, workers=1).pilot_points == 1  # a delay per point: no batch


def test_the_estimate_counts_each_points_steps(tmp_path):
    spec = load_sweep(_spec(tmp_path, grid={"duration": [4.0, 2.5], "controller.gains.kd": [400.0, 500.0]},
                            set={}))
    plan = plan_sweep(spec, workers=1)
    assert plan.steps == [4000, 4000, 2500, 2500] and plan.labels == ("daw", "none", "unsaturated")
    assert plan.seconds == pytest.approx(4 * plan.build_seconds + 13000 * 3 * plan.step_seconds)
    assert plan_sweep(spec, limit=1, workers=1).steps == [4000]


def test_table_order_sorts_numbers_keeps_listed_order_otherwise_and_samples_by_draw(tmp_path):
    spec = load_sweep(_spec(tmp_path, grid={"controller.gains.kd": [500.0, float("nan"), 400],
                                            "plant.friction.law": ["none", "eq4"]},
                            random={"seed": 0, "n": 2, "uniform": {"reference.step": [0.05, 0.15]}}))
    points = spec.points()
    listed = [(dict(p.overrides)["controller.gains.kd"], dict(p.overrides)["plant.friction.law"],
               dict(p.overrides)["reference.step"]) for p in points]
    draws = [step for _, _, step in listed[:2]]
    assert draws[0] > draws[1]  # this seed draws them descending: an order by value would swap them
    order = [listed[i] for i in spec.table_order()]
    kd = ["nan" if v != v else v for v, _, _ in order]
    assert kd == [400] * 4 + [500.0] * 4 + ["nan"] * 4  # ascending, NaN last
    assert [law for _, law, _ in order] == ["none", "none", "eq4", "eq4"] * 3  # as listed
    assert [step for _, _, step in order] == draws * 6  # draw order


@pytest.mark.slow
def test_a_two_axis_grid_with_a_plot_is_drawn_as_heatmaps(full, tmp_path):
    """The CLI's summary.png is `sweep_plot.summary_figure`'s heatmaps with the metrics' units:
    the same bytes as drawing the table here. The plot block is not part of the fingerprint, so
    the finished folder is resumed and only the figure is drawn."""
    import shutil

    from PIL import Image

    from dawr_mj.runners.sweep.plot import plot_summary
    from dawr_mj.runners.sweep.runner import SUMMARY
    from dawr_mj.runners.sweep.spec import PlotSpec

    _, reference = full
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    plot = {"x": "plant.friction.coulomb", "metrics": ["overshoot", "J"]}
    spec = _spec(tmp_path, plot=plot, description="two axes")
    proc = run_cli("sweep", str(spec), "--out", str(out), "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "(4 already done, 0 run" in proc.stdout and f"wrote {out / SUMMARY}" in proc.stdout
    drawn = tmp_path / "here.png"
    units = {"overshoot": "m", "J": "m^2 s^3"}
    plot_summary(pq.read_table(out / "results.parquet"), PlotSpec(**plot), drawn, axes=list(GRID),
                 grid_axes=list(GRID), units=units, title="two axes")
    assert (out / SUMMARY).read_bytes() == drawn.read_bytes()
    width, height = Image.open(drawn).size
    assert width > height  # compensators across, the two metrics down: not 2 stacked line panels
