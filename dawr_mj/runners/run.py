"""One scenario end to end: build, simulate, compute metrics, write `metrics.json`."""

from __future__ import annotations

import hashlib
import importlib.metadata
import platform
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from dawr_mj.analysis.metrics import Judging, compute_metrics, default_band, overshoot_sides, release_index_of
from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.analysis.sensitivity import measure_sensitivity, perturbed_point
from dawr_mj.artifacts import write_atomic, write_json
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import simulate_points
from dawr_mj.conventions import TWIN
from dawr_mj.io.figures.options import DEFAULT_FIGURES, FigureOptions
from dawr_mj.io.locked_versions import lock_status
from dawr_mj.io.run_folder import RunFolder
from dawr_mj.runners.lifetime import die_with_parent
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.progress import Progress, announce
from dawr_mj.sim.trace import RunResult
from dawr_mj.spec.schema import Scenario


def run_scenario(
    scenario: Scenario, *, compensators: list[str] | None = None, progress: Progress | None = None,
    sensitivity: bool = False,
) -> ScenarioOutcome:
    """Build a validated scenario, simulate it and compute its metrics; nothing is written.

    compensators: the laws to run as saturated rows (names of `COMPENSATORS`, e.g. every built-in as
    `dawr-mj compare` does); default the scenario's own `compensators:` list. The unsaturated twin
    always runs beside them. progress: told the stages and the simulated time (`dawr_mj.sim.progress`).
    sensitivity: also run every row from a perturbed initial state, in the same batch, and
    measure how far each metric moves (`dawr_mj.analysis.sensitivity`): `.sensitivity`, else None. Off
    here by default (sweeps and the bench call this); `dawr-mj run` and `compare` measure it
    unless told `--no-sensitivity`, `dawr-mj check` always.
    Returns a `ScenarioOutcome`: `.result.traces[law]` and `.result.twin` (`Trace` arrays over
    time), `.metrics[law][metric]` ((m,) per output, the twin under "unsaturated"). Raises
    `ScenarioError` for what only the URDF can reveal (unknown joints, gains breaking Assumption
    1 or 2, ...) and `ModelParityError` (Pinocchio and MuJoCo disagree on M, C qd or G); a row
    that diverges raises nothing: its Trace ends early with `status == "diverged"`.
    """
    announce(progress, "build")
    return run_experiment(build(scenario), compensators=compensators, progress=progress,
                          sensitivity=sensitivity)


def run_experiment(
    experiment: Experiment, *, compensators: list[str] | None = None, progress: Progress | None = None,
    sensitivity: bool = False,
) -> ScenarioOutcome:
    """Simulate a built scenario (its compensators, or `compensators`) and compute the metrics;
    `progress` is told the simulated time, then the metrics' stage; `sensitivity` as for
    `run_scenario`."""
    return run_experiments([experiment], compensators=compensators, progress=progress,
                           sensitivity=sensitivity)[0]


def run_experiments(
    experiments: Sequence[Experiment], *, compensators: list[str] | None = None,
    progress: Progress | None = None, sensitivity: bool = False,
) -> list[ScenarioOutcome]:
    """`run_experiment` for several points at once: experiments with equal `row_batch.batch_key`s
    simulated as rows of one batch (`loop.simulate_points`), each then judged on its own. With
    `sensitivity`, each point's perturbed copy (`sensitivity.perturbed_point`) is one more point
    of the batch, judged as its point is."""
    points = list(experiments)
    if sensitivity:
        points += [perturbed_point(experiment) for experiment in experiments]
    results = simulate_points(points, compensators, progress=progress)
    announce(progress, "metrics")
    outcomes = []
    for p, experiment in enumerate(experiments):
        result = results[p]
        judging = judge(experiment, result)
        metrics = row_metrics(result, judging)
        measured = None
        if sensitivity:
            moved = len(experiments) + p  # the perturbed copy of point p
            perturbed = row_metrics(results[moved], judging)
            measured = measure_sensitivity(metrics, perturbed, points[moved].q0 - experiment.q0)
        outcomes.append(ScenarioOutcome(experiment, result, metrics, judging, sensitivity=measured))
    return outcomes


def row_metrics(result: RunResult, judging: Judging) -> dict[str, dict[str, np.ndarray]]:
    """Every row's metrics ((m,) per metric), each saturated row's and the twin's (under
    "unsaturated"), each against the result's own twin."""
    return {
        label: compute_metrics(trace, result.twin, judging)
        for label, trace in [*result.traces.items(), (TWIN, result.twin)]
    }


def judge(experiment: Experiment, result: RunResult) -> Judging:
    """How every row of this run is judged (`metrics.Judging`): the release, the settling band
    (`metrics.settling_band`, else `metrics.default_band`), the overshoot's side per output,
    taken from the saturated uncompensated row if it ran, else from the first saturated row (of
    those whose law did not fail and that recorded a sample, else the twin), the effort limits and
    the saturation policy a clamp is judged by, and the joints' ranges from the URDF
    (`RobotDescription.joint_range`), whether or not the plant enforces them."""
    scenario, output = experiment.scenario, experiment.output
    band = scenario.metrics.settling_band
    band = (
        np.full(len(output.names), band)
        if band is not None
        else default_band(experiment.reference.step, output.units)
    )
    # a failed law's row, or one that ended at once, says nothing of the scenario's release or side
    rows = {label: trace for label, trace in result.traces.items()
            if trace.status != "failed" and trace.t.size}
    reference = rows.get("none") or next(iter(rows.values()), result.twin)
    release = release_index_of(reference, result.release_time)
    windows = [(d.start, d.end) for d in [*experiment.disturbances, *experiment.wrenches]]
    joint_range = np.array(experiment.plant.robot_description().joint_range, dtype=float).reshape(-1, 2)
    limit = experiment.plant.effort_limit  # a clamp is u != sat(u), whatever the drives do to u
    policy = scenario.plant.saturation.policy
    side = overshoot_sides(reference, release, windows, limit, policy)
    return Judging(release, side, band, result.timestep, effort_limit=limit, joint_range=joint_range,
                   saturation=policy)


RUN_INFO_FILE = "run_info.json"
VERSIONED = ("dawr_mj", "mujoco", "pin", "example-robot-data", "numpy", "numba", "pydantic", "pyyaml",
             "matplotlib", "rerun-sdk")
"""The distributions whose versions `run_info.json` records: everything that shapes the numbers."""


def utc_now(moment: datetime | None = None) -> str:
    """`moment` (default: now), ISO 8601 in UTC, to the second."""
    return (moment or datetime.now(UTC)).astimezone(UTC).isoformat(timespec="seconds")


def run_info(scenario: Scenario, *, command: list[str], started: str, overrides: Sequence[str] = ()) -> dict:
    """What `run_info.json` holds: how a run came about, to reproduce it.

    The command line, the scenario file and its SHA-256, the `--set` overrides applied to it, the
    start and end times, the Python, platform and package versions, and whether those are the
    lock's (`locked_versions.lock_status`: which packages differ). Kept apart from metrics.json,
    which must depend on the scenario alone (two runs of one scenario give the same bytes).
    """
    source = Path(scenario.source) if scenario.source else None
    digest = hashlib.sha256(source.read_bytes()).hexdigest() if source and source.is_file() else None
    versions = {}
    for name in VERSIONED:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "source_sha256": digest,
        "overrides": list(overrides),
        "command": list(command),
        "started": started,
        "finished": utc_now(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "versions": versions,
        "lock": lock_status().as_json(),
    }


def planned_files(labels: Sequence[str], *, recording: bool = True, info: bool = True,
                  figures: FigureOptions = DEFAULT_FIGURES) -> list[str]:
    """The names `write_outputs` writes for saturated rows `labels`, in its order: to refuse,
    before a simulation, a folder whose own files a run would replace (`RunFolder.refuse_foreign`)."""
    from dawr_mj.io.report import REPORT_FILE
    from dawr_mj.io.rrd_file import RECORDING_FILE  # not io.recording: it imports rerun
    from dawr_mj.sim.tables import TRACES_FILE

    return ["metrics.json", TRACES_FILE, *figures.figure_names(labels), *([RUN_INFO_FILE] if info else []),
            *([RECORDING_FILE] if recording else []), REPORT_FILE]


def write_outputs(
    outcome: ScenarioOutcome,
    out_dir: Path | RunFolder,
    *,
    recording: bool = True,
    info: dict | None = None,
    progress: Progress | None = None,
    figures: FigureOptions = DEFAULT_FIGURES,
    figure_workers: int | None = 1,
) -> list[Path]:
    """Write metrics.json, traces.parquet (every row's trace, `dawr_mj.sim.tables`), the figures
    (overlay.png, COMP.png; `figures`: their joints, format and preset), if given `info` (see
    `run_info`) run_info.json, unless `recording` is False recording.rrd, and last report.html
    (the page that shows and links them, `dawr_mj.io.report`) into out_dir; `progress` is told each
    stage. Returns the files written. `figure_workers` > 1 (None: one per CPU): the figures are saved
    in that many forked processes while run_info.json and the recording are written
    (`dawr_mj.io.figures.background`; the command line's choice: a Python caller's process is not
    forked unless it asks).

    out_dir is a folder, or a `RunFolder` the caller holds (the CLI holds it from before the
    simulation). Either way the run owns the folder (`dawr_mj.io.run_folder`): the files are made in
    a staging folder and moved in only once every one is complete, so a failure or a crash
    part-way leaves out_dir as it was; the previous run's files this one does not write again are
    removed, a file the harness did not write is never touched (one at a name written here is
    refused: `OutputError`), and while it holds the folder another run into it is refused.
    """
    if not isinstance(out_dir, RunFolder):
        with RunFolder(out_dir) as folder:
            return write_outputs(outcome, folder, recording=recording, info=info, progress=progress,
                                 figures=figures, figure_workers=figure_workers)
    from dawr_mj.io.report import REPORT_FILE, write_report
    from dawr_mj.sim.tables import TRACES_FILE, traces_parquet

    folder = out_dir
    with folder.staged() as stage:
        write_json(stage / "metrics.json", outcome.metrics_document())
        written = [stage / "metrics.json"]
        announce(progress, TRACES_FILE)
        write_atomic(stage / TRACES_FILE, traces_parquet(outcome.result))
        written.append(stage / TRACES_FILE)
        announce(progress, f"figures ({len(outcome.result.traces) + 1} {figures.fmt.upper()})")
        from dawr_mj.io.figures.background import figures_in_background  # matplotlib (0.3 s or more)

        with figures_in_background(outcome.result, stage, effort_limit=outcome.experiment.plant.effort_limit,
                                   options=figures, workers=figure_workers,
                                   worker_start=die_with_parent) as figure_files:
            if info is not None:
                write_json(stage / RUN_INFO_FILE, info)
            if recording:
                from dawr_mj.io.recording import RECORDING_FILE, write_recording  # rerun: only if asked

                announce(progress, RECORDING_FILE)
                recorded = write_recording(outcome, stage / RECORDING_FILE)
                announce(progress, "figures (finishing)")  # the workers' figures, written meanwhile
        written += figure_files + ([stage / RUN_INFO_FILE] if info is not None else [])
        written += [recorded] if recording else []
        announce(progress, REPORT_FILE)
        names = [path.name for path in written]
        report = write_report(outcome, stage / REPORT_FILE, files=names, info=info, out_dir=folder.path)
        written.append(report)
    return [folder.path / path.name for path in written]
