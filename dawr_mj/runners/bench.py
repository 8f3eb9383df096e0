"""`dawr-mj bench`: the closed loop's cost per step against the compiled floor, in one process.

The floor is the least the loop cannot avoid per row and plant step: one `mujoco.mj_step` and one
Pinocchio `rnea` (the computed torque), on the same model. It is each workload's own plant,
compiled with `compile_plant(exp.plant, saturated=True)` (with a wall, its contact included) and
stepped from the experiment's `q0`; the computed torque `rnea(q, qd, 0)` is written to `ctrl`, and
with a wall a constant push of `WALL_PUSH` newtons into it (`J(q0)^T f`) keeps the contact closed.

Timing is interleaved: after one warm-up call of each, the floor and the loop under test take
turns (floor, single, floor, batch, floor, single, ...), `repeats` rounds, and medians are taken;
the ratios are between medians of one run of this command, so that they hold while the load of
this shared machine changes (absolute times mean little).

Each entry of `workloads` (`joint`: `scenarios/bench_panda.yaml`, the 7-DOF Panda; `wall_force`:
`scenarios/paper_force.yaml`, the paper's 1-DOF slider pressing its wall at 0.1 ms; `task_force`:
`scenarios/panda_force_wall.yaml`, the Panda pressing a wall in task space) holds, for the first
`steps` plant steps of its scenario:

- `floor_us`: the floor per plant-step;
- `single_ratio`: one saturated DAW row and its unsaturated twin (two plant-steps per time
  step), time per plant-step / floor; `single_step_ratio` is the same per time step;
- `batch_ratio`: a batch of `batch` rows (`batch - 1` DAW rows and the twin), time per run-step
  / floor;
- the times in us, `targets` (`single_ratio` <= 2.5, `batch_ratio` <= 1.5, each with `met`),
  the `overrides` applied to its scenario (`WORKLOAD_OVERRIDES`) and the DAW row's
  `saturated_fraction` in the timed window.

The top-level `floor_us`, `single_ratio`, `batch_ratio` and their times are the `joint` workload's.
`scaling` is the cost by joint count and batch size (each arm against its own floor),
`mujoco_batch` MuJoCo's `mujoco.batch.Batch` against a per-row `mj_step` loop (`mujoco_stepping`),
`recording` the recording's cost in process, `sweeps` the throughput of whole sweeps with one
simulation per point and with points as rows of one (`sweep_throughput`), `end_to_end` wall times
of whole commands in fresh processes. The plain one-row loop is not timed here (no
`reference_ratio`): it is a test oracle (`tests/oracle_loop.py`), not a loop the package runs.

The loop under test is `dawr_mj.sim.loop.run_rows`, the one every command runs.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import mujoco.batch
import numpy as np
import pinocchio as pin

from dawr_mj.analysis.metrics import clamped_steps
from dawr_mj.builders.experiment import build
from dawr_mj.builders.rows import rows_of
from dawr_mj.conventions import TWIN
from dawr_mj.plant.mujoco_plant import Plant, compile_plant
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.loop import run_rows
from dawr_mj.sim.progress import Progress, announce
from dawr_mj.sim.trace import Trace
from dawr_mj.spec.documents import read_yaml
from dawr_mj.spec.loading import load_scenario, validate_scenario

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
DEFAULT_SCENARIO = SCENARIOS / "bench_panda.yaml"
WORKLOADS = {
    "joint": DEFAULT_SCENARIO,
    "wall_force": SCENARIOS / "paper_force.yaml",
    "task_force": SCENARIOS / "panda_force_wall.yaml",
}
WORKLOAD_OVERRIDES = {"wall_force": ("disturbances.0.start=0.05",)}
"""Moves a workload's saturation into the timed window: the slider's 98 N push starts at 1 s, after
the first 2000 steps of 0.1 ms, so without this nothing would clamp there (no M^-1 solves)."""
TARGETS = {"single_ratio": 2.5, "batch_ratio": 1.5}
COMPARE_TARGET = 3.0  # `compare paper_force` / `compare paper_position`, wall time
SWEEPS = {
    "uncertainty_position": (SCENARIOS / "sweeps" / "uncertainty_position.yaml", 5.0),
    "uncertainty_lugre": (SCENARIOS / "sweeps" / "uncertainty_lugre.yaml", 10.0),
}
"""The sweeps whose throughput `sweep_throughput` measures, each with its target: points/s with
points as rows of one simulation over points/s with one simulation per point, on one worker."""
RECORDING_OVERHEAD_TARGET = 0.10  # writing panda_push's recording / its simulation, in one process
RECORDING_BYTES_TARGET = 10e6  # [bytes] panda_push's recording.rrd
WALL_PUSH = 10.0  # [N] into the wall, in the floor and in the MuJoCo stepping comparison
FLOOR = "mj_step + rnea"


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much the bench runs; `FULL` and `QUICK` are the command's, tests pass smaller ones."""

    steps: int = 2000  # plant steps of each workload's timed runs
    repeats: int = 5  # interleaved rounds; medians
    batch: int = 16
    scaling_dofs: tuple[int, ...] = (1, 2, 6, 7)
    scaling_batches: tuple[int, ...] = (1, 4, 16, 64)
    scaling_steps: int = 1000
    mujoco_rows: tuple[int, ...] = (2, 16, 64)
    mujoco_steps: int = 1000
    end_to_end_repeats: int = 3
    overrides: tuple[str, ...] = ()  # `--set` for the recording's and end-to-end runs' scenarios
    sweep_workers: tuple[int, ...] = (1, 2)
    sweep_rounds: int = 2  # interleaved rounds of the sweep throughput; medians
    sweep_limit: int | None = None  # the sweeps' first N points only (tests); None: every point
    sweep_set: tuple[str, ...] = ()  # `--set` for the sweeps' base scenario (tests)


FULL = Sizes()
QUICK = Sizes(steps=500, repeats=3)


def interleaved_medians(
    schedule: Sequence[tuple[str, Callable[[], object]]], repeats: int, *, warmup: bool = True
) -> dict[str, float]:
    """Median seconds per name of `schedule`'s callables, timed in turn.

    With `warmup`, each name's callable runs once first (JIT compilation, caches, first touch of
    buffers); then `repeats` rounds each run the whole schedule in its order. A name listed
    several times (the floor between loops) pools its samples.
    """
    if warmup:
        for fn in dict(schedule).values():
            fn()
    samples: dict[str, list[float]] = {name: [] for name, _ in schedule}
    for _ in range(repeats):
        for name, fn in schedule:
            start = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - start)
    return {name: statistics.median(s) for name, s in samples.items()}


def _reset(model: mujoco.MjModel, data: mujoco.MjData, q0: np.ndarray) -> None:
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)


def _wall_push(model: mujoco.MjModel, exp: Experiment) -> np.ndarray:
    """(nv,) J(q0)^T f: `WALL_PUSH` newtons at the contact sphere's centre, into the wall."""
    wall = exp.plant.wall
    if wall is None:
        return np.zeros(model.nv)
    data = mujoco.MjData(model)
    _reset(model, data, exp.q0)
    body = model.body(wall.body).id
    centre = data.xpos[body] + data.xmat[body].reshape(3, 3) @ wall.sphere_center
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, centre, body)
    return jacp.T @ (-WALL_PUSH * np.asarray(wall.normal, dtype=float))


def _hold(model: mujoco.MjModel, exp: Experiment) -> np.ndarray:
    """(nu,) the computed torque at rest in q0 and the wall push: the arm stays, the contact closes."""
    pm, pd = exp.model.model, exp.model.data
    zero = np.zeros(model.nv)
    return pin.rnea(pm, pd, np.asarray(exp.q0, dtype=float), zero, zero) + _wall_push(model, exp)


class Floor:
    """The floor of `exp` for `steps` plant steps; each call runs them from `q0` (see the module)."""

    def __init__(self, exp: Experiment, steps: int):
        self.exp, self.steps = exp, steps
        self.model = compile_plant(exp.plant, saturated=True)
        self.data = mujoco.MjData(self.model)
        self.push = _wall_push(self.model, exp)

    def __call__(self) -> None:
        model, data, push = self.model, self.data, self.push
        pm, pd = self.exp.model.model, self.exp.model.data
        _reset(model, data, self.exp.q0)
        ctrl, qpos, qvel = data.ctrl, data.qpos, data.qvel
        zero = np.zeros(model.nv)
        for _ in range(self.steps):
            np.add(pin.rnea(pm, pd, qpos, qvel, zero), push, out=ctrl)
            mujoco.mj_step(model, data)


def _with_steps(exp: Experiment, steps: int) -> Experiment:
    """The same experiment cut to `steps` plant steps."""
    return dataclasses.replace(exp, steps=steps)


def _batch_rows(batch: int) -> tuple[list[str], list[bool]]:
    """`batch - 1` DAW rows and the twin; a batch of 1 is one DAW row alone."""
    if batch == 1:
        return ["daw"], [True]
    return ["daw"] * (batch - 1) + [TWIN], [True] * (batch - 1) + [False]


def _saturated_fraction(trace: Trace, effort_limit: np.ndarray) -> float:
    """Fraction of the steps in which some actuator of the row clamped (as the metrics count it)."""
    if not len(trace.u):
        return 0.0
    return float(clamped_steps(trace, effort_limit).any(axis=1).mean())


def _targets(values: dict[str, float], targets: dict[str, float]) -> dict[str, dict]:
    return {key: {"max": limit, "met": bool(values[key] <= limit)} for key, limit in targets.items()}


def workload(
    scenario: Path, *, steps: int, repeats: int, batch: int, overrides: tuple[str, ...] = ()
) -> dict:
    """One workload's entry: its floor and the loop under test, timed interleaved."""
    exp = _with_steps(build(load_scenario(scenario, list(overrides))), steps)
    floor = Floor(exp, steps)
    single_rows, batch_rows = _batch_rows(2), _batch_rows(batch)
    last: list[list[Trace]] = []

    def single() -> None:
        last[:] = [run_rows(rows_of(exp, *single_rows))]

    def batched() -> None:
        run_rows(rows_of(exp, *batch_rows))

    medians = interleaved_medians(
        [("floor", floor), ("single", single), ("floor", floor), ("batch", batched)], repeats
    )
    floor_s, single_s, batch_s = (medians[key] / steps for key in ("floor", "single", "batch"))
    us = 1e6
    ratios = {"single_ratio": single_s / 2 / floor_s, "batch_ratio": batch_s / batch / floor_s}
    return {
        "scenario": str(scenario),
        "overrides": list(overrides),
        "robot_dof": exp.model.nv,
        "timestep": exp.timestep,
        "steps": steps,
        "simulated_s": steps * exp.timestep,
        "repeats": repeats,
        "batch": batch,
        "floor": FLOOR,
        "saturated_fraction": _saturated_fraction(last[0][0], exp.plant.effort_limit),
        "floor_us": floor_s * us,
        "single_us_per_step": single_s * us,
        "single_us_per_plant_step": single_s / 2 * us,
        "single_ratio": ratios["single_ratio"],
        "single_step_ratio": single_s / floor_s,
        "batch_us_per_run_step": batch_s / batch * us,
        "batch_ratio": ratios["batch_ratio"],
        "targets": _targets(ratios, TARGETS),
    }


def measure(sizes: Sizes = FULL, *, progress: Progress | None = None) -> dict:
    """The `joint` workload's keys at the top level, and `workloads` with all three; `progress`
    is told each workload as it starts."""
    workloads = {}
    for name, path in WORKLOADS.items():
        announce(progress, f"workload {name} ({path.name}, {sizes.repeats} rounds of {sizes.steps} steps)")
        workloads[name] = workload(
            path,
            steps=sizes.steps,
            repeats=sizes.repeats,
            batch=sizes.batch,
            overrides=WORKLOAD_OVERRIDES.get(name, ()),
        )
    return {**workloads["joint"], "workloads": workloads}


def _panda_with(dof: int, scenario: Path) -> Experiment:
    """The bench scenario's Panda with all but its first `dof` joints locked at their start."""
    doc = read_yaml(scenario)
    q0 = list(doc["robot"]["initial_q"])
    doc["robot"]["locked"] = {f"panda_joint{j + 1}": q0[j] for j in range(dof, 7)}
    doc["robot"]["locked"].update({"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    doc["robot"]["initial_q"] = q0[:dof]
    for move in doc["reference"]["moves"]:
        move["to"] = move["to"][:dof]
    return build(validate_scenario(doc, file=str(scenario)))


def scaling(
    scenario: Path = DEFAULT_SCENARIO, sizes: Sizes = FULL, *, progress: Progress | None = None
) -> list[dict]:
    """Per run-step cost and its ratio to that arm's floor, by joint count and batch size.

    The arms are the bench Panda with joints locked from the tip down, so only the joint count
    changes. A batch of b > 1 is b - 1 DAW rows and the twin; b = 1 is one DAW row alone. Each
    batch is timed interleaved with the arm's floor.
    """
    steps, table = sizes.scaling_steps, []
    for dof in sizes.scaling_dofs:
        announce(progress, f"scaling: {dof} joints, batches of {', '.join(map(str, sizes.scaling_batches))}")
        exp = _with_steps(_panda_with(dof, scenario), steps)
        floor = Floor(exp, steps)
        schedule: list[tuple[str, Callable[[], object]]] = []
        for b in sizes.scaling_batches:
            rows = _batch_rows(b)
            batch = lambda rows=rows, exp=exp: run_rows(rows_of(exp, *rows))  # noqa: E731
            schedule += [("floor", floor), (f"batch {b}", batch)]
        medians = interleaved_medians(schedule, sizes.repeats)
        floor_s = medians["floor"] / steps
        for b in sizes.scaling_batches:
            per_run_step = medians[f"batch {b}"] / steps / b
            table.append(
                {
                    "dof": dof,
                    "batch": b,
                    "floor_us": floor_s * 1e6,
                    "us_per_run_step": per_run_step * 1e6,
                    "ratio": per_run_step / floor_s,
                }
            )
    return table


def mujoco_stepping(exp: Experiment, rows: int, *, steps: int, repeats: int) -> dict:
    """MuJoCo's stepping of `rows` rows, per row-step: the plant's own two ways (`Plant.step_rows`:
    a Python loop of `mj_step` over the rows' `MjData`, and one `mujoco.batch.Batch` call on one
    thread) against a `Batch` on all cores.

    All run as a closed loop must: per step, write every row's `ctrl` and `qfrc_applied`, step
    once, read `qpos`, `qvel` and `actuator_force` back (the copies in and out are timed). The rows
    are `rows - 1` saturated plants and the twin; the controls hold the arm in `q0` and push on the
    wall, if any. `identical`: the three give the same states to the bit.
    """
    saturated, twin = exp.compiled_plant
    models = [saturated] * (rows - 1) + [twin]
    u = np.tile(_hold(saturated, exp), (rows, 1))
    applied = np.zeros((rows, saturated.nv))
    q, qd = np.zeros((rows, saturated.nq)), np.zeros((rows, saturated.nv))
    force = np.zeros((rows, saturated.nu))
    every_row = list(range(rows))

    def plant_stepping(stepping: str) -> Callable[[], None]:
        plant = Plant(exp.plant, saturated_rows=rows - 1, twin_rows=1, compiled=exp.compiled_plant,
                      stepping=stepping)

        def run() -> None:
            plant.reset(exp.q0)
            for k in range(steps):
                plant.step_rows(every_row, u, applied, q, qd, force, k, exp.timestep)

        return run

    def make_batch(nthread: int) -> mujoco.batch.Batch:
        batch = mujoco.batch.Batch(saturated, rows, nthread)
        batch.set_models(models)
        return batch

    def threaded(batch: mujoco.batch.Batch) -> Callable[[], None]:
        ctrl, qfrc = batch.bind("ctrl"), batch.bind("qfrc_applied")
        qpos, qvel, actuator = batch.bind("qpos"), batch.bind("qvel"), batch.bind("actuator_force")

        def run() -> None:
            batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
            qpos[:] = exp.q0
            batch.forward()
            for _ in range(steps):
                ctrl[:] = u
                qfrc[:] = applied
                batch.step()
                force[:] = actuator
                q[:] = qpos
                qd[:] = qvel

        return run

    threads = os.cpu_count() or 1
    per_row, on_one, on_all = plant_stepping("rows"), plant_stepping("batch"), threaded(make_batch(threads))
    medians = interleaved_medians([("loop", per_row), ("batch", on_all), ("batch_1thread", on_one)], repeats)
    results = []
    for run in (per_row, on_one, on_all):
        run()
        results.append(np.concatenate([q, qd, force], axis=1))
    identical = all(np.array_equal(results[0], other) for other in results[1:])
    setup_s = statistics.median(_timed(lambda: make_batch(threads)) for _ in range(max(3, repeats)))
    us = 1e6 / steps / rows
    return {
        "rows": rows,
        "loop_us_per_row_step": medians["loop"] * us,
        "batch_us_per_row_step": medians["batch"] * us,
        "batch_1thread_us_per_row_step": medians["batch_1thread"] * us,
        "batch_speedup": medians["loop"] / medians["batch"],
        "batch_1thread_speedup": medians["loop"] / medians["batch_1thread"],
        "batch_setup_us": setup_s * 1e6,
        "identical": bool(identical),
    }


def _timed(fn: Callable[[], object]) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def mujoco_batch(sizes: Sizes = FULL) -> dict:
    """`mujoco_stepping` for the bench Panda and for the slider with its wall, by row count."""
    found = {}
    for name in ("joint", "wall_force"):
        exp = build(load_scenario(WORKLOADS[name]))
        found[name] = {
            "scenario": str(WORKLOADS[name]),
            "nv": exp.model.nv,
            "timestep": exp.timestep,
            "table": [
                mujoco_stepping(exp, rows, steps=sizes.mujoco_steps, repeats=sizes.repeats)
                for rows in sizes.mujoco_rows
            ],
        }
    return {
        "threads": os.cpu_count() or 1,
        "steps": sizes.mujoco_steps,
        "repeats": sizes.repeats,
        "workloads": found,
    }


def recording_cost(scenario: Path = SCENARIOS / "panda_push.yaml", sizes: Sizes = FULL) -> dict:
    """Median run time and recording time of one scenario (all its compensators and the twin),
    the file's size, and both against their targets (`RECORDING_OVERHEAD_TARGET`, `_BYTES_TARGET`)."""
    from dawr_mj.io.recording import measure_overhead
    from dawr_mj.runners.run import run_scenario

    outcome = run_scenario(load_scenario(scenario, list(sizes.overrides)))
    # the first recording of a process also pays rerun's start-up (what one `dawr-mj run` pays);
    # the median of the later ones is the steady cost (what each run of a sweep or study pays)
    first, *samples = [measure_overhead(outcome) for _ in range(1 + max(1, sizes.repeats // 2))]
    run_s = statistics.median(s.run_seconds for s in samples)
    record_s = statistics.median(s.recording_seconds for s in samples)
    values = {"overhead": record_s / run_s, "file_bytes": samples[0].file_bytes}
    return {
        "scenario": str(scenario),
        "run_s": run_s,
        "record_s": record_s,
        "record_first_s": first.recording_seconds,
        **values,
        "targets": _targets(
            values, {"overhead": RECORDING_OVERHEAD_TARGET, "file_bytes": RECORDING_BYTES_TARGET}
        ),
    }


def sweep_throughput(sizes: Sizes = FULL) -> dict:
    """Points per second of whole sweeps (`run_sweep`, local workers, results written, figure
    drawn), with one simulation per point (`batch=1`, as before points became rows) and with
    points as rows, on 1 and 2 workers; interleaved rounds, medians of the wall time and of the
    workers' CPU time per point. `speedup` is the batched points/s over the per-point points/s on
    one worker, judged against each sweep's target (`SWEEPS`); `identical` says whether the two
    tables have the same bytes."""
    from dawr_mj.runners.sweep.runner import run_sweep
    from dawr_mj.runners.sweep.spec import load_sweep

    found = {}
    with tempfile.TemporaryDirectory() as scratch:
        for name, (path, target) in SWEEPS.items():
            spec = load_sweep(path)
            runs: dict[tuple[int, int | None], list] = {}
            for round_ in range(sizes.sweep_rounds):
                for workers in sizes.sweep_workers:
                    for batch in (1, None):
                        out = Path(scratch) / f"{name}-{workers}-{batch}-{round_}"
                        report = run_sweep(spec, out=out, workers=workers, batch=batch, progress=False,
                                           limit=sizes.sweep_limit, overrides=sizes.sweep_set)
                        timing = json.loads((out / "timing.json").read_text(encoding="utf-8"))
                        runs.setdefault((workers, batch), []).append(
                            (report.runs_per_second, timing["cpu_seconds_per_run"],
                             (out / "results.parquet").read_bytes()))
            table = [
                {"workers": workers, "batch": "one point per simulation" if batch == 1 else "points as rows",
                 "points_per_s": statistics.median(r[0] for r in samples),
                 "cpu_s_per_point": statistics.median(r[1] for r in samples)}
                for (workers, batch), samples in runs.items()
            ]
            one = {row["batch"]: row for row in table if row["workers"] == sizes.sweep_workers[0]}
            speedup = one["points as rows"]["points_per_s"] / one["one point per simulation"]["points_per_s"]
            tables = {samples[0][2] for samples in runs.values()}
            found[name] = {
                "spec": str(path), "points": len(spec.points()[: sizes.sweep_limit]), "table": table,
                "speedup": speedup,
                "cpu_speedup": one["one point per simulation"]["cpu_s_per_point"]
                / one["points as rows"]["cpu_s_per_point"],
                "identical": len(tables) == 1,
                "targets": {"speedup": {"min": target, "met": bool(speedup >= target)}},
            }
    return {"rounds": sizes.sweep_rounds, "sweeps": found}


def _process(command: list[str]) -> Callable[[], None]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return lambda: subprocess.run(command, env=env, check=True, capture_output=True)


def end_to_end(scenario: Path = SCENARIOS / "paper_position.yaml", sizes: Sizes = FULL) -> dict:
    """Wall times of whole commands in fresh processes, interleaved, no warm-up (the in-process
    sections have filled the caches): `dawr-mj run SCENARIO` with and without the recording, the
    `--no-rerun` run split into imports, simulation and the rest (build, metrics, figures), and
    `dawr-mj compare --no-rerun` of the paper's force and position scenarios, and their ratio.
    """
    imports = ("import dawr_mj.runners.cli, dawr_mj.runners.run, dawr_mj.spec.loading, "
               "dawr_mj.io.terminal_table")
    sets = [arg for o in sizes.overrides for arg in ("--set", o)]
    cli = [sys.executable, "-m", "dawr_mj"]
    with tempfile.TemporaryDirectory() as out:
        schedule = [
            ("imports", _process([sys.executable, "-c", imports])),
            ("run", _process([*cli, "run", str(scenario), *sets, "--no-rerun", "--out", f"{out}/plain"])),
            ("recorded", _process([*cli, "run", str(scenario), *sets, "--out", f"{out}/recorded"])),
        ]
        for name in ("paper_force", "paper_position"):
            command = [*cli, "compare", str(SCENARIOS / f"{name}.yaml"), *sets, "--no-rerun"]
            schedule.append((name, _process([*command, "--out", f"{out}/compare_{name}"])))
        medians = interleaved_medians(schedule, sizes.end_to_end_repeats, warmup=False)
    exp = build(load_scenario(scenario, list(sizes.overrides)))
    names = exp.scenario.compensator_names
    rows = [*names, TWIN], [True] * len(names) + [False]
    sim_s = interleaved_medians([("simulation", lambda: run_rows(rows_of(exp, *rows)))], 1)["simulation"]
    ratio = medians["paper_force"] / medians["paper_position"]
    return {
        "scenario": str(scenario),
        "repeats": sizes.end_to_end_repeats,
        "total_s": medians["run"],
        "imports_s": medians["imports"],
        "simulation_s": sim_s,
        "other_s": max(0.0, medians["run"] - medians["imports"] - sim_s),
        "with_recording_s": medians["recorded"],
        "recording_overhead": medians["recorded"] / medians["run"] - 1.0,
        "compare_force_s": medians["paper_force"],
        "compare_position_s": medians["paper_position"],
        "compare_ratio": ratio,
        "targets": _targets({"compare_ratio": ratio}, {"compare_ratio": COMPARE_TARGET}),
    }


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average": list(os.getloadavg()),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def report(sizes: Sizes = FULL, *, quick: bool = False, progress: Progress | None = None) -> dict:
    """The whole bench; `quick` runs the workloads only. `progress` is told each stage."""
    start = time.perf_counter()
    out = {"machine": machine(), **measure(sizes, progress=progress)}
    if not quick:
        out["scaling"] = scaling(sizes=sizes, progress=progress)
        announce(progress, "MuJoCo batch stepping")
        out["mujoco_batch"] = mujoco_batch(sizes)
        announce(progress, "recording cost (panda_push)")
        out["recording"] = recording_cost(sizes=sizes)
        announce(progress, f"sweep throughput ({', '.join(SWEEPS)}), {sizes.sweep_rounds} rounds")
        out["sweeps"] = sweep_throughput(sizes)
        announce(progress, f"end to end: commands in fresh processes, {sizes.end_to_end_repeats} rounds")
        out["end_to_end"] = end_to_end(sizes=sizes)
    out["load_average_end"] = list(os.getloadavg())
    out["elapsed_s"] = time.perf_counter() - start
    return out


def _met(entry: dict, key: str) -> str:
    target = entry["targets"][key]
    return f"(target <= {target['max']:g}: {'met' if target['met'] else 'MISSED'})"


def _met_bytes(entry: dict) -> str:
    target = entry["targets"]["file_bytes"]
    return f"(target <= {target['max'] / 1e6:g} MB: {'met' if target['met'] else 'MISSED'})"


def format_report(report: dict) -> str:
    """The bench's numbers as a short human-readable report."""
    m = report["machine"]
    load = ", ".join(f"{x:.2f}" for x in m["load_average"])
    lines = [
        f"machine: {m['cpu']} ({m['cores']} cores, load {load}); python {m['python']}, "
        f"mujoco {m['mujoco']}, pinocchio {m['pinocchio']}, numpy {m['numpy']}, numba {m['numba']}",
        f"{report['steps']} steps x {report['repeats']} interleaved repeats, medians; "
        f"floor = {FLOOR} on each workload's own plant",
    ]
    for name, w in report["workloads"].items():
        batch = f"batch of {w['batch']}:"
        lines += [
            f"{name} ({Path(w['scenario']).name}, {w['robot_dof']}-DOF, h = {w['timestep'] * 1e3:g} ms, "
            f"DAW row saturated {100 * w['saturated_fraction']:.0f} % of the steps):",
            f"  {'floor:':<20}{w['floor_us']:8.2f} us per plant-step",
            f"  {'single run + twin:':<20}{w['single_us_per_plant_step']:8.2f} us per plant-step  "
            f"= {w['single_ratio']:5.2f} x floor {_met(w, 'single_ratio')}",
            f"  {batch:<20}{w['batch_us_per_run_step']:8.2f} us per run-step    "
            f"= {w['batch_ratio']:5.2f} x floor {_met(w, 'batch_ratio')}",
        ]
    if "scaling" in report:
        lines.append("scaling (us per run-step, ratio to that arm's floor):")
        lines.append("  dof  batch  floor_us  us/run-step  ratio")
        for row in report["scaling"]:
            lines.append(
                f"  {row['dof']:>3}  {row['batch']:>5}  {row['floor_us']:8.2f}  "
                f"{row['us_per_run_step']:11.2f}  {row['ratio']:5.2f}"
            )
    if "mujoco_batch" in report:
        mb = report["mujoco_batch"]
        lines.append(
            f"MuJoCo stepping, us per row-step (mj_step loop vs mujoco.batch.Batch on "
            f"{mb['threads']} threads and on 1, copies in and out included):"
        )
        lines.append("  workload    rows     loop    batch  batch_1t  speedup  speedup_1t  identical")
        for name, entry in mb["workloads"].items():
            for row in entry["table"]:
                lines.append(
                    f"  {name:<10}  {row['rows']:>4}  {row['loop_us_per_row_step']:7.2f}  "
                    f"{row['batch_us_per_row_step']:7.2f}  {row['batch_1thread_us_per_row_step']:8.2f}  "
                    f"{row['batch_speedup']:7.2f}  {row['batch_1thread_speedup']:10.2f}  {row['identical']}"
                )
    if "recording" in report:
        r = report["recording"]
        lines.append(
            f"recording ({Path(r['scenario']).name}, in process): simulation {r['run_s']:.3f} s, "
            f"recording {r['record_s']:.3f} s = +{100 * r['overhead']:.1f} % of the simulation "
            f"{_met(r, 'overhead')}, the first in the process {r['record_first_s']:.3f} s; "
            f"{r['file_bytes'] / 1e6:.1f} MB {_met_bytes(r)}"
        )
    if "sweeps" in report:
        lines.append("sweeps, whole `run_sweep`s (points/s wall, CPU s per point; medians):")
        for name, entry in report["sweeps"]["sweeps"].items():
            target = entry["targets"]["speedup"]
            lines.append(
                f"  {name} ({entry['points']} points): points as rows {entry['speedup']:.2f} x the points/s "
                f"of one simulation per point on one worker (target >= {target['min']:g}: "
                f"{'met' if target['met'] else 'MISSED'}), CPU {entry['cpu_speedup']:.2f} x; "
                f"tables identical: {entry['identical']}"
            )
            for row in entry["table"]:
                lines.append(f"    {row['workers']} worker{'s' if row['workers'] > 1 else ' '}  "
                             f"{row['batch']:<26}{row['points_per_s']:7.2f} points/s  "
                             f"{row['cpu_s_per_point']:.3f} CPU s/point")
    if "end_to_end" in report:
        e = report["end_to_end"]
        lines += [
            f"end to end `dawr-mj run {Path(e['scenario']).name} --no-rerun`: {e['total_s']:.2f} s = "
            f"imports {e['imports_s']:.2f} s + simulation {e['simulation_s']:.2f} s + "
            f"other {e['other_s']:.2f} s (build, metrics, figures)",
            f"end to end with the recording: {e['with_recording_s']:.2f} s = "
            f"{100 * e['recording_overhead']:+.1f} %",
            f"`dawr-mj compare --no-rerun`: paper_force {e['compare_force_s']:.2f} s, paper_position "
            f"{e['compare_position_s']:.2f} s, ratio {e['compare_ratio']:.2f} {_met(e, 'compare_ratio')}",
        ]
    lines.append(f"bench took {report['elapsed_s']:.0f} s")
    return "\n".join(lines)
