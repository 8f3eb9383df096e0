"""`mujoco_batch`: MuJoCo's `mujoco.batch.Batch` against the plant's per-row `mj_step` loop."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

import mujoco
import mujoco.batch
import numpy as np

from dawr_mj.builders.experiment import build
from dawr_mj.plant.mujoco_plant import Plant
from dawr_mj.runners.bench.common import FULL, WORKLOADS, Sizes, interleaved_medians
from dawr_mj.runners.bench.floor import hold
from dawr_mj.sim.experiment import Experiment
from dawr_mj.spec.loading import load_scenario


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
    u = np.tile(hold(saturated, exp), (rows, 1))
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
