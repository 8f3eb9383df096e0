"""Parameter sweeps: many runs of one scenario, on this machine or on a Ray cluster.

`run_sweep` turns a validated `SweepSpec` (see `dawr_mj.runners.sweep.spec`) into points, skips the points
already on disk when resuming, hands the rest in chunks to an executor (`dawr_mj.runners.sweep.executors`) and
streams every finished chunk into the results folder (`dawr_mj.runners.sweep.table`):

    DIR/results.parquet   the table, its rows in grid order (`SweepSpec.table_order`), then by
                          compensator; byte-identical for a spec
    DIR/summary.png       the spec's figure (one axis, or a `plot:` block)
    DIR/sweep.json        what was swept (spec, base scenario, fingerprint, points)
    DIR/timing.json       wall time, CPU time and throughput of the last invocation (not in the table)

A resume first checks the folder (`_claim`): a broken manifest, or a results file that is damaged,
another sweep's or without a fingerprint, is refused with one line per file before anything runs
or changes. The CLI turns SIGTERM into a stop like Ctrl-C's; the executor ends its workers then.

A point runs all compensators and the unsaturated twin together, and the points of a chunk that
differ only in parameters a batch carries per row (`dawr_mj.sim.row_batch`: friction, limits, masses,
gains) run as rows of one simulation, with the numbers each would have alone. A point that fails
validation (a `ScenarioError`), raises, or diverges becomes rows with that status and the message;
a law that fails mid-run (`dawr_mj.sim.law_calls`) is that law's `error` row alone. Nothing ends
the sweep. `plan_sweep` says what a sweep would run and about how
long it would take, without running it (`dawr-mj sweep --dry-run`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from tqdm import tqdm

from dawr_mj.analysis.margins import margins
from dawr_mj.analysis.metrics import METRICS
from dawr_mj.artifacts import read_regular, require_regular, require_writable, write_json
from dawr_mj.builders.rows import batch_key
from dawr_mj.conventions import TWIN
from dawr_mj.errors import DawrError, Problem, ScenarioError, SimulationDiverged
from dawr_mj.io.run_folder import folder_held
from dawr_mj.runners.run import run_experiments
from dawr_mj.runners.sweep.executors import default_workers, make_executor
from dawr_mj.runners.sweep.spec import MapSpec, Point, SweepJob, SweepSpec, prepare_job
from dawr_mj.runners.sweep.table import (
    CONDITION_11,
    ResultStore,
    TableLayout,
    axis_cell,
    axis_type,
    metric_columns,
)
from dawr_mj.sim.trace import trace_bytes
from dawr_mj.spec.schema import Scenario

MANIFEST = "sweep.json"
TIMING = "timing.json"
SUMMARY = "summary.png"
CHUNKS_PER_WORKER = 4
MAX_CHUNK = 64
BATCH_POINTS = 32
"""A chunk holds up to this many points even beyond CHUNKS_PER_WORKER chunks per worker: its points
are rows of one simulation, whose per-step cost is paid once for all of them."""
MIN_WAVES = 2
"""...as long as each worker still gets this many chunks: a first chunk is on disk (and a kill
loses less) well before the end."""
BATCH_TRACE_BYTES = 1 << 30
"""Largest traces [bytes] of one batched simulation; a chunk's points beyond it run as more batches."""
PILOT_STEPS = 2000
"""Plant steps of the base scenario that `plan_sweep` times to estimate a sweep's cost."""


class RunRow(NamedTuple):
    """One compensator's result at one point, as a worker returns it."""

    compensator: str
    """A compensator of the scenario, or `unsaturated` for the twin."""
    status: str
    """`ok`, `diverged` or `error`."""
    error: str | None
    """Why it diverged or failed; None when ok."""
    metrics: dict[str, float] | None
    """Metric column -> value; None for an error."""
    condition_11: bool | None = None
    """Whether the point's setup meets the paper's over-range condition (11) (`dawr_mj.analysis.margins`);
    None for an error."""


def _failed(labels: list[str], exc: Exception) -> list[RunRow]:
    """A point that could not run (a `ScenarioError`, a crash) or diverged as a whole: its rows."""
    message = str(exc) if isinstance(exc, DawrError) else f"{type(exc).__name__}: {exc}"
    status = "diverged" if isinstance(exc, SimulationDiverged) else "error"
    return [RunRow(label, status, message, None) for label in labels]


def _rows_of(outcome) -> list[RunRow]:
    """One point's rows from its outcome: every compensator's and the twin's metric vector."""
    names = outcome.output_names
    columns = metric_columns(names)
    over_range = margins(outcome.experiment).condition_11
    rows = []
    for label in [*outcome.result.traces, TWIN]:
        trace = outcome.result.twin if label == TWIN else outcome.result.traces[label]
        if trace.status == "failed":  # its law's failure, not a result: no metrics
            rows.append(RunRow(label, "error", trace.reason, None))
            continue
        values = outcome.metrics[label]
        # metric-major, output-minor: the order of `metric_columns`
        cells = [float(values[metric][j]) for metric in METRICS for j in range(len(names))]
        rows.append(RunRow(label, trace.status, trace.ended or None, dict(zip(columns, cells, strict=True)),
                           over_range))
    return rows


def run_points(job: SweepJob, points: list[Point]) -> list[list[RunRow]]:
    """Run points, each one's rows in order; every failure is caught and reported in its rows.

    Every point is built first; points whose builds share a `batch_key` run as rows of one
    simulation (`run.run_experiments`), in batches of at most `BATCH_TRACE_BYTES` of traces. Each
    row's numbers are those of its point run alone. A batch that raises is run again point by
    point, so that the failure is the failing point's alone.
    """
    from dawr_mj.builders.experiment import build

    labels = [*job.compensators, TWIN]
    rows: list[list[RunRow] | None] = [None] * len(points)
    groups: dict[str, list[tuple[int, Any]]] = {}
    for i, point in enumerate(points):
        try:
            experiment = build(job.scenario(point))
        except Exception as exc:  # a bad point: rows saying why, not the end of the sweep
            rows[i] = _failed(labels, exc)
            continue
        groups.setdefault(batch_key(experiment), []).append((i, experiment))
    for members in groups.values():
        for batch in _memory_batches(members, rows_per_point=len(labels), most=job.batch_points):
            for i, outcome_rows in _run_batch(job, batch, labels):
                rows[i] = outcome_rows
    return rows


def _run_batch(job: SweepJob, batch: list[tuple[int, Any]], labels: list[str]):
    try:
        outcomes = run_experiments([exp for _, exp in batch], compensators=list(job.compensators))
    except Exception as exc:  # noqa: BLE001 - attributed below, point by point
        if len(batch) > 1:
            return _point_by_point(job, batch, labels)
        return [(batch[0][0], _failed(labels, exc))]
    if len(batch) > 1 and any(outcome.failed() for outcome in outcomes):
        # a law fails on all the rows it runs in a batch: alone, each point's rows fail only by its own values
        return _point_by_point(job, batch, labels)
    return [(i, _rows_of(outcome)) for (i, _), outcome in zip(batch, outcomes, strict=True)]


def _point_by_point(job: SweepJob, batch: list[tuple[int, Any]], labels: list[str]):
    return [item for member in batch for item in _run_batch(job, [member], labels)]


def _memory_batches(members: list[tuple[int, Any]], *, rows_per_point: int,
                    most: int | None = None) -> list[list[tuple[int, Any]]]:
    """`members` cut into batches whose traces stay within `BATCH_TRACE_BYTES` (at least one
    point each: a point too large alone is refused by the loop's own memory check), of at most
    `most` points."""
    first = members[0][1]
    per_point = trace_bytes(first.steps, rows_per_point, first.model.nv, len(first.output.names),
                            measured=not first.scenario.sensing.is_exact)
    size = max(1, int(BATCH_TRACE_BYTES // max(per_point, 1)))
    size = size if most is None else min(size, most)
    return [members[i: i + size] for i in range(0, len(members), size)]


class ChunkResult(NamedTuple):
    """What a worker sends back for a chunk: the rows per point and the CPU time they took."""

    runs: list[tuple[Point, list[RunRow]]]
    cpu_seconds: float
    """The worker's CPU time for the chunk [s]: a throughput measure that other load on the
    machine barely changes (it goes to timing.json, never into the table)."""
    peak_rss_bytes: int = 0
    """The worker process's peak resident memory so far [bytes] (timing.json)."""


def run_chunk(job: SweepJob, points: list[Point]) -> ChunkResult:
    """The unit of work an executor ships (one Ray task, or one task of a local worker): several
    points, run as rows of as few simulations as they allow (`run_points`)."""
    start = time.process_time()
    runs = list(zip(points, run_points(job, points), strict=True))
    return ChunkResult(runs, time.process_time() - start, peak_rss_bytes())


def peak_rss_bytes() -> int:
    """This process's peak resident set size [bytes] (getrusage: kB on Linux, bytes on macOS; 0
    where there is no getrusage)."""
    try:
        import resource
    except ImportError:  # Windows
        return 0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


@dataclass(frozen=True)
class SweepReport:
    """What one `run_sweep` call did; `table` is the final results table (pyarrow)."""

    out: Path
    points: int
    """The points this call covered: the spec's, or its first `--limit`."""
    total: int
    """The spec's points."""
    ran: int
    resumed: int
    seconds: float
    statuses: dict[str, int]
    table: Any
    figure: Path | None

    @property
    def runs_per_second(self) -> float:
        return self.ran / self.seconds if self.seconds > 0 else math.nan

    def summary(self) -> str:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.statuses.items()))
        of = f" of {self.total}" if self.total != self.points else ""
        lines = [
            f"{self.points}{of} points ({self.resumed} already done, {self.ran} run in {self.seconds:.1f} s"
            + (f", {self.runs_per_second:.2f} runs/s" if self.ran else "") + ")",
            f"rows: {counts}",
            f"wrote {self.out / 'results.parquet'}",
        ]
        if self.figure is not None:
            lines.append(f"wrote {self.figure}")
        return "\n".join(lines)


def run_sweep(
    spec: SweepSpec,
    *,
    out: Path,
    executor: str = "local",
    workers: int | None = None,
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
    overrides: Sequence[str] = (),
    limit: int | None = None,
    batch: int | None = None,
) -> SweepReport:
    """Run every point of `spec` not yet in `out` (all of them unless `resume`); see the module doc.

    overrides: `--set key.path=value` lines for the base scenario (`prepare_job`); they are part
    of the fingerprint, so a folder is resumed only with the same ones. limit: only the first
    `limit` points in the spec's order; the table keeps every point of the spec on disk, so a
    later `resume` without it runs the rest and gives the table of the whole sweep. batch: at most
    this many points per batched simulation (1: every point its own, as before points became
    rows); the table is the same either way.
    """
    if workers is not None and workers < 1:
        raise ScenarioError([Problem("", "--workers", workers, "a positive number of worker processes")])
    if batch is not None and batch < 1:
        raise ScenarioError([Problem("", "--batch", batch, "a positive number of points per simulation")])
    _require_limit(limit)
    out = Path(out)
    pool = make_executor(executor, workers=workers, address=address)
    job = dataclasses.replace(prepare_job(spec, overrides), batch_points=batch)
    points = spec.points()
    store = result_store(spec, job, out)
    layout = store.layout
    with folder_held(out):  # while it runs, a run or another sweep into this folder is refused
        _claim(out, spec, job, points, store, resume=resume, overrides=overrides)

        done = store.done_points() if resume else set()
        selected = points[:limit]
        todo = [p for p in selected if p.id not in done]
        start = time.perf_counter()
        startup, slots, cpu, worker_peak = 0.0, workers, 0.0, 0
        if todo:
            with pool, tqdm(
                total=len(todo), unit="run", desc=spec.label, file=sys.stderr, disable=not progress,
                dynamic_ncols=True, smoothing=0.1,
            ) as bar:
                startup = time.perf_counter() - start
                for finished in pool.map_unordered(run_chunk, job, chunked(todo, pool.slots)):
                    store.write_part([row for point, runs in finished.runs
                                      for row in _table_rows(layout, point, runs)])
                    cpu += finished.cpu_seconds
                    worker_peak = max(worker_peak, finished.peak_rss_bytes)
                    bar.update(len(finished.runs))
                slots = pool.slots
        seconds = time.perf_counter() - start
        table = store.compact([points[i] for i in spec.table_order()], [*job.compensators, TWIN])
        figure = _figure(spec, job, table, out)
        write_json(out / TIMING, {
            "executor": executor, "workers": slots, "points_run": len(todo), "batch_points": batch,
            "seconds": seconds, "startup_seconds": startup,
            "runs_per_second": len(todo) / seconds if todo and seconds > 0 else None,
            "cpu_seconds_per_run": cpu / len(todo) if todo else None,
            "peak_rss_bytes": {"driver": peak_rss_bytes(), "worker": worker_peak or None},
        })
        return SweepReport(
            out=out, points=len(selected), total=len(points), ran=len(todo),
            resumed=len(selected) - len(todo), seconds=seconds,
            statuses=dict(Counter(table.column("status").to_pylist())), table=table, figure=figure,
        )


def result_store(spec: SweepSpec, job: SweepJob, out: Path) -> ResultStore:
    """The sweep's results folder `out`: its table layout (an axis column's type follows the
    spec's values) and the fingerprint every file in it must carry."""
    points = spec.points()
    axes = {key: axis_type([dict(p.overrides)[key] for p in points]) for key in spec.axis_keys}
    return ResultStore(Path(out), TableLayout(axes, job.output_names), job.fingerprint(spec.axis_keys))


def _require_limit(limit: int | None) -> None:
    if limit is not None and limit < 1:
        raise ScenarioError([Problem("", "--limit", limit, "a positive number of points")])


@dataclass(frozen=True)
class SweepPlan:
    """What a sweep would run (`plan_sweep`), and an estimate of its cost; nothing has run."""

    points: list[Point]
    """The points that would run, in the spec's order (index = position in it)."""
    total: int
    """The spec's points (more than `points` under a limit)."""
    labels: tuple[str, ...]
    """Each point's rows: the compensators and the twin."""
    steps: list[int]
    """(points,) plant steps of each point (0 where its duration or timestep is no number)."""
    build_seconds: float
    """[s] to validate and build the base scenario, timed once: each point pays it."""
    step_seconds: float
    """[s] per row and plant step, timed on the first `pilot_steps` of the base scenario, as rows of
    a batch of `pilot_points` copies of it."""
    pilot_steps: int
    workers: int
    pilot_points: int = 1
    """How many copies of the base the pilot ran as rows of one simulation: the points' batch size
    (`chunked`) where the spec's first and last points share a batch (`row_batch.batch_key`), else 1."""

    @property
    def seconds(self) -> float:
        """Estimated compute [s]: per point, build + steps x rows x the pilot's cost per row-step.
        The metrics (a few % of a run) and the workers' start-up are not in it."""
        rows = len(self.labels)
        return sum(self.build_seconds + steps * rows * self.step_seconds for steps in self.steps)

    def summary(self) -> str:
        width = len(str(max(len(self.points) - 1, 0)))
        lines = [f"{i:>{width}}  {p.id}  {'  '.join(p.set_lines())}" for i, p in enumerate(self.points)]
        of = f" of {self.total}" if self.total != len(self.points) else ""
        low, high = min(self.steps), max(self.steps)
        parallel = min(self.workers, len(self.points))
        lines += [
            f"{len(self.points)}{of} points, {len(self.labels)} rows each ({', '.join(self.labels)}), "
            f"{low if low == high else f'{low}-{high}'} plant steps per point",
            f"estimate: about {self.seconds:.2g} s of compute, about {self.seconds / parallel:.2g} s on "
            f"{parallel} worker{'s' if parallel > 1 else ''} (plus their start-up)",
            f"  from a pilot run here: {self.pilot_steps} plant steps of the base scenario"
            + (f" as {self.pilot_points} points in one batch" if self.pilot_points > 1 else "")
            + f" at {self.step_seconds * 1e6:.2g} us per row and step, {self.build_seconds:.2g} s to build "
            "it; nothing else was run or written",
        ]
        return "\n".join(lines)


def plan_sweep(spec: SweepSpec, *, overrides: Sequence[str] = (), limit: int | None = None,
               workers: int | None = None) -> SweepPlan:
    """The points `run_sweep` would run (under `limit`), and their estimated cost from a pilot: the
    base scenario (the spec's `set`, then `overrides`; no axis values) built once and simulated for
    min(its steps, PILOT_STEPS) plant steps, after a warm-up of two steps; where the spec's points
    batch (its first and last point share a `batch_key`), as copies in a batch of the size their
    chunks would have. A point's steps are its duration / plant.timestep (either may be an axis);
    other axes are taken to cost what the base does. Writes nothing."""
    from dawr_mj.builders.experiment import build
    from dawr_mj.builders.rows import simulate_points

    _require_limit(limit)
    job = prepare_job(spec, overrides)
    points = spec.points()
    start = time.perf_counter()
    base = build(job.scenario(Point.of([])))
    build_seconds = time.perf_counter() - start
    chosen = points[:limit]
    slots = workers or default_workers()
    copies = len(chunked(chosen, slots)[0]) if chosen and _batch(job, [chosen[0], chosen[-1]]) else 1
    pilot = min(base.steps, PILOT_STEPS)
    # first calls (numba's cache, allocations) are not timed
    simulate_points([dataclasses.replace(base, steps=2)] * copies)
    start = time.perf_counter()
    simulate_points([dataclasses.replace(base, steps=pilot)] * copies)
    labels = (*job.compensators, TWIN)
    step_seconds = (time.perf_counter() - start) / (pilot * len(labels) * copies)
    return SweepPlan(
        points=chosen, total=len(points), labels=labels,
        steps=[_steps(base.scenario, point) for point in chosen],
        build_seconds=build_seconds, step_seconds=step_seconds, pilot_steps=pilot,
        workers=slots, pilot_points=copies,
    )


def _batch(job: SweepJob, points: list[Point]) -> bool:
    """Whether `points` build and share one `batch_key` (rows of one simulation)."""
    from dawr_mj.builders.experiment import build

    try:
        return len({batch_key(build(job.scenario(point))) for point in points}) == 1
    except Exception:  # noqa: BLE001 - a point that does not build runs alone (as an error row)
        return False


def _steps(base: Scenario, point: Point) -> int:
    """The point's plant steps: duration / plant.timestep, from its axes where it sets them."""
    values = dict(point.overrides)
    duration = values.get("duration", base.duration)
    timestep = values.get("plant.timestep", base.plant.timestep)
    try:
        return max(0, round(duration / timestep))
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):  # a bad point: an error row, no run
        return 0


def chunked(points: list[Point], slots: int) -> list[list[Point]]:
    """About CHUNKS_PER_WORKER chunks per worker (few tasks to schedule, yet balanced at the end),
    larger where that leaves each worker at least MIN_WAVES chunks: up to BATCH_POINTS points, as
    a chunk's points are rows of one simulation; at most MAX_CHUNK."""
    slots = max(1, slots)
    size = math.ceil(len(points) / (CHUNKS_PER_WORKER * slots))
    size = max(size, min(BATCH_POINTS, math.ceil(len(points) / (MIN_WAVES * slots))))
    size = max(1, min(MAX_CHUNK, size))
    return [points[i: i + size] for i in range(0, len(points), size)]


def _table_rows(layout: TableLayout, point: Point, runs: list[RunRow]) -> list[dict]:
    axes = {key: axis_cell(value, layout.axes[key]) for key, value in point.overrides}
    return [
        {"point_id": point.id, **axes, "compensator": run.compensator, "status": run.status,
         "error": run.error, CONDITION_11: run.condition_11, **(run.metrics or {})}
        for run in runs
    ]


def _claim(out: Path, spec: SweepSpec, job: SweepJob, points: list[Point], store: ResultStore,
           *, resume: bool, overrides: Sequence[str]) -> None:
    """Refuse to mix sweeps in one folder, or to resume from files that are damaged or another
    sweep's (one problem per file, nothing changed on disk); record what this folder holds."""
    manifest = out / MANIFEST
    for name in (TIMING, SUMMARY):  # written at the end: a folder or a FIFO there is refused now
        require_regular(out / name, follow_links=False)
    if store.has_results() and not resume:
        raise ScenarioError([Problem(str(out), "--out", str(out),
                                     "a folder without sweep results (it has some: add --resume to "
                                     "continue that sweep, or choose another --out)")])
    if resume:
        problems = _manifest_problems(manifest, store.fingerprint) + store.problems()
        if problems:
            raise ScenarioError(problems)
    write_json(manifest, {
        "name": spec.label, "spec": str(spec.source), "scenario": job.base_file, "set": list(overrides),
        "fingerprint": store.fingerprint, "axes": spec.axis_keys, "compensators": list(job.compensators),
        "outputs": list(job.output_names), "points": len(points),
    })


def _manifest_problems(manifest: Path, fingerprint: str) -> list[Problem]:
    """The manifest of a folder to resume: absent is fine (every results file carries its own
    fingerprint), unreadable is a problem; another sweep's is raised at once (one line: the folder's
    files would each say so too)."""
    if not manifest.exists():
        return []
    try:
        document = json.loads(read_regular(manifest).decode("utf-8"))
    except ScenarioError as error:  # a FIFO, a folder: reading one would wait for ever, or fail
        return error.problems
    except ValueError as exc:  # empty, truncated, not UTF-8
        return [_damaged_manifest(manifest, f"not JSON: {exc}")]
    previous = document.get("fingerprint") if isinstance(document, dict) else None
    if not isinstance(previous, str):
        return [_damaged_manifest(manifest, "no 'fingerprint' in it")]
    if previous != fingerprint:
        raise ScenarioError([Problem(str(manifest), "fingerprint", previous,
                                     f"{fingerprint}: the base scenario, its 'set' overrides or --set, the "
                                     "compensators, the axes or the harness's metrics changed; start a new "
                                     "--out")])
    return []


def _damaged_manifest(manifest: Path, reason: str) -> Problem:
    return Problem(str(manifest), "", str(manifest),
                   f"damaged: not a sweep manifest ({reason}); delete it and --resume writes it anew "
                   "(each results file carries its own fingerprint)")


def _figure(spec: SweepSpec, job: SweepJob, table, out: Path) -> Path | None:
    from dawr_mj.runners.sweep.plot import plot_summary, summary_plot_spec

    plot = summary_plot_spec(spec, table)
    if plot is None:
        return None
    path = out / SUMMARY
    if isinstance(plot, MapSpec):
        from dawr_mj.runners.sweep.maps import plot_map

        plot_map(table, plot, path, units=_units(job), title=spec.description or spec.label)
        return path
    units, ranges = _units_and_ranges(job)
    plot_summary(table, plot, path, axes=spec.axis_keys, grid_axes=list(spec.grid), units=units,
                 title=spec.description or spec.label, ranges=ranges)
    return path


def _units(job: SweepJob) -> dict[str, str]:
    """Each metric column's unit, from the base scenario's outputs and joints (one build)."""
    return _units_and_ranges(job)[0]


def _units_and_ranges(job: SweepJob) -> tuple[dict[str, str], dict[str, float]]:
    """`column_units` and `output_ranges` of the base scenario (one build)."""
    from dawr_mj.builders.experiment import build
    from dawr_mj.runners.sweep.plot import column_units, output_ranges

    experiment = build(job.scenario(Point.of([])))
    return column_units(experiment), output_ranges(experiment)


def run_study(specs: list[SweepSpec], *, root: Path, figure: Path, workers: int | None = None,
              title: str = "", progress: bool = True) -> list[SweepReport]:
    """Run (or resume) one-axis sweeps into ROOT/NAME each and draw them side by side in `figure`
    (`sweep_plot.plot_study`): a robustness study, one effect per sweep."""
    from dawr_mj.runners.sweep.plot import plot_study, study_figure_format, summary_plot_spec

    study_figure_format(figure)  # the figure is checked before the sweeps run: they take minutes
    require_writable(figure)
    for spec in specs:
        if len(spec.axis_keys) != 1 or spec.plot is None:
            raise ScenarioError([Problem(spec.source, "grid", spec.axis_keys,
                                         "a study's sweeps have one axis and a plot: block each")])
    reports = [
        run_sweep(spec, out=Path(root) / spec.label, workers=workers, resume=True, progress=progress)
        for spec in specs
    ]
    units, ranges = _units_and_ranges(prepare_job(specs[0]))
    plot_study([(report.table, summary_plot_spec(spec, report.table)) for spec, report in zip(specs, reports,
               strict=True)], figure, title=title, units=units, ranges=ranges)
    return reports
